"""Vehicle transit: integrate the nonlinear model from rest while the grip runs over the battery.

The model is a vector field (:class:`~rollerbattery.model.transit_equations.TransitEquations`);
the solver and its tolerances are a separate object (:class:`Solver`) handed to one function,
:func:`simulate_transit`, which returns a :class:`~rollerbattery.transit.result.TransitResult`.

Solvers (all compiled, all stepping exactly to the node passages of the grip and to the phase
boundaries of Eqs. 1-2 under each roller):

* ``"etd4"`` (default): exponential Runge-Kutta (ETDRK4) on y' = A y + N(t, y), with A the
  linearization at rest on each sub-interval of a cable element (``Solver.subdivisions``,
  default 2: halves; :mod:`.operators`); the linear
  dynamics, stiff beam and cable modes included, and the grip forcing at rest are integrated
  exactly, only the nonlinear remainder is approximated. Steps are limited by accuracy alone.
* ``"bs3"``: Bogacki-Shampine 3(2); explicit, its steps are limited by the stability of the
  upper beam mode (|h lambda| <= sqrt 3 at lambda ~ 108i). A check of the exponential solver.

A Dormand-Prince 5(4) integrator was tried and removed: its stability region crosses the imaginary
axis, and at its stability-limited steps it amplified the nearly undamped upper beam mode, which
spoiled the beam-tip peak by 7.8 % (docs/model.md).

A failed integration is a status of the result, never an exception: the integrator's statuses
(:data:`~rollerbattery.transit.integrator.STATUS`), a division by zero in the compiled model (status 3),
or ``etd4`` operators that cannot be built (:data:`STATUS_NO_OPERATORS`). Only refused settings raise
(``ValueError``: a transit window too long to record).

Tolerance: a step is accepted when the RMS over the 2n state components of
err_i / (atol + rtol max(|y_i|, |y_new,i|)) is at most 1; for ``etd4`` err is the difference
to the embedded 2nd-order solution (so the error of the kept 4th-order solution is smaller).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from ..model.system import System
from ..model.transit_equations import TransitEquations
from ..parameters import Parameters
from .integrator import STATUS, compiled
from .operators import ModalOperators, OperatorError, element_operators

__all__ = ["Solver", "simulate_transit", "prepare", "Prepared", "METHODS", "MAX_SAMPLE_VALUES", "STATUS_NO_OPERATORS"]

METHODS = ("etd4", "bs3")
"""Available integrators."""

MAX_SAMPLE_VALUES = 50_000_000
"""Largest number of recorded state values (samples times 2n) of one transit: 400 MB of float64."""

STATUS_NO_OPERATORS = 5
"""Status of an ``etd4`` transit whose exponential operators could not be built (not integrated)."""


@dataclass(frozen=True)
class Solver:
    """Integrator and output settings of a transit.

    Parameters
    ----------
    method : {"etd4", "bs3"}
        Integrator (see the module docstring).
    rtol : float
        Relative tolerance of the local error (0 < rtol < 1).
    atol : float
        Absolute tolerance of the local error, in the units of the state (nondimensional
        displacements and velocities).
    sample_rate : float
        Recorded samples per unit nondimensional time (> 0); the accelerations, strokes,
        forces and Gamma are evaluated at these samples.
    max_step : float
        Largest step (> 0).
    max_steps : int
        Largest number of attempted steps before the run is stopped with status 1.
    subdivisions : int
        ``etd4`` only: linear operators per cable element.
    divergence : float
        A state component beyond this magnitude counts as divergence (status 3).
    """

    method: str = "etd4"
    rtol: float = 4e-3
    atol: float = 2e-6
    sample_rate: float = 20.0
    max_step: float = 1.0
    max_steps: int = 200_000
    subdivisions: int = 2
    divergence: float = 1e3

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"solver method = {self.method!r}: allowed values are {', '.join(METHODS)}")
        for name, lo, hi in (("rtol", 0.0, 1.0), ("atol", 0.0, math.inf), ("sample_rate", 0.0, 1e4),
                             ("max_step", 0.0, math.inf), ("divergence", 0.0, math.inf)):
            v = getattr(self, name)
            if not (lo < v < hi) or not math.isfinite(v):
                raise ValueError(f"solver {name} = {v!r}: must lie in ({lo}, {hi})")
        if self.max_steps < 1:
            raise ValueError(f"solver max_steps = {self.max_steps}: must be >= 1")
        if self.subdivisions < 1:
            raise ValueError(f"solver subdivisions = {self.subdivisions}: must be >= 1")

    def with_(self, **changes) -> "Solver":
        """A copy with some fields changed (validated).

        Parameters
        ----------
        **changes : 
            fields to change, by name
        """
        return replace(self, **changes)


@dataclass
class Prepared:
    """Everything a transit needs besides the absorber tuning: equations, operators, intervals.

    Built by :func:`prepare`; reused across the members of a batch (the exponential operators
    of one reference tuning serve every tuning, only the step sizes change).
    """

    equations: TransitEquations
    solver: Solver
    operators: ModalOperators | None
    breakpoints: np.ndarray
    seg: np.ndarray
    opi: np.ndarray
    t_out: np.ndarray
    _arrays: tuple = field(default=(), repr=False)

    @property
    def system(self) -> System:
        """The model the equations were built for."""
        return self.equations.system


def prepare(params: Parameters, speed: float | None = None, solver: Solver | None = None,
            operators: ModalOperators | None = None) -> Prepared:
    """Build the compiled equations, the exponential operators and the output grid of a transit.

    Parameters
    ----------
    params : Parameters
        Model parameters; ``params.absorbers`` are the installed absorbers.
    speed : float, optional
        Vehicle speed v_T (default ``params.transit.speed``).
    solver : Solver, optional
        Integrator settings (default :class:`Solver()`).
    operators : ModalOperators, optional
        Reference operators for ``etd4`` (default: the linearization of ``params`` itself,
        cached per parameter set and speed).

    Returns
    -------
    Prepared

    Raises
    ------
    ValueError
        The transit window T (cable length over ``speed``) is too long to record: its samples would hold
        more than :data:`MAX_SAMPLE_VALUES` values.
    OperatorError
        ``etd4`` operators cannot be built from ``params`` (see :func:`.operators.element_operators`).
    """
    solver = solver or Solver()
    system = System(params, vehicle=True)
    eq = TransitEquations(system, speed)
    T = eq.grip.duration
    if (T * solver.sample_rate + 2) * 2 * system.n > MAX_SAMPLE_VALUES:
        raise ValueError(
            f"transit window T = {T:.6g} (cable from x = {eq.grip.x_start:.6g} to {eq.grip.x_end:.6g}: "
            f"geometry.left_span + 2 (semi_length_stage1 + semi_length_stage2 + semi_length_stage3) + right_span, "
            f"at transit.speed = {eq.speed:.6g}) at sample_rate = {solver.sample_rate:g}: "
            f"{T * solver.sample_rate:.6g} samples of {2 * system.n} values exceed {MAX_SAMPLE_VALUES:.3g} values "
            f"in all; shorten the cable, raise the speed or lower the sample rate")
    n_s = int(math.floor(T * solver.sample_rate + 1e-9))
    t_out = np.linspace(0.0, n_s / solver.sample_rate, n_s + 1)
    if t_out[-1] < T * (1 - 1e-12):
        t_out = np.append(t_out, T)
    t_out[-1] = T  # the window's end exactly (no sample beyond it by rounding)
    if solver.method == "etd4":
        if operators is None:
            operators = _cached_operators(params.model_dump_json(), float(eq.speed), solver.subdivisions)
        if operators.subdivisions != solver.subdivisions or operators.J.shape[1] != system.n:
            raise ValueError("operators were built for another model size or subdivision")
        bp, seg, opi = operators.intervals(eq)
        arrays = operators.arrays()
    else:
        bp, seg = eq.breakpoints, eq.segments
        opi = np.zeros_like(seg)
        arrays = ()
    return Prepared(eq, solver, operators, bp, seg, opi, t_out, arrays)


@lru_cache(maxsize=16)
def _cached_operators(params_json: str, speed: float, subdivisions: int) -> ModalOperators:
    p = Parameters.model_validate_json(params_json)
    eq = TransitEquations(System(p, vehicle=True), speed)
    return element_operators(eq, subdivisions)


def run(prep: Prepared, p_battery: np.ndarray | None = None) -> tuple[int, float, dict, np.ndarray, np.ndarray]:
    """Integrate one transit; returns (status, t_reached, counts, y samples, q'' samples).

    Parameters
    ----------
    prep : Prepared
        From :func:`prepare`.
    p_battery : ndarray, optional
        Battery parameter vector replacing the prepared one (another absorber tuning).

    Returns
    -------
    status : int
        0 success, else a key of :data:`rollerbattery.transit.integrator.STATUS`.
    t_reached : float
    counts : dict
        ``nfev``, ``n_accepted``, ``n_rejected``.
    y : ndarray, shape (n_samples, 2n)
    qdd : ndarray, shape (n_samples, n)
    """
    mod = compiled()
    eq, s = prep.equations, prep.solver
    data = eq.data if p_battery is None else (np.ascontiguousarray(p_battery, dtype=float),) + eq.data[1:]
    n = eq.system.n
    m = 2 * n
    T = eq.grip.duration
    y0 = np.zeros(m)
    atol = np.full(m, s.atol)
    y = np.full((len(prep.t_out), m), np.nan)
    a = np.full((len(prep.t_out), n), np.nan)
    work = eq.work()
    try:
        if s.method == "etd4":
            st, t, nfev, nacc, nrej = mod.etd4(y0, 0.0, T, prep.breakpoints, prep.seg, prep.opi, s.rtol, atol, 1e-2,
                                                s.max_step, s.max_steps, s.divergence, prep.t_out, y, a, data, work,
                                                *prep._arrays)
        else:
            st, t, nfev, nacc, nrej = mod.bs3(y0, 0.0, T, prep.breakpoints, prep.seg, s.rtol, atol, 1e-3,
                                              s.max_step, s.max_steps, s.divergence, prep.t_out, y, data, work)
            mod.sample_accelerations(prep.t_out, y, eq.segment(prep.t_out), data, work, a)
    except ZeroDivisionError:
        # the compiled model divided by zero (e.g. a mass matrix singular in floating point at some state):
        # a diverged integration; the samples written so far are kept, the rest are NaN
        done = np.isfinite(y).all(axis=1) & np.isfinite(a).all(axis=1)
        j = int(np.argmin(done)) if not done.all() else len(done)
        y[j:] = np.nan
        a[j:] = np.nan
        t_r = float(prep.t_out[j - 1]) if j else 0.0
        return 3, t_r, {"nfev": 0, "n_accepted": 0, "n_rejected": 0}, y, a
    return int(st), float(t), {"nfev": int(nfev), "n_accepted": int(nacc), "n_rejected": int(nrej)}, y, a


def simulate_transit(params: Parameters, speed: float | None = None, solver: Solver | None = None, *,
                     absorbers=None, operators: ModalOperators | None = None):
    """Simulate one vehicle transit from rest (all DOFs zero: the static equilibrium).

    Parameters
    ----------
    params : Parameters
        Model parameters.
    speed : float, optional
        Vehicle speed v_T (default ``params.transit.speed``); must be > 0.
    solver : Solver, optional
        Integrator and sampling settings.
    absorbers : None, str, path or dict, optional
        Replaces ``params.absorbers`` as in :meth:`Parameters.with_absorbers` (``"none"``,
        a preset name, a TOML file or a dict); default: keep ``params.absorbers``.
    operators : ModalOperators, optional
        Reference operators for ``etd4`` (default: built from the parameters, cached).

    Returns
    -------
    TransitResult
        With ``status`` and ``message``; a failed integration is reported there, not raised, and so
        are ``etd4`` operators that cannot be built (status :data:`STATUS_NO_OPERATORS`).

    Raises
    ------
    ValueError
        Refused settings: a transit window too long to record (see :func:`prepare`).
    """
    from .result import TransitResult

    if absorbers is not None:
        params = params.with_absorbers(absorbers)
    t0 = time.perf_counter()
    try:
        prep = prepare(params, speed, solver, operators)
    except OperatorError as exc:
        # nothing integrated: the samples of a bs3 preparation, all NaN, carry the status
        solver = solver or Solver()
        prep = replace(prepare(params, speed, solver.with_(method="bs3")), solver=solver)
        m = 2 * prep.system.n
        y = np.full((len(prep.t_out), m), np.nan)
        return TransitResult.from_samples(prep, y, y[:, : m // 2].copy(), STATUS_NO_OPERATORS, 0.0,
                                          {"nfev": 0, "n_accepted": 0, "n_rejected": 0},
                                          timing={"prepare_s": time.perf_counter() - t0, "integrate_s": 0.0},
                                          message=f"{STATUS[STATUS_NO_OPERATORS]}: {exc}; try method bs3")
    t1 = time.perf_counter()
    status, t_reached, counts, y, a = run(prep)
    t2 = time.perf_counter()
    res = TransitResult.from_samples(prep, y, a, status, t_reached, counts,
                                     timing={"prepare_s": t1 - t0, "integrate_s": t2 - t1})
    return res


def status_message(status: int, t_reached: float) -> str:
    """Human-readable outcome of an integration.

    Parameters
    ----------
    status : int
        integrator status
    t_reached : float
        time reached
    """
    if status == 0:
        return "success"
    return f"{STATUS.get(status, 'unknown failure')} at t = {t_reached:.6g}"

