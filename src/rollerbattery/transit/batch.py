"""Many absorber designs on one transit, in parallel: the hot path of the nonlinear design.

A :class:`TransitBatch` prepares the model, the speed, the solver and the exponential operators
once; :meth:`TransitBatch.evaluate` then integrates a whole population of absorber tunings in
parallel threads (a thread pool over a compiled member kernel that releases the GIL; ``threads``
caps them) and returns per-member Gamma, Mean
and Max(|a|) of the 15 points, a status code and a message. A member that diverges or whose
step size collapses is reported in its status, never raised, and its Gamma, Mean and Max are NaN.

A design is a row of five numbers per tuned absorber, in the order of :data:`DESIGN_FIELDS`
(f, zeta, xi_k, xi_d, x), the absorbers in the order of ``TransitBatch.absorbers``; the masses
stay those of the parameters (paper: Table 2).
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..model.system import POINTS
from ..parameters import MIN_STROKE_SCALE, Absorber, Parameters
from ..model.contracts import ContactData
from .integrator import compiled
from .operators import ModalOperators
from .prepare import Prepared, cached_operators, prepare
from .solver import Solver
from .status import TransitStatus

__all__ = ["TransitBatch", "BatchResult", "DESIGN_FIELDS"]

DESIGN_FIELDS: tuple[str, ...] = ("f", "zeta", "xi_k", "xi_d", "x")
"""The five tuning parameters of one absorber in a design row."""

_RANGES = {"f": (0.0, 100.0, False), "zeta": (0.0, 10.0, True), "xi_k": (-1.0, 1.0, False),
           "xi_d": (-1.0, 1.0, False), "x": (MIN_STROKE_SCALE, 100.0, True)}
"""(low, high, low included) of each design field, as the fields of :class:`~rollerbattery.parameters.Absorber`."""


@dataclass
class BatchResult:
    """Per-member outcome of :meth:`TransitBatch.evaluate`.

    Attributes
    ----------
    gamma : ndarray, shape (N,)
        Eq. 9 (NaN for a failed member).
    mean, max : ndarray, shape (N, 15)
        Mean(|a|) and Max(|a|) of P1..P8, A1..A4, B1, B2, C (NaN for a failed member, as Gamma).
    status : ndarray of int64, shape (N,)
        Integer values of :class:`~rollerbattery.transit.status.TransitStatus`: ``SUCCESS`` (0), an
        integrator failure (1-3) or ``INVALID_PARAMETERS`` (4, not integrated).
    messages : list of str
        Human-readable status per member.
    nfev : ndarray of int, shape (N,)
        Right-hand-side evaluations per member.
    wall_s : float
        Wall time of the batch.
    points : tuple of str
        The output points (columns of ``mean`` and ``max``).
    margin : ndarray, shape (N, n_rollers), optional
        Each roller's smallest contact margin min_t F_i / F_i,static (bilateral contact; < 0: the rope would
        lift off; NaN for a failed member).
    rollers : tuple of str
        The rollers (columns of ``margin``).
    """

    gamma: np.ndarray
    mean: np.ndarray
    max: np.ndarray
    status: np.ndarray
    messages: list[str]
    nfev: np.ndarray
    wall_s: float
    points: tuple[str, ...] = field(default=POINTS)
    margin: np.ndarray | None = None
    rollers: tuple[str, ...] = field(default=POINTS[:8])

    @property
    def min_margin(self) -> np.ndarray:
        """Smallest lift-off margin min F/F_static over the rollers of each member, shape (N,) (NaN: failed)."""
        if self.margin is None:
            return np.full(self.gamma.shape, np.nan)
        return np.min(self.margin, axis=1)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (lists), JSON-ready: the NaN of a failed member becomes ``None``."""
        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {"gamma": [num(g) for g in self.gamma],
                "status": self.status.tolist(), "messages": list(self.messages), "nfev": self.nfev.tolist(),
                "wall_s": self.wall_s, "points": list(self.points),
                "max": [[num(x) for x in row] for row in self.max],
                "mean": [[num(x) for x in row] for row in self.mean],
                **({} if self.margin is None else {
                    "rollers": list(self.rollers), "margin": [[num(x) for x in row] for row in self.margin]})}


def contact_data(system, point_names) -> ContactData:
    """The :class:`~rollerbattery.model.contracts.ContactData` of a system (static loads of its parameters).

    Parameters
    ----------
    system : System
        The model with the vehicle.
    point_names : sequence of str
        Names of the rows of ``transit_points`` (``BATTERY_POINTS``).
    """
    from ..model.statics import roller_loads

    tree = system.tree
    return ContactData(np.array([list(point_names).index(r) for r in system.rollers], dtype=np.int64),
                       np.array([system.index(f"X_{k + 1}") for k in system.roller_nodes], dtype=np.int64),
                       np.array([tree.nodes[r].y for r in system.rollers], dtype=float),
                       roller_loads(system.params), float(tree.sign),
                       float(system.params.cable.contact_stiffness))


class TransitBatch:
    """Evaluate absorber designs on the transit of one parameter set, speed and solver.

    Parameters
    ----------
    params : Parameters
        Model parameters; its installed absorbers (``params.absorbers``) are the ones tuned,
        with their masses.
    speed : float, optional
        Vehicle speed v_T (default ``params.transit.speed``).
    solver : Solver, optional
        Must use ``method="etd4"`` (the batch kernel is the exponential integrator).
    reference : Parameters, optional
        Parameters whose linearization gives the exponential operators (default ``params``):
        any reference gives the same answer to the tolerance; one close to the designs gives
        longer steps.
    operators : ModalOperators, optional
        Ready-made operators (overrides ``reference``).
    """

    def __init__(self, params: Parameters, speed: float | None = None, solver: Solver | None = None,
                 reference: Parameters | None = None, operators: ModalOperators | None = None) -> None:
        solver = solver or Solver()
        if solver.method != "etd4":
            raise ValueError(f"TransitBatch needs solver method 'etd4', got {solver.method!r}")
        ref = reference if reference is not None else params
        if set(ref.absorbers) != set(params.absorbers):
            raise ValueError("reference parameters must install the same absorbers as params")
        if operators is None:
            operators = cached_operators(ref.model_dump_json(), float(speed or params.transit.speed),
                                         solver.subdivisions)
        self.params = params
        self.solver = solver
        self.prep: Prepared = prepare(params, speed, solver, operators)
        self.absorbers: tuple[str, ...] = self.prep.system.absorbers
        self._base = self.prep.system.p_battery.copy()
        names = self.prep.equations.point_names
        sysm = self.prep.system
        self.points: tuple[str, ...] = sysm.points
        self._idx15 = np.array([names.index(p) for p in sysm.points], dtype=np.int64)
        self._gmask = np.array([p in sysm.gamma_points for p in sysm.points], dtype=np.bool_)
        self.rollers: tuple[str, ...] = sysm.rollers
        self._contact = contact_data(sysm, names)
        self._npts = len(names)

    # -- designs ------------------------------------------------------------------------------------
    @property
    def n_parameters(self) -> int:
        """Length of a design row (5 per tuned absorber)."""
        return len(DESIGN_FIELDS) * len(self.absorbers)

    @property
    def parameter_names(self) -> list[str]:
        """Names of the design-row entries, e.g. ``f_A1, zeta_A1, xi_k_A1, ...``."""
        return [f"{f}_{a}" for a in self.absorbers for f in DESIGN_FIELDS]

    def design_row(self, absorbers: dict[str, Absorber]) -> np.ndarray:
        """The design row of a dict of absorbers (all installed sites must be given).

        Parameters
        ----------
        absorbers : dict of str to Absorber
            one absorber per tuned site
        """
        missing = [a for a in self.absorbers if a not in absorbers]
        if missing:
            raise ValueError(f"design lacks absorbers {missing}")
        return np.array([getattr(absorbers[a], f) for a in self.absorbers for f in DESIGN_FIELDS], dtype=float)

    def absorbers_from_row(self, row: np.ndarray) -> dict[str, Absorber]:
        """Absorber objects (masses from the parameters) of a design row (validated).

        Parameters
        ----------
        row : ndarray, shape (5 n_absorbers,)
            a design row
        """
        row = np.asarray(row, dtype=float)
        out = {}
        for k, a in enumerate(self.absorbers):
            vals = dict(zip(DESIGN_FIELDS, row[5 * k: 5 * k + 5]))
            out[a] = Absorber(mass=self.params.absorbers[a].mass, **{f: float(v) for f, v in vals.items()})
        return out

    def parameter_vectors(self, X: np.ndarray) -> tuple[np.ndarray, list[str | None]]:
        """Battery parameter vectors of design rows, and a reason for each row out of range.

        Parameters
        ----------
        X : ndarray, shape (N, 5 n_absorbers)
            Design rows.

        Returns
        -------
        P : ndarray, shape (N, len(System.battery_params))
        reasons : list of (str or None)
            ``None`` for a valid row, else the first field out of range.
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.n_parameters:
            raise ValueError(f"design rows have {X.shape[1]} entries; expected {self.n_parameters} "
                             f"({', '.join(self.parameter_names)})")
        P = np.repeat(self._base[None, :], X.shape[0], axis=0)
        reasons: list[str | None] = [None] * X.shape[0]
        ix = {name: i for i, name in enumerate(self.prep.system.battery_params)}
        for k, a in enumerate(self.absorbers):
            m = self.params.absorbers[a].mass
            cols = {f: X[:, 5 * k + j] for j, f in enumerate(DESIGN_FIELDS)}
            for f, (lo, hi, closed) in _RANGES.items():
                v = cols[f]
                bad = ~np.isfinite(v) | (v >= hi) | ((v < lo) if closed else (v <= lo))
                for i in np.nonzero(bad)[0]:
                    if reasons[i] is None:
                        br = "[" if closed else "("
                        reasons[i] = f"{f}_{a} = {v[i]!r} outside {br}{lo}, {hi})"
            P[:, ix[f"k_{a}"]] = (2 * np.pi * cols["f"]) ** 2 * m
            P[:, ix[f"c_{a}"]] = 4 * np.pi * cols["zeta"] * cols["f"] * m
            P[:, ix[f"xik_{a}"]] = cols["xi_k"]
            P[:, ix[f"xid_{a}"]] = cols["xi_d"]
            P[:, ix[f"x_{a}"]] = np.where(cols["x"] > 0, cols["x"], 1.0)
        return P, reasons

    # -- evaluation ---------------------------------------------------------------------------------
    def evaluate(self, X: np.ndarray | Sequence[dict[str, Absorber]], threads: int | None = None) -> BatchResult:
        """Integrate the transit of every design in parallel.

        Parameters
        ----------
        X : ndarray, shape (N, 5 n_absorbers), or sequence of absorber dicts
            The designs.
        threads : int, optional
            Number of threads (default: the machine's CPU count).

        Returns
        -------
        BatchResult
        """
        if not isinstance(X, np.ndarray) and len(X) and isinstance(X[0], dict):
            X = np.array([self.design_row(d) for d in X])
        t0 = time.perf_counter()
        P, reasons = self.parameter_vectors(X)
        N = P.shape[0]
        valid = np.array([r is None for r in reasons])
        Pv = np.ascontiguousarray(P[valid])
        Nv = Pv.shape[0]
        g = np.full(Nv, np.nan)
        mean = np.full((Nv, len(self.points)), np.nan)
        mx = np.full((Nv, len(self.points)), np.nan)
        st = np.zeros(Nv, dtype=np.int64)
        mg = np.full((Nv, len(self.rollers)), np.nan)
        nf = np.zeros(Nv, dtype=np.int64)
        tr = np.zeros(Nv)
        if Nv:
            prep, s = self.prep, self.solver
            fn = compiled(prep.system.tree).etd4_member
            args = (prep.equations.grip.duration, prep.intervals, s.step_control(2 * prep.system.n), prep.t_out,
                    prep.equations.data, prep.arrays, self._npts, self._idx15, self._gmask)

            events = True if prep.equations.unilateral else None  # None: the member compiled without events

            def one(i: int) -> None:
                try:
                    g[i], st[i], nf[i], tr[i] = fn(Pv[i], *args, mean[i], mx[i], self._contact, mg[i], events)
                except ZeroDivisionError:  # the compiled model divided by zero: a diverged member
                    g[i], st[i], tr[i] = np.nan, TransitStatus.DIVERGED, np.nan
                    mean[i], mx[i], mg[i] = np.nan, np.nan, np.nan

            n_threads = (os.cpu_count() or 1) if threads is None else max(1, int(threads))
            if n_threads == 1 or Nv == 1:
                for i in range(Nv):
                    one(i)
            else:
                with concurrent.futures.ThreadPoolExecutor(max_workers=min(n_threads, Nv)) as ex:
                    list(ex.map(one, range(Nv)))
        G = np.full(N, np.nan)
        MEAN = np.full((N, len(self.points)), np.nan)
        MAX = np.full((N, len(self.points)), np.nan)
        MG = np.full((N, len(self.rollers)), np.nan)
        ST = np.full(N, TransitStatus.INVALID_PARAMETERS, dtype=np.int64)
        NF = np.zeros(N, dtype=np.int64)
        G[valid], MEAN[valid], MAX[valid], ST[valid], NF[valid], MG[valid] = g, mean, mx, st, nf, mg
        msgs: list[str] = []
        j = 0
        for i in range(N):
            if not valid[i]:
                msgs.append(TransitStatus.INVALID_PARAMETERS.message(detail=reasons[i]))
                continue
            msgs.append(TransitStatus(int(st[j])).message(tr[j]))
            j += 1
        return BatchResult(G, MEAN, MAX, ST, msgs, NF, time.perf_counter() - t0, self.points, MG, self.rollers)

    def __call__(self, X: np.ndarray) -> tuple[np.ndarray, list[str | None]]:
        """Batched objective for :func:`rollerbattery.design.evolution.evolve`: (Gamma, reasons)."""
        r = self.evaluate(X)
        ok = r.status == TransitStatus.SUCCESS
        reasons = [None if k else msg for k, msg in zip(ok, r.messages)]
        return np.where(ok, r.gamma, np.inf), reasons
