"""Static equilibrium of a roller battery under the rope: the roller loads and the balancer rotations.

Textbook statics of a string over pulleys and of pinned levers; nothing else enters.

The rope
    A string of constant tension T (frictionless rollers: a frictionless sheave does not change the
    tension) runs from left to right over the rollers P1..Pn. Its direction angle in the battery frame
    (e1 along the battery, e2 normal) is phi_0 before P1, phi_k between P_k and P_k+1 and phi_n after
    Pn; at roller k the rope is deviated by alpha_k = |phi_k - phi_k-1| > 0. With e(phi) = (cos phi,
    sin phi) the rope node on roller k is in equilibrium under T e_out - T e_in and the roller's reaction,
    so the **load of the rope on the roller** is

        F_k = T (e_out,k - e_in,k),   |F_k| = 2 T sin(alpha_k / 2),

    normal to the bisector of the two rope directions. The resultant of a contact pressure that is
    normal to the sheave passes through the sheave centre: F_k acts at the centre of roller k.
    Convention (the battery frame): the incoming and the outgoing rope are symmetric about e1, whatever
    the loads: phi_0 = -s alpha/2, phi_k = phi_k-1 + s alpha_k, phi_n = +s alpha/2, with s = tree.sign
    (+1 compression, -1 support) and sum alpha_k = alpha. A compression battery's rope runs below the
    rollers and turns upwards (counter-clockwise) at every roller: its loads point up, +e2 about, towards
    the battery; a support battery's rope runs on top, turns clockwise, and its loads point down (-e2).
    The loads telescope: sum F_k = T (e_out,n - e_in,1) = s 2 T sin(alpha/2) e2, the rope resultant.

The balancers
    Every balancer is pinned at its hinge and free to rotate (frictionless hinges, the root's at the
    beam tip): the moment of all the loads of its subtree about its hinge vanishes. Given the load
    directions, this fixes how each balancer shares its load between its two arms (with the loads
    normal to the arms it is the lever law F_L |x_L - x_b| = F_R |x_R - x_b|); the n - 1 balancers and
    sum alpha_k = alpha fix the n deviations. The shares and the directions depend on each other, so
    they are iterated: shares -> deviations alpha_k = 2 arcsin(share_k lambda) with the common scale
    lambda from sum alpha_k = alpha (scipy's brentq) -> directions -> shares, until the shares change
    by less than 1e-14. Gravity of the battery is neglected: the weights of the rollers and of the hinge
    masses (which sit on the hinges, i.e. load their parent's arm) are not loads here. They are not
    small: the paper's battery weighs 0.66 x 3.8e-4 = 2.5e-4, a fifth of its rope resultant 1.26e-3 at
    T = 0.009, alpha = 0.14; adding them needs the tower's inclination (the direction of gravity in
    the battery frame).

The rotations
    The rollers lie on the rope polygon (the polygon of the sheave centres: for equal sheave radii its
    sides are parallel to the rope's, so the directions are the same). In the small-rotation
    (linearized) kinematics, a roller's displacement along e2 is sum over its chain of theta_b (x_roller
    - x_b), theta_b the rotation of balancer b relative to its parent (tangential displacements
    neglected); the n - 1 rotations and the polygon's offset along e2 follow from the n conditions
    "roller k on the polygon", a linear system (numpy). ``rotations`` reports absolute rotations (of
    each balancer's arm against e1, the model's theta_b); ``relative_rotations`` against the parent.

Two lever-arm models (``arms``)
    ``"deformed"`` (default): the moments are taken in the equilibrium configuration. The linearized
    rotations start a Newton solve of the exact kinematics (every side P_k P_k+1 of the polygon along
    e(phi_k), rigid balancers), and the moment balance uses the rotated arms; the iteration then solves
    the exact planar equilibrium. A symmetric binary tree gets equal loads, with or without offsets.
    ``"reference"``: the moments use the reference lever arms (positions and offsets) with the exact
    load directions, the rotations only the linear system. This mixes first-order load tilts with
    zeroth-order arms: with offsets d the tangential load components make an error of order
    (d / a) alpha in the shares (2 % between P1 and P2 of the paper's battery at alpha = 0.14),
    without offsets of order alpha^2 (1.2e-3 for a symmetric 4-roller battery at alpha = 0.14). It is
    kept to compare with first-order lever-law calculations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ..battery import BatteryTree

__all__ = ["ARMS", "MAX_DEVIATION", "SHARE_TOL", "StaticResult", "static_loads", "roller_loads", "loads_for_shares",
           "equilibrium_residuals", "check_equilibrium"]

ARMS = ("deformed", "reference")
"""Lever-arm models of the moment balance (module docstring)."""

MAX_DEVIATION = 1.5
"""Largest total deviation alpha (rad, exclusive), as ``BatteryTree.deviation``."""

SHARE_TOL = 1e-14
"""The iteration stops when no share changes by this much."""

MAX_ITERATIONS = 200
_NEWTON_TOL = 1e-14
FORCE_UNIT = "nondimensional force"


# -- the tree, prepared once ----------------------------------------------------------------------
class _Topo:
    """Names, reference coordinates and the index structure of a tree."""

    def __init__(self, tree: BatteryTree):
        nodes = tree.nodes
        self.tree = tree
        self.sign = tree.sign
        self.rollers = tree.roller_names
        self.balancers = tree.balancer_names  # deepest first: bottom-up order
        self.n = len(self.rollers)
        self.ref = {k: np.array([v.x, v.y]) for k, v in nodes.items()}
        self.parent = {k: v.parent for k, v in nodes.items()}
        self.children = {b: tree.children(b) for b in self.balancers}
        self.top_down = sorted(nodes, key=lambda k: nodes[k].depth)
        self.chain = {r: tree.chain(r) for r in self.rollers}
        self.bidx = {b: j for j, b in enumerate(self.balancers)}
        self.ridx = {r: i for i, r in enumerate(self.rollers)}
        sub: dict[str, list[int]] = {b: [] for b in self.balancers}
        for i, r in enumerate(self.rollers):
            for b in self.chain[r]:
                sub[b].append(i)
        self.subtree = {b: np.array(sorted(v)) for b, v in sub.items()}

    def absolute(self, rel: np.ndarray) -> dict[str, float]:
        out: dict[str, float] = {}
        for name in self.top_down:
            if name in self.bidx:
                p = self.parent[name]
                out[name] = rel[self.bidx[name]] + (out[p] if p in out else 0.0)
        return {b: float(out[b]) for b in self.balancers}

    def relative(self, absolute: dict[str, float]) -> np.ndarray:
        return np.array([absolute[b] - absolute.get(self.parent[b], 0.0) for b in self.balancers])

    def positions(self, absolute: dict[str, float] | None) -> dict[str, np.ndarray]:
        """Hinges and sheave centres with every balancer turned by its absolute rotation (None: reference)."""
        if absolute is None:
            return self.ref
        pos: dict[str, np.ndarray] = {}
        for name in self.top_down:
            p = self.parent[name]
            if p not in self.bidx:
                pos[name] = self.ref[name].copy()
                continue
            c, s = math.cos(absolute[p]), math.sin(absolute[p])
            d = self.ref[name] - self.ref[p]
            pos[name] = pos[p] + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
        return pos


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _unit(phi: np.ndarray) -> np.ndarray:
    return np.stack([np.cos(phi), np.sin(phi)], axis=-1)


# -- the three steps of the iteration ----------------------------------------------------------------
def _deviations(shares: np.ndarray, alpha: float) -> np.ndarray:
    """alpha_k = 2 arcsin(share_k lambda) with sum alpha_k = alpha (loads 2 T sin(alpha_k/2) in proportion)."""
    top = 1.0 / float(np.max(shares))

    def excess(lam: float) -> float:
        return float(np.sum(2.0 * np.arcsin(np.minimum(shares * lam, 1.0)))) - alpha

    lam = brentq(excess, 0.0, top, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
    return 2.0 * np.arcsin(shares * lam)


def _angles(devs: np.ndarray, alpha: float, sign: float) -> np.ndarray:
    """Rope directions phi_0..phi_n (n + 1) of the frame convention."""
    return sign * (-0.5 * alpha + np.concatenate([[0.0], np.cumsum(devs)]))


def _shares(topo: _Topo, pos: dict[str, np.ndarray], units: np.ndarray) -> np.ndarray:
    """Load shares from the moment balance of every balancer, given the load directions ``units`` (n, 2)."""
    w = {r: {i: 1.0} for i, r in enumerate(topo.rollers)}
    p = np.array([pos[r] for r in topo.rollers])
    for b in topo.balancers:  # bottom-up
        left, right = topo.children[b]
        hb = pos[b]
        m = []
        for c in (left, right):
            m.append(sum(wi * float(_cross(p[i] - hb, units[i])) for i, wi in w[c].items()))
        ml, mr = m
        if not (ml * mr < 0.0):
            raise ValueError(
                f"tree: balancer {b} has no equilibrium with the rope pressing on all its rollers: the loads on "
                f"its children {left} and {right} turn it the same way about its hinge (moments {ml:.3g}, {mr:.3g}); "
                f"its children must lie on both sides of its hinge")
        cl, cr = mr / (mr - ml), -ml / (mr - ml)
        w[b] = {i: cl * wi for i, wi in w[left].items()} | {i: cr * wi for i, wi in w[right].items()}
    out = np.zeros(topo.n)
    for i, wi in w[topo.tree.root].items():
        out[i] = wi
    return out / out.sum()


def _linear_rotations(topo: _Topo, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Relative rotations (balancer order) of the linearized kinematics, and the displaced rollers (n, 2)."""
    n = topo.n
    x = np.array([topo.ref[r][0] for r in topo.rollers])
    y = np.array([topo.ref[r][1] for r in topo.rollers])
    poly = np.concatenate([[0.0], np.cumsum(np.diff(x) * np.tan(phi[1:n]))])  # polygon through the abscissae
    A = np.zeros((n, n))
    for i, r in enumerate(topo.rollers):
        for b in topo.chain[r]:
            A[i, topo.bidx[b]] = x[i] - topo.ref[b][0]
    A[:, n - 1] = -1.0  # the polygon's offset along e2
    sol = np.linalg.solve(A, poly - y)
    rel = sol[: n - 1]
    return rel, np.stack([x, poly + sol[n - 1]], axis=1)


def _exact_rotations(topo: _Topo, phi: np.ndarray, rel0: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Relative rotations putting every side P_k P_k+1 along e(phi_k) with rigid balancers (Newton)."""
    n = topo.n
    e = _unit(phi[1:n])  # sides between consecutive rollers
    rel = rel0.copy()
    best: tuple[float, np.ndarray, dict[str, np.ndarray]] | None = None
    last = math.inf
    for _ in range(60):
        pos = topo.positions(topo.absolute(rel))
        p = np.array([pos[r] for r in topo.rollers])
        g = _cross(e, p[1:] - p[:-1])
        res = float(np.max(np.abs(g)))
        if best is None or res < best[0]:
            best = (res, rel.copy(), pos)
        if res < _NEWTON_TOL or (res >= last and res < 1e3 * _NEWTON_TOL):
            break  # converged, or at the rounding floor
        last = res
        J = np.zeros((n - 1, n - 1))
        for k in range(n - 1):
            for sgn, i in ((1.0, k + 1), (-1.0, k)):
                for b in topo.chain[topo.rollers[i]]:
                    J[k, topo.bidx[b]] += sgn * float(e[k] @ (p[i] - pos[b]))
        rel = rel - np.linalg.solve(J, g)
    assert best is not None
    if not best[0] < 1e-10:
        raise ValueError(f"tree: the rollers cannot be placed on the rope polygon (largest side misfit "
                         f"{best[0]:.3g}); reduce the deviation")
    rel, pos = best[1], best[2]
    p = np.array([pos[r] for r in topo.rollers])
    if np.any(np.einsum("ij,ij->i", e, p[1:] - p[:-1]) <= 0.0):
        raise ValueError("tree: on the rope polygon the rollers would not follow each other from left to right; "
                         "reduce the deviation")
    return rel, pos


def _geometry(topo: _Topo, phi: np.ndarray, arms: str, rel0: np.ndarray | None = None):
    """(relative rotations, positions used for the moments, polygon vertices (n, 2))."""
    rel, verts = _linear_rotations(topo, phi)
    if arms == "reference":
        return rel, topo.ref, verts
    rel, pos = _exact_rotations(topo, phi, rel if rel0 is None else rel0)
    return rel, pos, np.array([pos[r] for r in topo.rollers])


# -- the result ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StaticResult:
    """Roller loads and balancer rotations of a battery in static equilibrium under the rope.

    Attributes
    ----------
    rollers : tuple of str
        P1..Pn, left to right.
    loads : ndarray (n,)
        Load magnitudes 2 T sin(alpha_k / 2) of the rope on the rollers (nondimensional force).
    load_vectors : ndarray (n, 2)
        The loads T (e_out - e_in) in the battery frame (e1, e2); +e2 about for a compression battery.
    deviations : ndarray (n,)
        Deviation alpha_k of the rope at each roller (rad).
    resultant : ndarray (2,)
        Vector sum of ``load_vectors``.
    rope_resultant : ndarray (2,)
        T (e_out,n - e_in,1), the resultant the rope directions demand.
    rotations : dict of str to float
        Absolute rotation of every balancer's arm against e1 (rad, counter-clockwise), DOF order.
    tension, deviation : float
        The rope tension T and the total deviation alpha (rad).
    kind : str
        ``"compression"`` or ``"support"``.
    arms : str
        The lever-arm model (:data:`ARMS`).
    relative_rotations : dict of str to float
        Rotation of every balancer against its parent's arm (the root: against e1), rad.
    segment_angles : ndarray (n + 1,)
        Rope directions phi_0..phi_n (rad).
    vertices : ndarray (n, 2)
        The sheave centres on the rope polygon (``"deformed"``: exact; ``"reference"``: linearized).
    moment_residuals : dict of str to float
        |moment about the hinge| / (sum of the subtree's loads x its largest arm), per balancer.
    iterations : int
        Share iterations used (0 for :func:`loads_for_shares`).
    """

    rollers: tuple[str, ...]
    loads: np.ndarray
    load_vectors: np.ndarray
    deviations: np.ndarray
    resultant: np.ndarray
    rope_resultant: np.ndarray
    rotations: dict[str, float]
    tension: float
    deviation: float
    kind: str
    arms: str = "deformed"
    relative_rotations: dict[str, float] = field(default_factory=dict)
    segment_angles: np.ndarray = field(default_factory=lambda: np.zeros(0))
    vertices: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    moment_residuals: dict[str, float] = field(default_factory=dict)
    iterations: int = 0

    @property
    def shares(self) -> np.ndarray:
        """load / sum(loads), per roller."""
        return self.loads / self.loads.sum()

    @property
    def rope_magnitude(self) -> float:
        """2 T sin(alpha / 2): the magnitude of the rope resultant."""
        return 2.0 * self.tension * math.sin(0.5 * self.deviation)

    @property
    def resultant_error(self) -> float:
        """|resultant - rope_resultant| / (2 T sin(alpha/2))."""
        return float(np.linalg.norm(self.resultant - self.rope_resultant)) / self.rope_magnitude

    def to_dataset(self):
        """The result as an xarray Dataset (coords ``roller``, ``balancer``, ``component``, ``segment``).

        The load magnitudes are ``roller_load`` (``Dataset.load`` is xarray's method).

        Returns
        -------
        xarray.Dataset
        """
        import xarray as xr

        comp = ["e1", "e2"]
        bal = list(self.rotations)
        f = {"units": FORCE_UNIT}
        ds = xr.Dataset(
            {
                "roller_load": ("roller", self.loads, f | {"long_name": "load of the rope on the roller"}),
                "load_vector": (("roller", "component"), self.load_vectors, f),
                "share": ("roller", self.shares, {"units": "1"}),
                "deviation": ("roller", self.deviations, {"units": "rad"}),
                "vertex": (("roller", "component"), self.vertices,
                           {"units": "beam lengths", "long_name": "sheave centre on the rope polygon"}),
                "rotation": ("balancer", [self.rotations[b] for b in bal],
                             {"units": "rad", "long_name": "absolute rotation of the balancer"}),
                "relative_rotation": ("balancer", [self.relative_rotations.get(b, np.nan) for b in bal],
                                      {"units": "rad"}),
                "moment_residual": ("balancer", [self.moment_residuals.get(b, np.nan) for b in bal], {"units": "1"}),
                "segment_angle": ("segment", self.segment_angles, {"units": "rad"}),
                "resultant": ("component", self.resultant, f),
                "rope_resultant": ("component", self.rope_resultant, f),
            },
            coords={"roller": list(self.rollers), "balancer": bal, "component": comp,
                    "segment": np.arange(len(self.segment_angles))},
            attrs={"tension": self.tension, "tension_units": FORCE_UNIT, "deviation": self.deviation,
                   "deviation_units": "rad", "kind": self.kind, "arms": self.arms, "units": FORCE_UNIT,
                   "resultant_error": self.resultant_error, "iterations": self.iterations},
        )
        return ds

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready dict: per roller load, deviation, share; totals; the checks.

        Returns
        -------
        dict
            ``rollers`` (name -> load, share, deviation, load_vector, vertex), ``rotations``,
            ``relative_rotations``, ``totals`` (load_sum, resultant, rope_resultant, rope_magnitude) and
            ``check`` (``resultant_error`` = |resultant - rope_resultant| / (2 T sin(alpha/2)),
            ``moment_residual_max``, ``moment_residuals``).
        """
        sh = self.shares
        return {
            "kind": self.kind,
            "tension": float(self.tension),
            "deviation": float(self.deviation),
            "arms": self.arms,
            "units": {"load": FORCE_UNIT, "deviation": "rad", "rotation": "rad"},
            "rollers": {r: {"load": float(self.loads[i]), "share": float(sh[i]),
                            "deviation": float(self.deviations[i]),
                            "load_vector": [float(v) for v in self.load_vectors[i]],
                            "vertex": [float(v) for v in self.vertices[i]] if len(self.vertices) else None}
                        for i, r in enumerate(self.rollers)},
            "rotations": {b: float(v) for b, v in self.rotations.items()},
            "relative_rotations": {b: float(v) for b, v in self.relative_rotations.items()},
            "totals": {"load_sum": float(self.loads.sum()),
                       "resultant": [float(v) for v in self.resultant],
                       "rope_resultant": [float(v) for v in self.rope_resultant],
                       "rope_magnitude": self.rope_magnitude},
            "check": {"resultant_error": self.resultant_error,
                      "moment_residual_max": max(self.moment_residuals.values(), default=0.0),
                      "moment_residuals": {b: float(v) for b, v in self.moment_residuals.items()}},
            "iterations": self.iterations,
        }

    def in_si(self, scales) -> dict[str, Any]:
        """Loads in N.

        Parameters
        ----------
        scales : rollerbattery.units.Scales
            The tower's scales (``scales.to_si(x, "force")``).

        Returns
        -------
        dict
            ``unit`` ("N"), ``tension``, ``loads`` (name -> N), ``load_vectors`` (name -> [e1, e2] N),
            ``load_sum``, ``resultant``, ``rope_resultant`` (N), ``deviations`` (rad, unchanged).
        """
        def si(v):
            return float(scales.to_si(float(v), "force"))

        return {
            "unit": "N",
            "tension": si(self.tension),
            "loads": {r: si(self.loads[i]) for i, r in enumerate(self.rollers)},
            "load_vectors": {r: [si(v) for v in self.load_vectors[i]] for i, r in enumerate(self.rollers)},
            "load_sum": si(self.loads.sum()),
            "resultant": [si(v) for v in self.resultant],
            "rope_resultant": [si(v) for v in self.rope_resultant],
            "deviations": {r: float(self.deviations[i]) for i, r in enumerate(self.rollers)},
        }


# -- input ------------------------------------------------------------------------------------------
def _real(name: str, value: Any, allowed: str) -> float:
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ValueError(f"{name} = {value!r}: must be a real number {allowed}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a real number {allowed}") from None
    return x


def _inputs(tree: Any, tension: Any, deviation: Any, per_roller: Any, arms: Any) -> tuple[float, float]:
    if not isinstance(tree, BatteryTree):
        raise ValueError(f"tree = {type(tree).__name__}: expected a BatteryTree (rollerbattery.battery)")
    if arms not in ARMS:
        raise ValueError(f"arms = {arms!r}: must be one of {', '.join(ARMS)}")
    t = _real("tension", tension, "> 0")
    if not (math.isfinite(t) and t > 0.0):
        raise ValueError(f"tension = {tension!r}: must be > 0 and finite")
    n = len(tree.rollers)
    if per_roller is not None:
        if deviation is not None:
            raise ValueError(f"per_roller = {per_roller!r}: give either deviation or per_roller, not both")
        top = MAX_DEVIATION / n
        d = _real("per_roller", per_roller, f"in (0, {top:.6g}) rad")
        if not (0.0 < d < top):
            raise ValueError(f"per_roller = {per_roller!r}: must be in (0, {top:.6g}) rad "
                             f"(the total n * per_roller in (0, {MAX_DEVIATION}) rad, n = {n})")
        return t, n * d
    if deviation is None:
        return t, float(tree.deviation)
    a = _real("deviation", deviation, f"in (0, {MAX_DEVIATION}) rad")
    if not (0.0 < a < MAX_DEVIATION):
        raise ValueError(f"deviation = {deviation!r}: must be in (0, {MAX_DEVIATION}) rad")
    return t, a


# -- assembly and checks -------------------------------------------------------------------------------
def _moment_residuals(topo: _Topo, pos: dict[str, np.ndarray], vectors: np.ndarray) -> dict[str, float]:
    p = np.array([pos[r] for r in topo.rollers])
    out = {}
    for b in topo.balancers:
        idx = topo.subtree[b]
        arm = p[idx] - pos[b]
        m = float(np.sum(_cross(arm, vectors[idx])))
        scale = float(np.sum(np.linalg.norm(vectors[idx], axis=1))) * float(np.max(np.linalg.norm(arm, axis=1)))
        out[b] = abs(m) / scale if scale > 0 else math.inf
    return out


def _assemble(topo: _Topo, tension: float, alpha: float, devs: np.ndarray, arms: str, iterations: int,
              rel0: np.ndarray | None = None) -> StaticResult:
    phi = _angles(devs, alpha, topo.sign)
    e = _unit(phi)
    vectors = tension * (e[1:] - e[:-1])
    rel, pos, verts = _geometry(topo, phi, arms, rel0)
    absolute = topo.absolute(rel)
    return StaticResult(
        rollers=topo.rollers,
        loads=2.0 * tension * np.sin(0.5 * devs),
        load_vectors=vectors,
        deviations=devs,
        resultant=vectors.sum(axis=0),
        rope_resultant=tension * (_unit(np.array(topo.sign * 0.5 * alpha)) - _unit(np.array(-topo.sign * 0.5 * alpha))),
        rotations=absolute,
        tension=tension,
        deviation=alpha,
        kind=topo.tree.kind,
        arms=arms,
        relative_rotations={b: float(rel[j]) for j, b in enumerate(topo.balancers)},
        segment_angles=phi,
        vertices=verts,
        moment_residuals=_moment_residuals(topo, pos, vectors),
        iterations=iterations,
    )


def static_loads(tree: BatteryTree, tension: float, deviation: float | None = None, *,
                 per_roller: float | None = None, arms: str = "deformed") -> StaticResult:
    """Roller loads and balancer rotations of a battery in static equilibrium under a rope of tension T.

    See the module docstring for the model, the sign and frame conventions and the two lever-arm models.

    Parameters
    ----------
    tree : BatteryTree
        The battery (:func:`rollerbattery.battery.tree_from_dict`, ``Parameters().tree``).
    tension : float
        Rope tension T, > 0 (nondimensional force, ``Parameters.cable.tension``).
    deviation : float, optional
        Total deviation alpha of the rope over the battery, rad, in (0, 1.5); default ``tree.deviation``.
    per_roller : float, optional
        Instead of ``deviation``: a deviation delta per roller, alpha = n delta, in (0, 1.5 / n) rad. The
        deviations at the rollers then follow from the equilibrium (equal only for equal shares).
    arms : {"deformed", "reference"}
        Lever arms of the moment balance: the equilibrium configuration (exact) or the reference one.

    Returns
    -------
    StaticResult

    Raises
    ------
    ValueError
        A refused input, naming the argument and its allowed range; a tree without equilibrium (a
        balancer whose loads turn it one way), or rollers that cannot follow the rope polygon.
    RuntimeError
        The share iteration did not converge.
    """
    t, alpha = _inputs(tree, tension, deviation, per_roller, arms)
    topo = _Topo(tree)
    lever = np.tile([0.0, topo.sign], (topo.n, 1))
    shares = _shares(topo, topo.ref, lever)  # the lever law: loads normal to the reference arms
    rel = None
    iterations = 0
    for iterations in range(1, MAX_ITERATIONS + 1):  # noqa: B007 - the count is reported
        devs = _deviations(shares, alpha)
        phi = _angles(devs, alpha, topo.sign)
        e = _unit(phi)
        units = e[1:] - e[:-1]
        units /= np.linalg.norm(units, axis=1)[:, None]
        rel, pos, _ = _geometry(topo, phi, arms, rel)
        new = _shares(topo, pos, units)
        change = float(np.max(np.abs(new - shares)))
        shares = new
        if change < SHARE_TOL:
            break
    else:
        raise RuntimeError(f"the share iteration did not converge in {MAX_ITERATIONS} iterations "
                           f"(last change {change:.3g}); deviation = {alpha!r}")
    return _assemble(topo, t, alpha, _deviations(shares, alpha), arms, iterations, rel)


def roller_loads(params) -> np.ndarray:
    """Static load of every roller, P1..Pn, of a parameter set (nondimensional force), shape (n_rollers,).

    Parameters
    ----------
    params : Parameters
        the battery ``params.tree`` with its deviation, and the rope tension ``params.cable.tension``
    """
    return np.asarray(static_loads(params.tree, params.cable.tension).loads, dtype=float)


def loads_for_shares(tree: BatteryTree, tension: float, deviation: float, shares: Any, *,
                     arms: str = "deformed") -> StaticResult:
    """The rope loads for prescribed load shares, in equilibrium or not (to test the checks).

    The deviations follow from the shares and sum alpha_k = alpha, the rope directions and the rotations
    from the deviations, exactly as in :func:`static_loads`, but the moment balance is not imposed:
    ``moment_residuals`` tells how far the shares are from it.

    Parameters
    ----------
    tree : BatteryTree
        The battery.
    tension : float
        Rope tension T, > 0.
    deviation : float
        Total deviation alpha, rad, in (0, 1.5).
    shares : array_like (n,)
        Positive load shares (normalized here).
    arms : {"deformed", "reference"}
        Lever-arm model, as in :func:`static_loads`.

    Returns
    -------
    StaticResult
    """
    t, alpha = _inputs(tree, tension, deviation, None, arms)
    s = np.asarray(shares, dtype=float)
    if s.shape != (len(tree.rollers),) or not np.all(np.isfinite(s)) or not np.all(s > 0):
        raise ValueError(f"shares: need {len(tree.rollers)} positive finite numbers")
    s = s / s.sum()
    return _assemble(_Topo(tree), t, alpha, _deviations(s, alpha), arms, 0)


def equilibrium_residuals(tree: BatteryTree, result: StaticResult) -> dict[str, float]:
    """Recompute every equilibrium condition from a result's load vectors, deviations and rotations.

    Parameters
    ----------
    tree : BatteryTree
        The battery the result is for.
    result : StaticResult
        The result to check (possibly altered).

    Returns
    -------
    dict of str to float
        ``resultant``: |sum of load_vectors - T (e_out,n - e_in,1)| / (2 T sin(alpha/2));
        ``deviation_sum``: |sum alpha_k - alpha| / alpha; ``load_magnitude``: largest
        | |F_k| - 2 T sin(alpha_k/2) | / 2 T sin(alpha_k/2); ``moment[<balancer>]``: |moment of the
        subtree's loads about the hinge| / (sum of its loads x its largest arm), with the arms of the
        result's lever-arm model (``"deformed"``: rotated by ``result.rotations``).
    """
    topo = _Topo(tree)
    t, a = result.tension, result.deviation
    v = np.asarray(result.load_vectors, dtype=float)
    s = topo.sign
    rope = t * (_unit(np.array(s * 0.5 * a)) - _unit(np.array(-s * 0.5 * a)))
    mag = 2.0 * t * np.sin(0.5 * np.asarray(result.deviations))
    out = {"resultant": float(np.linalg.norm(v.sum(axis=0) - rope)) / (2.0 * t * math.sin(0.5 * a)),
           "deviation_sum": abs(float(np.sum(result.deviations)) - a) / a,
           "load_magnitude": float(np.max(np.abs(np.linalg.norm(v, axis=1) - mag) / mag))}
    pos = topo.positions(result.rotations if result.arms == "deformed" else None)
    out |= {f"moment[{b}]": r for b, r in _moment_residuals(topo, pos, v).items()}
    return out


def check_equilibrium(tree: BatteryTree, result: StaticResult, rtol: float = 1e-9) -> list[str]:
    """The equilibrium conditions a result violates (empty: it is in equilibrium).

    Parameters
    ----------
    tree : BatteryTree
        The battery the result is for.
    result : StaticResult
        The result to check.
    rtol : float
        Largest accepted relative residual (:func:`equilibrium_residuals`).

    Returns
    -------
    list of str
        ``"<condition>: <residual>"`` for every residual above ``rtol``.
    """
    return [f"{k}: {r:.3g} > {rtol:.3g}" for k, r in equilibrium_residuals(tree, result).items()
            if not r <= rtol]
