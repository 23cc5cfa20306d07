"""Vehicle transit: integrate the nonlinear model from rest while the grip runs over the battery.

The model is a vector field (:class:`~rollerbattery.model.transit_equations.TransitEquations`);
the solver and its tolerances are a separate object (:class:`~rollerbattery.transit.solver.Solver`) handed
to one function, :func:`simulate_transit`, which prepares the transit
(:func:`~rollerbattery.transit.prepare.prepare`), integrates it (:func:`run`) and returns a
:class:`~rollerbattery.transit.result.TransitResult`.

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

A failed integration is a status of the result, never an exception
(:class:`~rollerbattery.transit.status.TransitStatus`): the integrator's statuses, a division by zero in
the compiled model (``DIVERGED``), or ``etd4`` operators that cannot be built (``NO_OPERATORS``). Only
refused settings raise (``ValueError``: a transit window too long to record).

Tolerance: a step is accepted when the RMS over the 2n state components of
err_i / (atol + rtol max(|y_i|, |y_new,i|)) is at most 1; for ``etd4`` err is the difference
to the embedded 2nd-order solution (so the error of the kept 4th-order solution is smaller).

Successive vehicles (:func:`simulate_vehicles`): N grips ``headway`` time units apart, one on the
modelled cable at a time. The battery's and the cable's state is carried from one passage to the
next; between passages (the grip has reached the right support) the system vibrates freely
without the vehicle. That free vibration runs on the same compiled kernels with the grip parked
on a fixed support node (shape function zero on the free node: the cabin is decoupled and
carries no load to the cable, the grip separations are zero), integrated by ``etd4`` with the
exact linear operator of that configuration until the motion has decayed below 1e-14 of its
value at the passage's end, and for the rest of a long headway by the exact exponential of
the linear part (the nonlinear remainder is then far below rounding). Each passage starts from
the carried state with the cabin at its reference, at rest.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from ..model.contracts import Intervals, ModalArrays
from ..model.grip import GripLaw
from .integrator import compiled
from .operators import _REGULARIZATION, COND_MAX, ModalOperators, OperatorError, _diagonalize
from .prepare import Prepared, prepare
from .contact import ContactEvents
from .result import TransitResult, VehiclesResult
from .solver import METHODS, Solver
from .status import TransitStatus

__all__ = ["Solver", "METHODS", "simulate_transit", "simulate_vehicles", "run", "DECAYED", "FreeVibration"]

DECAYED = 1e-14
"""Free vibration between passages: once max |y| has decayed below this fraction of its value at the
passage's end, the rest of the headway is propagated by the exact exponential of the linear part."""


def run(prep: Prepared, p_battery: np.ndarray | None = None, y0: np.ndarray | None = None
        ) -> tuple[TransitStatus, float, dict, np.ndarray, np.ndarray, ContactEvents]:
    """Integrate one transit; returns (status, t_reached, counts, y samples, q'' samples, contact events).

    Parameters
    ----------
    prep : Prepared
        From :func:`~rollerbattery.transit.prepare.prepare`.
    p_battery : ndarray, optional
        Battery parameter vector replacing the prepared one (another absorber tuning).
    y0 : ndarray, shape (2n,), optional
        Initial state [q, q'] (default zero: the static equilibrium at rest), e.g. the state a
        previous vehicle left behind (:func:`simulate_vehicles`).

    Returns
    -------
    status : TransitStatus
    t_reached : float
    counts : dict
        ``nfev``, ``n_accepted``, ``n_rejected``.
    y : ndarray, shape (n_samples, 2n)
    qdd : ndarray, shape (n_samples, n)
    events : ContactEvents
        The lift-offs and touch-downs located by a unilateral contact (none for the bilateral one).
    """
    mod = compiled(prep.equations.system.tree)
    eq, s = prep.equations, prep.solver
    data = eq.data if p_battery is None else eq.data._replace(p_battery=np.ascontiguousarray(p_battery, dtype=float))
    n = eq.system.n
    m = 2 * n
    T = eq.grip.duration
    y0 = np.zeros(m) if y0 is None else np.array(y0, dtype=float)
    if y0.shape != (m,):
        raise ValueError(f"y0 has shape {y0.shape}: must be ({m},), the state [q, q'] of {eq.system.dofs}")
    control = s.step_control(m)
    y = np.full((len(prep.t_out), m), np.nan)
    a = np.full((len(prep.t_out), n), np.nan)
    work = eq.work()
    try:
        if s.method == "etd4":
            st, t, nfev, nacc, nrej = mod.etd4(y0, 0.0, T, prep.intervals, control, prep.t_out, y, a, data, work,
                                                prep.arrays, work if eq.unilateral else None)
        else:
            st, t, nfev, nacc, nrej = mod.bs3(y0, 0.0, T, prep.intervals, control, prep.t_out, y, data, work)
            mod.sample_accelerations(prep.t_out, y, eq.segment(prep.t_out), data, work, a)
    except ZeroDivisionError:
        # the compiled model divided by zero (e.g. a mass matrix singular in floating point at some state):
        # a diverged integration; the samples written so far are kept, the rest are NaN
        done = np.isfinite(y).all(axis=1) & np.isfinite(a).all(axis=1)
        j = int(np.argmin(done)) if not done.all() else len(done)
        y[j:] = np.nan
        a[j:] = np.nan
        t_r = float(prep.t_out[j - 1]) if j else 0.0
        return (TransitStatus.DIVERGED, t_r, {"nfev": 0, "n_accepted": 0, "n_rejected": 0}, y, a,
                ContactEvents.from_work(work, eq))
    events = ContactEvents.from_work(work, eq)
    counts = {"nfev": int(nfev), "n_accepted": int(nacc), "n_rejected": int(nrej)}
    if eq.unilateral:
        counts["contact_events"] = len(events.time)
    return TransitStatus(int(st)), float(t), counts, y, a, events


def simulate_transit(params, speed: float | None = None, solver: Solver | None = None, *,
                     absorbers=None, operators: ModalOperators | None = None) -> TransitResult:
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
        are ``etd4`` operators that cannot be built (:attr:`TransitStatus.NO_OPERATORS`).

    Raises
    ------
    ValueError
        Refused settings: a transit window too long to record (see :func:`~rollerbattery.transit.prepare.prepare`).
    """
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
        status = TransitStatus.NO_OPERATORS
        return TransitResult.from_samples(prep, y, y[:, : m // 2].copy(), status, 0.0,
                                          {"nfev": 0, "n_accepted": 0, "n_rejected": 0},
                                          timing={"prepare_s": time.perf_counter() - t0, "integrate_s": 0.0},
                                          message=status.message(detail=f"{exc}; try method bs3"))
    t1 = time.perf_counter()
    status, t_reached, counts, y, a, events = run(prep)
    t2 = time.perf_counter()
    res = TransitResult.from_samples(prep, y, a, status, t_reached, counts,
                                     timing={"prepare_s": t1 - t0, "integrate_s": t2 - t1}, events=events)
    return res


class FreeVibration:
    """Free vibration of the battery and the cable between two passages (no vehicle on the cable).

    The transit kernels with the grip parked on the left support node (``speed`` 0: x_T = x_1, the
    cable element 0 with N_a = 1 on the fixed node and N_b = 0 on the free one) and no grip separation
    (every arrival at -inf) are the equations of the model without the vehicle: the vehicle element's
    forces on the free node carry the factor N_b = 0, so the cabin is decoupled exactly (it stays at
    its reference, at rest) and, with ``cabin.weight_on_cable``, no load reaches the cable. Integrated
    by the compiled ``etd4`` with the exact linear operator of this configuration (one operator,
    :func:`~rollerbattery.transit.operators.element_operators`' construction), in chunks, until the
    motion has decayed below :data:`DECAYED` of its initial value; the rest of the time by the exact
    exponential of that linear operator, y(t) = V exp(Lambda t) W y.

    Parameters
    ----------
    prep : Prepared
        The prepared transit (its equations, solver and tolerances).
    chunk : float
        Length of one call of the integrator (nondimensional time); the decay is checked after each.

    Raises
    ------
    OperatorError
        The linear operator of the parked configuration cannot be diagonalized.
    """

    def __init__(self, prep: Prepared, chunk: float = 100.0) -> None:
        eq = prep.equations
        self.prep = prep
        self.chunk = float(chunk)
        self.mod = compiled(eq.system.tree)
        n = eq.system.n
        m = 2 * n
        d = eq.data
        if d.node_dof[0] >= 0:  # pragma: no cover - the cable's first node is a support by construction
            raise RuntimeError("the first cable node is not a fixed support: the grip cannot be parked there")
        self.data = d._replace(speed=0.0, arrival=np.full(d.arrival.shape, -np.inf))
        self.work = eq.work()
        J = np.zeros((n, m))
        eq.kernels.transit_jacobian(0.0, 0, 1e-7, self.data, self.work, J)
        if not np.isfinite(J).all():
            raise OperatorError("free vibration: the linearization at rest is not finite")
        A = np.zeros((m, m))
        A[:n, n:] = np.eye(n)
        A[n:] = J
        lam, V, W, cond = _diagonalize(A)
        J0 = J
        for s_ in _REGULARIZATION:  # as element_operators: a nearby operator when V is ill-conditioned
            if cond <= COND_MAX:
                break
            J = J0.copy()
            J[:, n:] *= 1.0 + s_ * np.linspace(1.0, 2.0, n)
            A[n:] = J
            lam, V, W, cond = _diagonalize(A)
        if not cond <= COND_MAX or np.any(lam == 0):
            raise OperatorError(f"free vibration: the linearization at rest gives no exponential operator "
                                f"(condition number {cond:.3g}, or a zero eigenvalue)")
        npair = int(np.count_nonzero(lam.imag > 0))
        wgt = np.concatenate([np.full(npair, 2.0), np.ones(len(lam) - npair)])
        nr = d.arrival.shape[0]
        p = len(lam)
        self.lam, self.V, self.W, self.wgt = lam, V, W, wgt
        self.arrays = ModalArrays(lam=lam[None].copy(), VrT=np.ascontiguousarray(V.real.T)[None].copy(),
                                  ViT=np.ascontiguousarray(V.imag.T)[None].copy(),
                                  Wr=np.ascontiguousarray(W.real)[None].copy(),
                                  Wi=np.ascontiguousarray(W.imag)[None].copy(), J=J[None].copy(), wgt=wgt[None].copy(),
                                  Gh=np.zeros((n, nr)), WhR=np.zeros((1, p, nr)), WhI=np.zeros((1, p, nr)))
        s = prep.solver
        self.control = s.step_control(m)._replace(h_max=max(s.max_step, 10.0))

    def linear(self, y: np.ndarray, tau: float) -> np.ndarray:
        """The exact solution of the linear part, V exp(Lambda tau) W y, shape (2n,).

        Parameters
        ----------
        y : ndarray, shape (2n,)
            state [q, q'] at the start
        tau : float
            elapsed time (nondimensional, >= 0)
        """
        z = self.W @ y
        return np.real(self.V @ (np.exp(self.lam * tau) * z * self.wgt))

    def propagate(self, y: np.ndarray, duration: float) -> tuple[TransitStatus, np.ndarray, dict]:
        """The state after ``duration`` of free vibration from ``y``.

        Parameters
        ----------
        y : ndarray, shape (2n,)
            state [q, q'] at the start (the cabin's entries are not used: the cabin is off the cable)
        duration : float
            time (nondimensional, >= 0)

        Returns
        -------
        status : TransitStatus
            of the integration (``SUCCESS`` or the integrator's failure)
        y : ndarray, shape (2n,)
            the state at the end, the cabin's DOFs at their reference and at rest
        info : dict
            ``duration``, ``nonlinear`` (time integrated by ``etd4``), ``linear`` (time propagated by
            the exponential of the linear part), ``n_accepted``, ``nfev``, ``decay`` (max |y| at the end
            over max |y| at the start)
        """
        eq = self.prep.equations
        n = eq.system.n
        y = _cabin_at_rest(np.array(y, dtype=float), eq)
        scale = float(np.abs(y).max())
        t, nacc, nfev = 0.0, 0, 0
        status = TransitStatus.SUCCESS
        m = 2 * n
        while t < duration and scale > 0 and np.abs(y).max() > DECAYED * scale:
            t_b = min(duration, t + self.chunk)
            # the sample at t_b by the dense output, the interval ending just beyond (no rounding of t + h)
            end = t_b + 1e-9 * (1.0 + t_b)
            iv = Intervals(np.array([t, end]), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64))
            y_out = np.full((1, m), np.nan)
            a_out = np.full((1, n), np.nan)
            try:
                st, _, nf, na, _ = self.mod.etd4(y, t, end, iv, self.control, np.array([t_b]), y_out, a_out,
                                                 self.data, self.work, self.arrays,
                                                 self.work if self.data.unilateral else None)
            except ZeroDivisionError:
                st = int(TransitStatus.DIVERGED)
            nacc += int(na) if st == 0 else 0
            nfev += int(nf) if st == 0 else 0
            if st != 0 or not np.isfinite(y_out).all():
                status = TransitStatus(int(st)) if st != 0 else TransitStatus.DIVERGED
                return status, y_out[0], {"duration": duration, "nonlinear": t, "linear": 0.0, "n_accepted": nacc,
                                          "nfev": nfev, "decay": float("nan")}
            y = y_out[0]
            t = t_b
        t_nl = t
        if t < duration:
            y = self.linear(y, duration - t)
        y = _cabin_at_rest(y, eq)
        decay = float(np.abs(y).max() / scale) if scale > 0 else 0.0
        return status, y, {"duration": float(duration), "nonlinear": float(t_nl), "linear": float(duration - t_nl),
                           "n_accepted": nacc, "nfev": nfev, "decay": decay}


def _cabin_at_rest(y: np.ndarray, eq) -> np.ndarray:
    """``y`` with the cabin's coordinates and rates set to zero (its reference, at rest)."""
    n = eq.system.n
    y = y.copy()
    for i in (eq.system.index("u_cab"), eq.system.index("w_cab")):
        y[i] = 0.0
        y[n + i] = 0.0
    return y


def simulate_vehicles(params, speed: float | None = None, solver: Solver | None = None, *, vehicles: int = 2,
                      headway: float | None = None, absorbers=None,
                      operators: ModalOperators | None = None) -> VehiclesResult:
    """Simulate successive vehicles, ``headway`` apart, carrying the battery's and the cable's state across.

    Passage k starts at k ``headway`` with its grip at the left support and ends when the grip reaches
    the right support, T = (x_end - x_start) / v_T later; the battery, the beam and the cable then
    vibrate freely without the vehicle for ``headway - T`` (:class:`FreeVibration`), and the next
    passage starts from that state with its cabin at the reference, at rest. Only one grip is on the
    modelled cable at a time. The first passage is the single transit of :func:`simulate_transit`.

    Parameters
    ----------
    params : Parameters
        Model parameters.
    speed : float, optional
        Vehicle speed v_T (default ``params.transit.speed``); must be > 0.
    solver : Solver, optional
        Integrator and sampling settings of the passages (their tolerances also serve the free vibration,
        always integrated by ``etd4``).
    vehicles : int
        Number of vehicles N (>= 1).
    headway : float, optional
        Time between two vehicles (nondimensional time, >= T); needed when ``vehicles`` > 1.
    absorbers : None, str, path or dict, optional
        Replaces ``params.absorbers`` as in :meth:`Parameters.with_absorbers`.
    operators : ModalOperators, optional
        Reference operators for ``etd4`` (default: built from the parameters, cached).

    Returns
    -------
    VehiclesResult
        The passages run, with their peaks, Mean(|a|), Gamma, envelope and the build-up ratio; a failed
        passage (or free vibration) ends the run and is reported in ``status`` and ``message``.

    Raises
    ------
    ValueError
        ``vehicles`` not an integer >= 1; ``headway`` missing, not finite, or shorter than one passage
        (two grips would be on the modelled cable at once; the message gives the shortest allowed
        headway, T); the refusals of :func:`simulate_transit`.
    """
    if isinstance(vehicles, bool) or not isinstance(vehicles, (int, np.integer)) or vehicles < 1:
        raise ValueError(f"vehicles = {vehicles!r}: must be an integer >= 1")
    vehicles = int(vehicles)
    if absorbers is not None:
        params = params.with_absorbers(absorbers)
    grip = GripLaw.from_params(params, speed)
    T = grip.duration
    if vehicles > 1:
        if headway is None:
            raise ValueError(f"headway = None: {vehicles} vehicles need a headway, at least one passage, "
                             f"T = {T:.10g} time units")
        headway = float(headway)
        if not (np.isfinite(headway) and headway > 0):
            raise ValueError(f"headway = {headway!r}: must be a finite time > 0, at least one passage, "
                             f"T = {T:.10g} time units")
        if headway < T:
            raise ValueError(
                f"headway = {headway:.6g}: shorter than one passage, so two grips would be on the modelled cable "
                f"at once (the model carries one); the grip takes T = {T:.10g} time units from the left support "
                f"x = {grip.x_start:.6g} to the right one x = {grip.x_end:.6g} at v_T = {grip.speed:.6g}: the shortest "
                f"allowed headway is {T:.10g}")
    t0 = time.perf_counter()
    try:
        prep = prepare(params, speed, solver, operators)
    except OperatorError:
        res = simulate_transit(params, speed, solver, operators=operators)  # the NO_OPERATORS result
        return VehiclesResult.from_passages([res], vehicles, headway, T, [0.0], [0.0], [], res.status, res.message)
    free = None
    passages, carried, starts, gaps = [], [], [], []
    y0 = np.zeros(2 * prep.system.n)
    status, message = TransitStatus.SUCCESS, "success"
    for k in range(vehicles):
        t1 = time.perf_counter()
        st, t_reached, counts, y, a, events = run(prep, y0=y0)
        t2 = time.perf_counter()
        res = TransitResult.from_samples(prep, y, a, st, t_reached, counts,
                                         timing={"prepare_s": (t1 - t0) if k == 0 else 0.0, "integrate_s": t2 - t1},
                                         events=events)
        passages.append(res)
        carried.append(float(np.abs(y0).max()))
        starts.append(k * headway if k else 0.0)
        if not res.ok:
            status, message = res.status, f"passage {k + 1}: {res.message}"
            break
        if k == vehicles - 1:
            break
        if free is None:
            try:
                free = FreeVibration(prep)
            except OperatorError as exc:
                status = TransitStatus.NO_OPERATORS
                message = f"free vibration after passage {k + 1}: {status.message(detail=str(exc))}"
                break
        t3 = time.perf_counter()
        st, y0, info = free.propagate(y[-1], headway - T)
        info["wall_s"] = time.perf_counter() - t3
        gaps.append(info)
        if st != TransitStatus.SUCCESS:
            status, message = st, f"free vibration after passage {k + 1}: {st.message(info['nonlinear'])}"
            break
        t0 = time.perf_counter()
    return VehiclesResult.from_passages(passages, vehicles, headway, T, starts, carried, gaps, status, message)
