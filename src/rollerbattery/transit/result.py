"""The recorded transit: accelerations at the 15 points, absorber strokes and forces, Gamma (Eq. 9).

Accelerations are the acceleration vectors of the points (sheave centres for P_i) in the battery
frame (e1, e2) and their magnitudes |a|. Mean(|a|) is the time average of |a| over the transit
window [0, T], Max(|a|) its largest sample (the paper's Tables 7-8); Gamma (Eq. 9) is the time
integral of |a_C| + |a_B1| + |a_B2| + |a_A1| + ... + |a_A4| over the window (trapezoidal rule
on the samples).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.contracts import TransitData
from ..model.system import POINTS
from .integrator import compiled
from .prepare import Prepared
from .status import TransitStatus

GAMMA_POINTS: tuple[str, ...] = ("C", "B1", "B2", "A1", "A2", "A3", "A4")
"""Points entering Gamma of Eq. 9 for the paper's battery (the sheaves P_i are excluded); another battery:
``System.gamma_points``, its hinges."""


def point_kinematics(prep: Prepared, y: np.ndarray, a: np.ndarray, data: TransitData | None = None) -> np.ndarray:
    """Positions, velocities and accelerations (e1, e2) of the output points (``system.points``) at the samples,
    shape (n_samples, n_points, 3, 2).

    Parameters
    ----------
    prep : Prepared
        The prepared transit.
    y, a : ndarray
        Samples of the state [q, q'] (n_samples, 2n) and of q'' (n_samples, n).
    data : TransitData, optional
        Kernel data (default ``prep.equations.data``; a batch passes each member's).
    """
    eq = prep.equations
    names = eq.point_names
    pts = np.empty((len(prep.t_out), len(names), 3, 2))
    compiled(eq.system.tree).sample_points(prep.t_out, y, a, eq.data if data is None else data, len(names), pts)
    return pts[:, [names.index(p) for p in eq.system.points]]


def point_accelerations(prep: Prepared, y: np.ndarray, a: np.ndarray, data: TransitData | None = None) -> np.ndarray:
    """Acceleration vectors of the output points (``system.points``), shape (n_samples, n_points, 2) (e1, e2).

    Parameters
    ----------
    prep : Prepared
        The prepared transit.
    y, a : ndarray
        Samples of the state [q, q'] (n_samples, 2n) and of q'' (n_samples, n).
    data : TransitData, optional
        Kernel data (default ``prep.equations.data``; a batch passes each member's).
    """
    return point_kinematics(prep, y, a, data)[:, :, 2, :]


def metrics(t: np.ndarray, amag: np.ndarray, gamma_index=None) -> tuple[np.ndarray, np.ndarray, float]:
    """Mean(|a|), Max(|a|) per point and Gamma from magnitudes ``amag`` (n_samples, n_points).

    Parameters
    ----------
    t : ndarray, shape (n_samples,)
        sample times
    amag : ndarray, shape (n_samples, n_points)
        acceleration magnitudes of the output points
    gamma_index : sequence of int, optional
        columns of the points of Gamma (default: the paper's :data:`GAMMA_POINTS` among :data:`POINTS`)
    """
    T = t[-1] - t[0]
    integ = np.trapezoid(amag, t, axis=0)
    gi = [POINTS.index(p) for p in GAMMA_POINTS] if gamma_index is None else list(gamma_index)
    return integ / T, amag.max(axis=0), float(integ[gi].sum())


@dataclass
class TransitResult:
    """Outcome of :func:`~rollerbattery.transit.simulate.simulate_transit`.

    Attributes
    ----------
    time : ndarray, shape (n_samples,)
    acceleration : ndarray, shape (n_samples, n_points, 2)
        Acceleration vectors of the points (P1..P8, A1..A4, B1, B2, C for the paper's battery; battery frame e1, e2).
    q : ndarray, shape (n_samples, n)
        Generalized coordinates (names in ``dofs``).
    dofs : tuple of str
    absorbers : tuple of str
        Installed absorbers.
    stroke, spring_force, damper_force : ndarray, shape (n_samples, n_absorbers)
        Absorber strokes delta and the spring and damper forces on the absorber masses.
    theta_cab, b : ndarray, shape (n_samples,)
        The cabin's swing angle and suspension elongation (paper's coordinates).
    h : ndarray, shape (n_samples, n_rollers)
        Grip separations h_i(t) (Eqs. 1-2).
    mean, max : ndarray, shape (n_points,)
        Mean(|a|) and Max(|a|) per point (Tables 7-8); NaN when the integration failed.
    gamma : float
        Eq. 9; NaN when the integration failed.
    status : TransitStatus
        :attr:`TransitStatus.SUCCESS` (0) or the failure.
    message : str
    speed : float
    counts : dict
        Work counts ``nfev``, ``n_accepted``, ``n_rejected``.
    timing : dict
        Wall times (s) of preparation and integration.
    solver : dict
        The solver settings.
    points : tuple of str
        Names of the output points (rollers, then hinges).
    rollers : tuple of str
        P1..Pn.
    contact_force : ndarray, shape (n_samples, n_rollers)
        Roller-rope contact force F_i(t), static load included, positive while pressing
        (:mod:`~rollerbattery.transit.contact`); negative values are lift-off that the bilateral springs hide.
    static_load : ndarray, shape (n_rollers,)
        Static roller loads F_i,static (:func:`rollerbattery.model.statics.static_loads`).
    cabin_acceleration : ndarray, shape (n_samples, 2)
        The cabin's acceleration along the horizontal and the vertical (u_cab'', w_cab''; gravity not
        included), for :meth:`comfort`.
    contact : str
        ``"bilateral"`` or ``"unilateral"`` (``transit.contact``).
    events : ContactEvents or None
        The located lift-offs and touch-downs of a unilateral contact.
    gap : ndarray, shape (n_samples, n_rollers) or None
        Rope-roller gap of a unilateral contact (zero while the roller presses; lengths L_b).
    """

    time: np.ndarray
    acceleration: np.ndarray
    q: np.ndarray
    dofs: tuple[str, ...]
    absorbers: tuple[str, ...]
    stroke: np.ndarray
    spring_force: np.ndarray
    damper_force: np.ndarray
    theta_cab: np.ndarray
    b: np.ndarray
    h: np.ndarray
    mean: np.ndarray
    max: np.ndarray
    gamma: float
    status: TransitStatus
    message: str
    speed: float
    counts: dict = field(default_factory=dict)
    timing: dict = field(default_factory=dict)
    solver: dict = field(default_factory=dict)
    points: tuple[str, ...] = POINTS
    rollers: tuple[str, ...] = POINTS[:8]
    contact_force: np.ndarray | None = None
    static_load: np.ndarray | None = None
    cabin_acceleration: np.ndarray | None = None
    contact: str = "bilateral"
    events: Any = None
    gap: np.ndarray | None = None

    @classmethod
    def from_samples(cls, prep: Prepared, y: np.ndarray, a: np.ndarray, status: int, t_reached: float,
                     counts: dict, timing: dict | None = None, message: str | None = None,
                     events=None) -> "TransitResult":
        """Assemble the result from the integrator's samples.

        A failed integration (any status but ``SUCCESS``) keeps its time histories up to ``t_reached`` (NaN beyond),
        but Mean, Max and Gamma are NaN: they are statistics of the whole window, and a part of it
        would understate them.

        Parameters
        ----------
        prep : Prepared
            The prepared transit.
        y, a : ndarray
            State and q'' samples from :func:`~rollerbattery.transit.simulate.run`.
        status : TransitStatus or int
            Integrator status (an integer value of :class:`TransitStatus`).
        t_reached : float
            Time reached.
        counts : dict
            Work counts.
        timing : dict, optional
            Wall times.
        message : str, optional
            Status message (default: :meth:`TransitStatus.message` of ``status`` at ``t_reached``).
        events : ContactEvents, optional
            The contact events of a unilateral contact (from :func:`~rollerbattery.transit.simulate.run`).
        """
        status = TransitStatus(status)
        eq = prep.equations
        sysm = eq.system
        n = sysm.n
        t = prep.t_out
        kin = point_kinematics(prep, y, a)
        acc = kin[:, :, 2, :]
        amag = np.linalg.norm(acc, axis=-1)
        ok = np.isfinite(amag).all(axis=1)
        if status is TransitStatus.SUCCESS and ok.any():
            mean, mx, gamma = metrics(t[ok], amag[ok], sysm.gamma_index)
        else:
            mean, mx = np.full(len(sysm.points), np.nan), np.full(len(sysm.points), np.nan)
            gamma = float("nan")
        gen = eq.kernels
        forces = np.empty((len(t), len(gen.BATTERY_FORCES)))
        compiled(sysm.tree).sample_forces(np.nan_to_num(y), eq.data, forces)
        ab = sysm.absorbers
        stroke = np.stack([y[:, sysm.index(f"delta_{x}")] for x in ab], axis=1) if ab else np.zeros((len(t), 0))
        spring = np.stack([forces[:, gen.BATTERY_FORCES.index(f"spring_{x}")] for x in ab], axis=1) if ab \
            else np.zeros((len(t), 0))
        damper = np.stack([forces[:, gen.BATTERY_FORCES.index(f"damper_{x}")] for x in ab], axis=1) if ab \
            else np.zeros((len(t), 0))
        th, bb = _cabin_coordinates(eq, t, y[:, :n])
        h = eq.grip(t)[0]
        from ..model.statics import roller_loads
        from .contact import ContactEvents, contact_forces

        F0 = eq.data.static_load if eq.unilateral else roller_loads(sysm.params)  # solved once per transit
        Fc = contact_forces(sysm, y[:, :n], h, F0, roller_e2=kin[:, :len(sysm.rollers), 0, 1])
        gap = None
        if eq.unilateral:  # an open contact carries no force; its bilateral force -K x the gap
            events = events if events is not None else ContactEvents.none()
            is_open = events.open_at(t, len(sysm.rollers))
            K = sysm.params.cable.contact_stiffness
            gap = np.where(is_open, np.maximum(-Fc, 0.0) / K, 0.0)
            gap[~np.isfinite(Fc)] = np.nan
            Fc = np.where(is_open, 0.0, Fc)
        s = prep.solver
        return cls(time=t, acceleration=acc, q=y[:, :n].copy(), dofs=sysm.dofs, absorbers=ab, stroke=stroke,
                   spring_force=spring, damper_force=damper, theta_cab=th, b=bb, h=h, mean=mean, max=mx,
                   gamma=gamma, status=status, message=message or status.message(t_reached),
                   speed=float(eq.speed), counts=counts, timing=timing or {},
                   solver={"method": s.method, "rtol": s.rtol, "atol": s.atol, "sample_rate": s.sample_rate,
                           "max_step": s.max_step, "subdivisions": s.subdivisions},
                   points=sysm.points, rollers=sysm.rollers, contact_force=Fc, static_load=F0,
                   cabin_acceleration=a[:, [sysm.index("u_cab"), sysm.index("w_cab")]].copy(),
                   contact=sysm.params.transit.contact, events=events if eq.unilateral else None, gap=gap)

    # -- views ------------------------------------------------------------------------------------
    @property
    def ok(self) -> bool:
        """True when the integration reached the end of the window."""
        return self.status == TransitStatus.SUCCESS

    @property
    def acceleration_magnitude(self) -> np.ndarray:
        """|a| of the points, shape (n_samples, n_points)."""
        return np.linalg.norm(self.acceleration, axis=-1)

    def table(self) -> dict[str, dict[str, float]]:
        """{point: {"mean": Mean(|a|), "max": Max(|a|)}} for every point (NaN after a failure)."""
        return {p: {"mean": float(self.mean[k]), "max": float(self.max[k])} for k, p in enumerate(self.points)}

    def contact_table(self) -> dict[str, dict[str, float]]:
        """Per roller: static load, min and max of F_i(t), amplification max F / F_static, lift-off margin min F / F_static.

        A margin below 0 means the rope would lift off that roller (the bilateral contact pulls instead).
        A unilateral contact adds ``lift_offs`` (the located events), ``lifted_time`` (their total duration)
        and ``max_gap`` (the largest rope-roller gap at the samples, lengths L_b); its margin is 0 at a roller
        that lifted off. NaN after a failed transit.
        """
        if self.contact_force is None or self.static_load is None:
            return {}
        out = {}
        ok = np.isfinite(self.contact_force).all(axis=1)
        for k, r in enumerate(self.rollers):
            F0 = float(self.static_load[k])
            Fk = self.contact_force[ok, k] if self.ok and ok.any() else np.array([np.nan])
            lo, hi = float(np.min(Fk)), float(np.max(Fk))
            out[r] = {"static": F0, "min": lo, "max": hi, "amplification": hi / F0, "margin": lo / F0}
        if self.contact == "unilateral" and self.events is not None:
            rows = self.events.summary(len(self.rollers), float(self.time[-1]))
            for k, r in enumerate(self.rollers):
                g = self.gap[ok, k] if self.ok and ok.any() else np.array([np.nan])
                out[r].update(rows[k] if self.ok else {"lift_offs": None, "lifted_time": np.nan})
                out[r]["max_gap"] = float(np.max(g))
        return out

    def comfort(self, scales) -> dict[str, Any]:
        """Passenger comfort of the cabin's accelerations by ISO 2631-1 (:mod:`rollerbattery.comfort`), in SI.

        The vertical acceleration is weighted by Wk, the horizontal by Wd, both along the fixed axes (the
        cabin's swing, a few degrees, is neglected). The weightings are defined in Hz, so the scales of a
        tower are needed.

        Parameters
        ----------
        scales : Scales
            the SI scales (:meth:`rollerbattery.tower.Tower.scales`)

        Returns
        -------
        dict
            ``{"vertical": ComfortResult.to_dict(), "horizontal": ...}``; empty after a failed transit
        """
        from ..comfort import evaluate

        if not self.ok or self.cabin_acceleration is None:
            return {}
        t = scales.to_si(self.time, "time")
        acc = scales.to_si(self.cabin_acceleration, "acceleration")
        dt = float(np.median(np.diff(t)))  # the samples are uniform but for the last, at the end of the window
        tu = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)
        return {"vertical": evaluate(tu, np.interp(tu, t, acc[:, 1]), "Wk").to_dict(),
                "horizontal": evaluate(tu, np.interp(tu, t, acc[:, 0]), "Wd").to_dict()}

    def to_dict(self) -> dict[str, Any]:
        """Plain-data summary (no time histories), JSON-ready: NaN (a failed transit) becomes ``None``."""
        points = {p: {k: _finite_or_none(v) for k, v in row.items()} for p, row in self.table().items()}
        contact = {r: {k: _finite_or_none(v) for k, v in row.items()} for r, row in self.contact_table().items()}
        return {"points": points, "gamma": _finite_or_none(self.gamma), "status": int(self.status),
                "message": self.message, "speed": self.speed, "absorbers": list(self.absorbers),
                "contact": contact, "contact_mode": self.contact, "counts": self.counts, "timing": self.timing, "solver": self.solver}

    def to_dataset(self):
        """The time histories as an xarray Dataset (coords ``time``, ``point``, ``absorber``, ...)."""
        import xarray as xr

        ds = xr.Dataset(
            {
                "acceleration": (("time", "point", "component"), self.acceleration),
                "acceleration_magnitude": (("time", "point"), self.acceleration_magnitude),
                "q": (("time", "dof"), self.q),
                "stroke": (("time", "absorber"), self.stroke),
                "spring_force": (("time", "absorber"), self.spring_force),
                "damper_force": (("time", "absorber"), self.damper_force),
                "theta_cab": (("time",), self.theta_cab),
                "b": (("time",), self.b),
                "h": (("time", "roller"), self.h),
                "mean_abs_acceleration": (("point",), self.mean),
                "max_abs_acceleration": (("point",), self.max),
                **({} if self.cabin_acceleration is None else {
                    "cabin_acceleration": (("time", "direction"), self.cabin_acceleration)}),
                **({} if self.contact_force is None else {
                    "contact_force": (("time", "roller"), self.contact_force),
                    "static_load": (("roller",), self.static_load)}),
                **({} if self.gap is None else {"gap": (("time", "roller"), self.gap)}),
                **({} if self.events is None else {
                    "event_time": (("event",), self.events.time),
                    "event_roller": (("event",), np.array([self.rollers[i] for i in self.events.roller], dtype=str)),
                    "event_lift_off": (("event",), self.events.lift_off.astype(np.int8))}),
            },
            coords={"time": self.time, "point": list(self.points), "component": ["e1", "e2"],
                    "absorber": list(self.absorbers), "dof": list(self.dofs),
                    "roller": list(self.rollers), "direction": ["horizontal", "vertical"]},
            attrs={"gamma": self.gamma, "status": int(self.status), "message": self.message, "speed": self.speed,
                   **{f"solver_{k}": v for k, v in self.solver.items()},
                   **{f"count_{k}": v for k, v in self.counts.items()},
                   "contact": self.contact, "units": "nondimensional (lengths L_b, time 1/omega_c)"},
        )
        ds["acceleration"].attrs["long_name"] = "acceleration vector in the battery frame (e1, e2)"
        ds["stroke"].attrs["long_name"] = "absorber stroke delta"
        if self.contact_force is not None:
            ds["contact_force"].attrs["long_name"] = "roller-rope contact force, static load included (> 0: pressing)"
        return ds

    def to_netcdf(self, path) -> None:
        """Write :meth:`to_dataset` to a netCDF file.

        Parameters
        ----------
        path : str or Path
            file to write
        """
        self.to_dataset().to_netcdf(path)

    def plot(self, kind: str = "acceleration", points=None, reference: "TransitResult | None" = None, path=None):
        """Accelerations (paper Figs. 16-18) or absorber cycles (Figs. 19-21).

        Parameters
        ----------
        kind : {"acceleration", "cycles"}
            What to draw.
        points : sequence of str, optional
            Points (``acceleration``) or absorbers (``cycles``) to draw (default: all).
        reference : TransitResult, optional
            Drawn in grey behind (e.g. the uncontrolled transit).
        path : str or Path, optional
            Save the figure there.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .plotting import plot_transit

        return plot_transit(self, kind, points, reference, path)


def _finite_or_none(x: float) -> float | None:
    """``x`` as a float (an int stays an int), ``None`` when it is not finite or None (JSON has no NaN)."""
    if x is None or isinstance(x, (int, np.integer)):
        return None if x is None else int(x)
    return float(x) if np.isfinite(x) else None


def _cabin_coordinates(eq, t: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """theta_cab and b of the paper from the cabin's displacement and the grip point."""
    p = eq.system.params
    cab, phi = p.cabin, p.geometry.phi_R
    evert = np.array([np.sin(phi), np.cos(phi)])
    ehor = np.array([np.cos(phi), -np.sin(phi)])
    b0 = cab.mass * cab.gravity / cab.suspension_stiffness
    sysm = eq.system
    iu, iw = sysm.index("u_cab"), sysm.index("w_cab")
    nodes = sysm.nodes
    xT = nodes[0] + eq.speed * t
    e = eq.segment(t)
    Na = (nodes[e + 1] - xT) / (nodes[e + 1] - nodes[e])
    qz = np.concatenate([q, np.zeros((len(t), 1))], axis=1)  # column -1: a fixed support node
    ia, ib = eq.node_dof[e], eq.node_dof[e + 1]
    rows = np.arange(len(t))
    wT = Na * qz[rows, ia] + (1 - Na) * qz[rows, ib]
    s = q[:, [iu]] * ehor + q[:, [iw]] * evert - (cab.arm_length + b0) * evert - wT[:, None] * np.array([0.0, 1.0])
    ell = np.linalg.norm(s, axis=1)
    theta = np.arctan2(s @ ehor, -(s @ evert))
    return theta, ell - cab.arm_length



@dataclass
class VehiclesResult:
    """Outcome of :func:`~rollerbattery.transit.simulate.simulate_vehicles`: successive passages.

    Attributes
    ----------
    passages : list of TransitResult
        The passages run, in order (fewer than ``vehicles`` when one failed); each on its own time axis
        [0, T] from its grip's start at the left support.
    vehicles : int
        Number of vehicles asked for.
    headway : float or None
        Time between two vehicles (nondimensional); None for one vehicle.
    duration : float
        Duration T of one passage (nondimensional time).
    start_time : ndarray, shape (n_passages,)
        Start of each passage, k ``headway``.
    carried : ndarray, shape (n_passages,)
        max |y| of the state [q, q'] each passage starts from (0 for the first: the static equilibrium).
    free : list of dict
        The free vibration after each passage but the last (:meth:`FreeVibration.propagate`'s ``info``
        and its wall time ``wall_s``).
    status : TransitStatus
        :attr:`TransitStatus.SUCCESS` when every passage and free vibration succeeded, else the first failure.
    message : str
        ``"success"``, or which passage (or free vibration) failed and how.
    """

    passages: list
    vehicles: int
    headway: float | None
    duration: float
    start_time: np.ndarray
    carried: np.ndarray
    free: list
    status: TransitStatus
    message: str

    @classmethod
    def from_passages(cls, passages, vehicles: int, headway: float | None, duration: float, start_time, carried,
                      free, status, message: str) -> "VehiclesResult":
        """Assemble the result.

        Parameters
        ----------
        passages : list of TransitResult
            the passages run
        vehicles : int
            vehicles asked for
        headway : float or None
            time between vehicles (nondimensional)
        duration : float
            duration T of a passage (nondimensional)
        start_time, carried : sequence of float
            per passage: start time and max |y| of the initial state
        free : list of dict
            the free vibrations between passages
        status : TransitStatus or int
            overall outcome
        message : str
            overall message
        """
        return cls(passages=list(passages), vehicles=int(vehicles), headway=None if headway is None else float(headway),
                   duration=float(duration), start_time=np.asarray(start_time, dtype=float),
                   carried=np.asarray(carried, dtype=float), free=list(free), status=TransitStatus(status),
                   message=message)

    # -- views ------------------------------------------------------------------------------------
    @property
    def ok(self) -> bool:
        """True when all ``vehicles`` passages ran to the end of their windows."""
        return self.status == TransitStatus.SUCCESS and len(self.passages) == self.vehicles

    @property
    def points(self) -> tuple[str, ...]:
        """Names of the output points (rollers, then hinges)."""
        return self.passages[0].points

    @property
    def envelope(self) -> np.ndarray:
        """Max(|a|) per passage and point, shape (n_passages, n_points) (NaN for a failed passage)."""
        return np.array([r.max for r in self.passages])

    @property
    def mean(self) -> np.ndarray:
        """Mean(|a|) per passage and point, shape (n_passages, n_points)."""
        return np.array([r.mean for r in self.passages])

    @property
    def gamma(self) -> np.ndarray:
        """Gamma (Eq. 9) of each passage, shape (n_passages,)."""
        return np.array([r.gamma for r in self.passages])

    @property
    def peak(self) -> np.ndarray:
        """Largest Max(|a|) over the points in each passage, shape (n_passages,)."""
        env = self.envelope
        return np.array([np.max(row) if np.isfinite(row).all() else np.nan for row in env])

    @property
    def peak_point(self) -> list[str | None]:
        """The point of :attr:`peak` in each passage (None for a failed passage)."""
        return [self.points[int(np.argmax(row))] if np.isfinite(row).all() else None for row in self.envelope]

    @property
    def build_up(self) -> float:
        """Build-up ratio: the last passage's peak over the first's (NaN unless every passage ran)."""
        if not self.ok:
            return float("nan")
        pk = self.peak
        return float(pk[-1] / pk[0])

    def to_dict(self) -> dict[str, Any]:
        """Plain-data summary (no time histories), JSON-ready: NaN becomes ``None``."""
        rows = []
        for k, r in enumerate(self.passages):
            d = r.to_dict()
            rows.append({"passage": k + 1, "start_time": float(self.start_time[k]), "carried": float(self.carried[k]),
                         "peak": _finite_or_none(self.peak[k]), "peak_point": self.peak_point[k],
                         "gamma": d["gamma"], "status": d["status"], "message": d["message"], "points": d["points"],
                         "contact": d["contact"], "counts": d["counts"], "timing": d["timing"]})
        first = self.passages[0]
        return {"vehicles": self.vehicles, "passages_run": len(self.passages), "headway": self.headway,
                "passage_duration": self.duration, "build_up": _finite_or_none(self.build_up),
                "status": int(self.status), "message": self.message, "speed": first.speed,
                "absorbers": list(first.absorbers), "solver": first.solver, "passages": rows,
                "free_vibration": self.free,
                "units": "nondimensional (lengths L_b, time 1/omega_c)"}

    def to_dataset(self):
        """Per passage: peak, Gamma, Mean and Max(|a|) per point (the envelope), |a|(t) and F_i(t) (xarray).

        Coordinates ``passage`` (1..n), ``point``, ``roller`` and ``time`` (within a passage, the same grid for all).
        """
        import xarray as xr

        rs = self.passages
        amag = np.stack([r.acceleration_magnitude for r in rs])
        data = {
            "peak": (("passage",), self.peak),
            "gamma": (("passage",), self.gamma),
            "start_time": (("passage",), self.start_time),
            "carried": (("passage",), self.carried),
            "mean_abs_acceleration": (("passage", "point"), self.mean),
            "envelope": (("passage", "point"), self.envelope),
            "acceleration_magnitude": (("passage", "time", "point"), amag),
        }
        if all(r.contact_force is not None for r in rs):
            data["contact_force"] = (("passage", "time", "roller"), np.stack([r.contact_force for r in rs]))
        ds = xr.Dataset(data, coords={"passage": np.arange(1, len(rs) + 1), "time": rs[0].time,
                                      "point": list(self.points), "roller": list(rs[0].rollers)},
                        attrs={"vehicles": self.vehicles, "headway": np.nan if self.headway is None else self.headway,
                               "passage_duration": self.duration, "build_up": self.build_up, "status": int(self.status),
                               "message": self.message, "speed": rs[0].speed,
                               "units": "nondimensional (lengths L_b, time 1/omega_c)"})
        ds["envelope"].attrs["long_name"] = "Max(|a|) per passage and point"
        ds["peak"].attrs["long_name"] = "largest Max(|a|) over the points, per passage"
        ds["carried"].attrs["long_name"] = "max |[q, q']| of the state a passage starts from"
        return ds

    def to_netcdf(self, path) -> None:
        """Write :meth:`to_dataset` to a netCDF file.

        Parameters
        ----------
        path : str or Path
            file to write
        """
        self.to_dataset().to_netcdf(path)

    def plot(self, path=None):
        """The envelope: Max(|a|) per point, one line per passage.

        Parameters
        ----------
        path : str or Path, optional
            save the figure there

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4))
        x = np.arange(len(self.points))
        for k, row in enumerate(self.envelope):
            ax.plot(x, row, marker="o", label=f"passage {k + 1}")
        ax.set_xticks(x, self.points)
        ax.set_ylabel("Max |a| (nondimensional)")
        ax.set_title(f"{len(self.passages)} vehicles, headway {self.headway:g}" if self.headway is not None
                     else "one vehicle")
        ax.legend()
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
        return fig
