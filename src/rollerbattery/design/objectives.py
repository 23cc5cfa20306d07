"""Objectives of the linear absorber design stage and a fast tuning problem.

The paper's objective (its Eq. 8) is the area under the acceleration frequency-response curves
of the fifteen output points (another battery: its points, rollers then hinges),

    Lambda = sum_{points} integral_{f_min}^{f_max} |a_point(f)| df,

with |a| = omega^2 sqrt(|X_e1|^2 + |X_e2|^2), the Euclidean norm of the point's complex acceleration
amplitude (A_e1, A_e2) (docs/model.md, section "The objective Λ (Eq. 8)"). For a(t) = Re(A e^{i omega t}) it is
sqrt(2) times the RMS of |a(t)| over a cycle; it equals max_t |a(t)| when the two components are in
phase and exceeds it otherwise (by up to sqrt(2)). The integral over the frequency f (cycles per unit
nondimensional time) is the trapezoid rule on the FRC grid: the band [f0, f1] (default
:data:`~rollerbattery.linear.band.DEFAULT_BAND`, 0.02..0.40, 1001 points; ``band`` / ``n_freqs`` of
:class:`LinearAbsorberProblem`, ``--band`` of the ``frc`` and ``design-linear`` commands).
:func:`frc_objective` evaluates it (and a peak and an H2-like variant) on an
:class:`~rollerbattery.linear.frc.FRCResult`; :class:`LinearAbsorberProblem` evaluates it for
many absorber tunings x = [f_A1, zeta_A1, ..., f_C, zeta_C] without rebuilding the model; it is a
:class:`~rollerbattery.design.problem.DesignProblem` (``bounds``, ``names``, ``evaluate_with_reasons``,
``absorbers_from_x``).

Any battery (``params.battery``): the problem's sites, points and rollers are the battery's
(``params.sites``, ``System(params).points``). The paper's defaults -- the Table 2 absorber masses
and the A/B/C bounds -- belong to the paper's battery: on another battery every site needs a mass
(``masses`` or an absorber installed in ``params``), else :class:`~rollerbattery.design.errors.DesignInputError`
names ``masses``; the default bounds are generalized by the site's damping group
(:func:`~rollerbattery.design.bounds.site_family`).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..linear.frc import (DEFAULT_FORCE, QUANTITIES, FRCResult, check_quantity, frequency_response, output_matrix,
                          resolve_freqs, roller_load)
from ..limits import MAX_MASS, MIN_MASS
from ..model.system import POINTS, LinearSystem, System
from ..parameters import ABSORBER_NAMES, TABLE2_MASSES, Absorber, Parameters
from .bounds import battery_bounds, param_names
from .errors import DesignInputError

OBJECTIVE_KINDS: tuple[str, ...] = ("area", "peak", "h2")
"""``area``: sum of integrals of the amplitude (paper Eq. 8); ``peak``: largest amplitude;
``h2``: sum of integrals of the squared amplitude."""


def check_kind(kind: str) -> str:
    """The objective kind, refused unless one of :data:`OBJECTIVE_KINDS`.

    Parameters
    ----------
    kind : str
        ``area``, ``peak`` or ``h2``.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        ``kind = 'rms': allowed values are area, peak, h2``.
    """
    if kind not in OBJECTIVE_KINDS:
        raise ValueError(f"kind = {kind!r}: allowed values are {', '.join(OBJECTIVE_KINDS)}")
    return kind


def _trapezoid(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Trapezoid integral along the last axis (numpy-version independent)."""
    if y.shape[-1] < 2:
        return np.zeros(y.shape[:-1])
    return 0.5 * ((y[..., 1:] + y[..., :-1]) * np.diff(x)).sum(axis=-1)


def objective_from_amplitude(amp: np.ndarray, freqs: np.ndarray, kind: str = "area") -> float:
    """Reduce amplitudes of shape (n_points, n_freqs) over the grid ``freqs`` (n_freqs,) to a scalar.

    Parameters
    ----------
    amp : ndarray, shape (n_points, n_freqs)
        Amplitudes.
    freqs : ndarray, shape (n_freqs,)
        Frequency grid, cycles per unit time.
    kind : {"area", "peak", "h2"}
        Reduction (see :func:`frc_objective`).

    Returns
    -------
    float
    """
    check_kind(kind)
    if kind == "area":
        return float(_trapezoid(amp, freqs).sum())
    if kind == "peak":
        return float(amp.max())
    return float(_trapezoid(amp**2, freqs).sum())


def frc_objective(result: FRCResult, kind: str = "area", quantity: str = "acceleration",
                  points: Sequence[str] | None = None) -> float:
    """Scalar objective of a frequency response.

    Parameters
    ----------
    result : FRCResult
    kind : {"area", "peak", "h2"}
        ``area``: sum over points of the trapezoid integral over f of the amplitude (the paper's
        Lambda, Eq. 8, for ``quantity="acceleration"``); ``peak``: maximum over points and
        frequencies; ``h2``: sum over points of the integral over f of the squared amplitude.
    quantity : {"acceleration", "velocity", "displacement"}
        Amplitude omega^p |X| (Euclidean norm over the e1, e2 components).
    points : sequence of str, optional
        Outputs entering the objective (default :func:`default_points`: the fifteen points
        :data:`~rollerbattery.model.system.POINTS` of the paper's battery, which ``result`` must contain;
        for another battery the point outputs of ``result``).

    Notes
    -----
    On the default 1001-point grid ``area`` and ``h2`` agree with an 8001-point grid to better than
    1e-4 relative (uncontrolled and Table 3 batteries); ``peak`` is the grid maximum, which for the
    lightly damped uncontrolled battery underestimates the true peak by up to ~2 %.

    Returns
    -------
    float
        In (amplitude units) x (cycles per unit time) for ``area``, amplitude units for ``peak``,
        their square x frequency for ``h2``.
    """
    check_kind(kind)
    check_quantity(quantity)
    if points is None:
        pts = default_points(result)
    else:
        pts = (points,) if isinstance(points, str) else tuple(points)
    return objective_from_amplitude(result.amplitude(quantity, points=pts), result.freqs, kind)


def default_points(result: FRCResult) -> tuple[str, ...]:
    """The default points of :func:`frc_objective` for a frequency response.

    The battery is read from the response's DOFs (its balancer rotations ``theta_<site>``): for the
    paper's battery the fifteen :data:`~rollerbattery.model.system.POINTS`; for another battery the
    point outputs of the response (those with two components), in its order, which must hold every
    hinge of the battery.

    Parameters
    ----------
    result : FRCResult
        A frequency response (of any battery).

    Returns
    -------
    tuple of str

    Raises
    ------
    ValueError
        For another battery whose hinges are not all outputs of ``result``.
    """
    sites = tuple(d.removeprefix("theta_") for d in result.dofs if d.startswith("theta_"))
    if sites == ABSORBER_NAMES or not sites:
        return POINTS
    pts = tuple(o for o, c in zip(result.outputs, result.components) if c == 2)
    missing = [s for s in sites if s not in pts]
    if missing:
        raise ValueError(f"outputs {', '.join(map(repr, missing))} not in this result (the battery's points are "
                         "the default of the objective); give points=... or compute the response at every point")
    return pts


def check_masses(masses, sites: Sequence[str]) -> dict[str, float]:
    """Absorber masses per site, validated: known sites, finite numbers in the range of an absorber mass.

    Parameters
    ----------
    masses : mapping of str to float or None
        {site: mass} (nondimensional); ``None``: none given.
    sites : sequence of str
        The battery's absorber sites.

    Returns
    -------
    dict of str to float

    Raises
    ------
    DesignInputError
        ``masses['D1'] = ...: unknown absorber site 'D1'; allowed: ...`` or
        ``masses['A1'] = -1: allowed range [1e-06, 1e+06]``.
    """
    if masses is None:
        return {}
    if not hasattr(masses, "items"):
        raise DesignInputError(f"masses = {masses!r}: need a mapping {{site: mass}}")
    out = {}
    for a, m in masses.items():
        if a not in sites:
            raise DesignInputError(f"masses[{a!r}]: unknown absorber site {a!r}; allowed: {', '.join(sites)}")
        try:
            v = float(m)
        except (TypeError, ValueError):
            v = math.nan
        if isinstance(m, bool) or not (math.isfinite(v) and MIN_MASS <= v <= MAX_MASS):
            raise DesignInputError(f"masses[{a!r}] = {m!r}: allowed range [{MIN_MASS:g}, {MAX_MASS:g}]")
        out[a] = v
    return out


def absorber_masses(params: Parameters, absorbers: Sequence[str], masses=None) -> np.ndarray:
    """The absorber masses of a linear design: ``masses``, else the installed absorbers', else Table 2.

    Table 2 (:data:`~rollerbattery.parameters.TABLE2_MASSES`) applies to the paper's battery only; on
    another battery a site without a mass in ``masses`` or ``params.absorbers`` is refused.

    Parameters
    ----------
    params : Parameters
        Model parameters (their installed absorbers give masses).
    absorbers : sequence of str
        The design's sites.
    masses : mapping of str to float, optional
        Explicit masses per site (see :func:`check_masses`); they take precedence.

    Returns
    -------
    ndarray, shape (len(absorbers),)

    Raises
    ------
    DesignInputError
        For refused ``masses`` or, on another battery, sites without a mass; the message names ``masses``.
    """
    given = check_masses(masses, params.sites)
    paper = params.sites == ABSORBER_NAMES  # the paper's battery: Table 2 by default
    missing = [] if paper else [a for a in absorbers if a not in given and a not in params.absorbers]
    if missing:
        raise DesignInputError(
            f"masses: no absorber mass for the site(s) {', '.join(missing)} (this battery's sites: "
            f"{', '.join(params.sites)}); the paper's Table 2 masses belong to the paper's battery: give the masses "
            "(a mapping {site: mass}, or a TOML file of [absorbers.<site>] tables with mass = ...) or install "
            "absorbers with their masses in the parameters")
    return np.array([given[a] if a in given else params.absorbers[a].mass if a in params.absorbers
                     else TABLE2_MASSES[a] for a in absorbers])


def _spring_and_damper(f, zeta, masses) -> tuple[np.ndarray, np.ndarray]:
    """Spring k = (2 pi f)^2 m and damper d = 4 pi zeta f m of absorbers of mass m tuned to (f, zeta).

    Parameters
    ----------
    f, zeta : array_like, shape (..., n_absorbers)
        Tuning frequencies (cycles per unit time) and damping ratios (fractions); any leading batch shape.
    masses : array_like, shape (n_absorbers,)
        Absorber masses.

    Returns
    -------
    (ndarray, ndarray)
        k and d, of the shape of ``f``.
    """
    f = np.asarray(f, dtype=float)
    return (2 * np.pi * f) ** 2 * masses, 4 * np.pi * np.asarray(zeta, dtype=float) * f * masses


class LinearAbsorberProblem:
    """Objective of the paper's linear absorber design stage as a fast function of the tuning.

    In the linearization, absorber n's stiffness k_n = (2 pi f_n)^2 m_n and damping
    d_n = 4 pi zeta_n f_n m_n enter only the diagonal entry of its own coordinate ``delta_n``
    (checked at construction against a second linearization), so with K0, C0 the matrices for
    k_n = d_n = 0,

        K(x) = K0 + sum_n k_n e_n e_n^T,   C(x) = C0 + sum_n d_n e_n e_n^T,

    and M does not depend on the tuning. The dynamic stiffness is therefore a rank-n_a update of a
    fixed one, Z(w) = Z0(w) + E D(w) E^T with Z0 = K0 - w^2 M + i w C0, E the absorber coordinates'
    columns and D = diag(k_n + i w d_n); by the Woodbury identity

        X = Z0^-1 p - Z0^-1 E w,   (I + D S) w = D u,   S = E^T Z0^-1 E,   u = E^T Z0^-1 p.

    Z0^-1 [p, E] is solved once per frequency at construction, so one evaluation (``method="woodbury"``,
    the default) is a batch of n_a x n_a complex solves, one per frequency: exact, and several times
    cheaper than the eigen-decomposition (2n x 2n) with a modal sum over the frequencies
    (``method="modal"``, kept as the independent reference; docs/benchmarks.md, linear design).

    Parameters
    ----------
    params : Parameters
        Model parameters. The absorber masses are those of ``masses``, else of ``params.absorbers``
        (the paper's Table 2 by default; on the paper's battery a site absent from both takes the
        Table 2 mass, on another battery it is refused, :func:`absorber_masses`); their f and zeta
        are ignored (they are the design variables).
    load : {"skew", "nonsym"} or array_like
        Roller-force distribution (see :func:`~rollerbattery.linear.frc.roller_amplitudes`),
        an array of one amplitude per roller (8 for the paper's battery), or a generalized force of
        shape (n,) in the DOFs of the controlled system (``self.dofs``).
    absorbers : sequence of str, optional
        Installed absorbers, in the order of the parameter vector (default: every site of the
        battery, ``params.sites``; the paper's seven).
    kind : {"area", "peak", "h2"}
        Objective (see :func:`frc_objective`).
    quantity : {"acceleration", "velocity", "displacement"}
    freqs : array_like, optional
        Explicit frequency grid, cycles per unit time (exclusive with ``band`` / ``n_freqs``).
    points : sequence of str, optional
        Output points of the objective (default the battery's points, ``System(params).points``: the
        fifteen :data:`POINTS` of the paper's battery).
    F : float
        Force scale of a named load (default 4.14e-7).
    band : (float, float), optional
        Band (f0, f1) of Eq. 8, 0 < f0 < f1, cycles per unit time (default 0.02..0.40).
    n_freqs : int, optional
        Points of the uniform grid on ``band``, 2..200000 (default 1001).
    bounds : mapping, str or Path, optional
        DE bounds replacing the defaults per absorber, or a bounds file
        (:func:`~rollerbattery.design.bounds.battery_bounds`); default docs/model.md, section "The bounds"
        (on another battery by the site's damping group, :func:`~rollerbattery.design.bounds.site_family`).
    masses : mapping of str to float, optional
        Absorber mass per site, taking precedence over ``params.absorbers`` (required on another
        battery for the sites not installed there).
    method : {"woodbury", "modal"}
        How :meth:`amplitudes` solves the FRC: the Woodbury update of the precomputed absorber-free
        response (default) or a complex eigen-decomposition and modal sum per evaluation.

    Raises
    ------
    FrequencyBandError
        For a bad band or count (see :func:`~rollerbattery.linear.frc.resolve_freqs`).
    DesignInputError
        For refused ``bounds`` or ``masses``, or a site of another battery without a mass.

    Attributes
    ----------
    absorbers : tuple of str
    masses : ndarray, shape (n_absorbers,)
    dofs : tuple of str
        DOFs of the controlled linearization (n = 30 + n_absorbers for the default mesh).
    freqs : ndarray, shape (n_freqs,)
        The grid of the objective (its first and last entries are the band f0, f1).
    n_params : int
        2 n_absorbers; x = [f_1, zeta_1, f_2, zeta_2, ...] (zeta as a fraction).
    bounds : list of (float, float)
        DE bounds of x, length n_params (f in cycles per unit time, zeta a fraction).
    names : list of str
        Names of the coordinates of x: ``f_A1, zeta_A1, ...``.
    """

    def __init__(self, params: Parameters, load="skew", absorbers: Sequence[str] | None = None,
                 kind: str = "area", quantity: str = "acceleration", freqs=None,
                 points: Sequence[str] | None = None, F: float = DEFAULT_FORCE, *, band=None,
                 n_freqs: int | None = None, bounds=None, masses=None, method: str = "woodbury") -> None:
        if method not in ("woodbury", "modal"):
            raise ValueError(f"method = {method!r}: allowed values are woodbury, modal")
        self.method = method
        self.kind = check_kind(kind)
        self.quantity = quantity
        self._p = check_quantity(quantity)
        sites = params.sites
        absorbers = sites if absorbers is None else (absorbers,) if isinstance(absorbers, str) else tuple(absorbers)
        bad = [a for a in absorbers if a not in sites]
        if bad or len(set(absorbers)) != len(absorbers) or not absorbers:
            raise ValueError(f"absorbers must be distinct names among {', '.join(sites)}; got {absorbers}")
        self.absorbers = absorbers
        self.n_params = 2 * len(absorbers)
        self.bounds = battery_bounds(absorbers, bounds, params.tree)
        self.names = param_names(absorbers)
        self.params = params
        self.masses = absorber_masses(params, absorbers, masses)
        self.freqs = resolve_freqs(freqs, band, n_freqs)
        self.omega = 2 * np.pi * self.freqs
        if points is None:  # the battery's points, rollers then hinges (System.points; POINTS for the paper's)
            self.points = tuple(params.tree.roller_names) + tuple(sites)
        else:
            self.points = (points,) if isinstance(points, str) else tuple(points)
        self._F = F
        self._load_spec = load

        # one linearization with every absorber installed at a reference tuning, then K0, C0
        ref = self._installed(np.ones(len(absorbers)), np.zeros(len(absorbers)))
        lin = System(params.with_absorbers(ref)).linearize()
        self.dofs = tuple(lin.dofs)
        self.n = lin.n
        self._idx = np.array([lin.index(f"delta_{a}") for a in absorbers])
        k_ref = np.array([ref[a].stiffness for a in absorbers])
        d_ref = np.array([ref[a].damping for a in absorbers])
        self.M = lin.M.copy()
        self.K0 = lin.K.copy()
        self.C0 = lin.C.copy()
        self.K0[self._idx, self._idx] -= k_ref
        self.C0[self._idx, self._idx] -= d_ref
        self._check_diagonal_structure(lin)
        self._lin = lin

        self.load = self._controlled_load(lin, load)
        names, J, _ = output_matrix(lin, self.points)
        self._Jrows = J.reshape(-1, self.n)  # (2 n_points, n)
        n = self.n
        self._Minv = np.linalg.inv(self.M)
        A0 = np.zeros((2 * n, 2 * n))
        A0[:n, n:] = np.eye(n)
        A0[n:, :n] = -self._Minv @ self.K0
        A0[n:, n:] = -self._Minv @ self.C0
        self._A0 = A0
        self._Minv_cols = self._Minv[:, self._idx].copy()  # (n, n_absorbers)
        self._b = np.zeros(2 * n, dtype=complex)
        self._b[n:] = self._Minv @ self.load
        self._iomega = 1j * self.omega
        self._wp = self.omega**self._p
        # Woodbury: the absorber-free response Z0^-1 [p, E] on the grid, once
        w = self.omega
        Z0 = (self.K0[None] - (w**2)[:, None, None] * self.M[None] + 1j * w[:, None, None] * self.C0[None])
        rhs = np.zeros((n, 1 + len(absorbers)), dtype=complex)
        rhs[:, 0] = self.load
        rhs[self._idx, 1 + np.arange(len(absorbers))] = 1.0
        G = np.linalg.solve(Z0, np.broadcast_to(rhs, (len(w),) + rhs.shape))  # (n_f, n, 1 + n_a)
        self._S = np.ascontiguousarray(G[:, self._idx, 1:])  # E^T Z0^-1 E, (n_f, n_a, n_a)
        self._u = np.ascontiguousarray(G[:, self._idx, 0])  # E^T Z0^-1 p, (n_f, n_a)
        Y = np.einsum("rn,fnc->frc", self._Jrows, G)  # outputs of Z0^-1 [p, E], (n_f, 2 n_points, 1 + n_a)
        self._Y0 = np.ascontiguousarray(Y[:, :, 0])
        self._YE = np.ascontiguousarray(Y[:, :, 1:])
        self._dfh = 0.5 * np.diff(self.freqs)
        self._uncontrolled: float | None = None

    # -- construction helpers ----------------------------------------------------------------------
    def _installed(self, f: np.ndarray, zeta: np.ndarray) -> dict[str, Absorber]:
        return {a: Absorber(mass=float(m), f=float(fi), zeta=float(z))
                for a, m, fi, z in zip(self.absorbers, self.masses, f, zeta)}

    def _check_diagonal_structure(self, lin: LinearSystem) -> None:
        """Verify that the tuning enters K and C only on the absorber diagonal entries."""
        na = len(self.absorbers)
        f2, z2 = np.full(na, 0.37), np.full(na, 0.21)
        other = self._installed(f2, z2)
        lin2 = System(self.params.with_absorbers(other)).linearize()
        K2, C2 = self.K0.copy(), self.C0.copy()
        K2[self._idx, self._idx] += [other[a].stiffness for a in self.absorbers]
        C2[self._idx, self._idx] += [other[a].damping for a in self.absorbers]
        scale = max(np.abs(lin.K).max(), np.abs(lin.C).max(), 1e-300)
        err = max(np.abs(K2 - lin2.K).max(), np.abs(C2 - lin2.C).max(), np.abs(self.M - lin2.M).max())
        if err > 1e-12 * scale:  # pragma: no cover - would mean the model changed
            raise RuntimeError("absorber stiffness/damping do not enter the linearization only on their own "
                               f"diagonal entries (deviation {err:.3g}); LinearAbsorberProblem does not apply")

    def _controlled_load(self, lin: LinearSystem, load) -> np.ndarray:
        if isinstance(load, str) or np.asarray(load).shape == (len(lin.rollers),):
            return roller_load(lin, load, self._F)
        p = np.asarray(load, dtype=float)
        if p.shape != (lin.n,):
            raise ValueError(f"load must be a kind (skew, nonsym), {len(lin.rollers)} roller amplitudes or shape "
                             f"({lin.n},); got shape {p.shape}")
        return p

    # -- parameter vector --------------------------------------------------------------------------
    def _split(self, x) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_params,):
            raise ValueError(f"x must have shape ({self.n_params},) = [f, zeta] per absorber "
                             f"({', '.join(self.absorbers)}); got {x.shape}")
        return x[0::2], x[1::2]

    def absorbers_from_x(self, x) -> dict[str, Absorber]:
        """Absorber table {name: Absorber(mass, f, zeta)} of a parameter vector (zeta as a fraction).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).

        Returns
        -------
        dict of str to Absorber
        """
        f, z = self._split(x)
        return self._installed(f, z)

    def x_from_absorbers(self, absorbers: dict[str, Absorber]) -> np.ndarray:
        """Parameter vector [f_1, zeta_1, ...] of an absorber table (the masses are the problem's).

        Parameters
        ----------
        absorbers : dict of str to Absorber
            Must hold every absorber of the problem.

        Returns
        -------
        ndarray, shape (n_params,)
        """
        missing = [a for a in self.absorbers if a not in absorbers]
        if missing:
            raise ValueError(f"absorbers {', '.join(missing)} missing from the table")
        return np.array([v for a in self.absorbers for v in (absorbers[a].f, absorbers[a].zeta)], dtype=float)

    def stiffness_damping(self, x) -> tuple[np.ndarray, np.ndarray]:
        """k_n = (2 pi f_n)^2 m_n and d_n = 4 pi zeta_n f_n m_n, shapes (n_absorbers,).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).

        Returns
        -------
        (ndarray, ndarray)
        """
        f, z = self._split(x)
        return _spring_and_damper(f, z, self.masses)

    def linear_system(self, x) -> LinearSystem:
        """The controlled linearization for the tuning x (M, C(x), K(x)).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).

        Returns
        -------
        LinearSystem
        """
        k, d = self.stiffness_damping(x)
        K, C = self.K0.copy(), self.C0.copy()
        K[self._idx, self._idx] += k
        C[self._idx, self._idx] += d
        lin = self._lin
        return LinearSystem(M=self.M.copy(), C=C, K=K, dofs=lin.dofs, B_h=lin.B_h, point_jacobians=lin.point_jacobians,
                            points=lin.points, rollers=lin.rollers)

    def response(self, x, outputs: Sequence[str] | None = None, method: str = "modal") -> FRCResult:
        """Full :class:`FRCResult` of the tuning x on the problem's grid (for plots and reports).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).
        outputs : sequence of str, optional
            Points and/or DOFs (default the battery's points: the fifteen of the paper's).
        method : {"modal", "direct"}
            Solver (see :func:`~rollerbattery.linear.frc.frequency_response`).

        Returns
        -------
        FRCResult
        """
        return frequency_response(self.linear_system(x), self.load, self.freqs, outputs=outputs, method=method)

    # -- objective ---------------------------------------------------------------------------------
    def amplitudes(self, x) -> np.ndarray:
        """Amplitudes omega^p |X| at the objective points, shape (n_points, n_freqs).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).

        Returns
        -------
        ndarray, shape (n_points, n_freqs)
        """
        k, d = self.stiffness_damping(x)
        if self.method == "woodbury":
            D = k[None, :] + self._iomega[:, None] * d[None, :]  # (n_f, n_a)
            lhs = self._S * D[:, :, None]  # D S
            lhs[:, np.arange(len(k)), np.arange(len(k))] += 1.0
            wv = np.linalg.solve(lhs, (D * self._u)[:, :, None])[:, :, 0]
            X = (self._Y0 - np.einsum("frc,fc->fr", self._YE, wv)).T  # (2 n_points, n_freqs)
            P = X.real**2 + X.imag**2
            return np.sqrt(P[0::2] + P[1::2]) * self._wp
        n = self.n
        A = self._A0.copy()
        A[n:, self._idx] -= self._Minv_cols * k
        A[n:, n + self._idx] -= self._Minv_cols * d
        lam, V = np.linalg.eig(A)
        beta = np.linalg.solve(V, self._b)
        res = (self._Jrows @ V[:n]) * beta
        X = res @ (1.0 / (self._iomega[None, :] - lam[:, None]))  # (2 n_points, n_freqs)
        P = X.real**2 + X.imag**2
        return np.sqrt(P[0::2] + P[1::2]) * self._wp

    def evaluate(self, x) -> float:
        """Objective for the tuning x = [f_1, zeta_1, ...]; ``inf`` for f <= 0, zeta < 0 or non-finite results.

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).

        Returns
        -------
        float
        """
        x = np.asarray(x, dtype=float)
        f, z = self._split(x)
        if not (np.all(np.isfinite(x)) and np.all(f > 0) and np.all(z >= 0)):
            return math.inf
        if self.method == "woodbury":  # the compiled kernel of evaluate_batch: one value per tuning, bit for bit
            return float(self.evaluate_batch(x[None, :])[0])
        return self.objective_of_amplitudes(x)

    def objective_of_amplitudes(self, x) -> float:
        """The objective from :meth:`amplitudes` (numpy), the reference of the compiled batch.

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, f_2, zeta_2, ...] (f in cycles per unit time, zeta a fraction).

        Returns
        -------
        float
            ``inf`` for a failed solve or a non-finite result.
        """
        try:
            amp = self.amplitudes(np.asarray(x, dtype=float))
        except np.linalg.LinAlgError:
            return math.inf
        if self.kind == "area":
            val = float((self._dfh * (amp[:, 1:] + amp[:, :-1])).sum())
        else:
            val = objective_from_amplitude(amp, self.freqs, self.kind)
        return val if math.isfinite(val) else math.inf

    __call__ = evaluate

    def evaluate_batch(self, X) -> np.ndarray:
        """Objectives of the rows of X, shape (m, n_params) -> (m,).

        With ``method="woodbury"`` the whole batch goes to one call of the compiled
        :func:`~rollerbattery.design.woodbury_kernel.woodbury_amplitudes` (equal to :meth:`evaluate`, numpy's
        batched solves, up to rounding); with ``"modal"`` row by row through :meth:`evaluate`.

        Parameters
        ----------
        X : array_like, shape (m, n_params)
            One tuning per row.

        Returns
        -------
        ndarray, shape (m,)
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.ndim != 2 or X.shape[1] != self.n_params:
            raise ValueError(f"X must have shape (m, {self.n_params}); got {X.shape}")
        if self.method != "woodbury":
            return np.array([self.evaluate(x) for x in X])
        # the whole batch by one call of the compiled Woodbury update
        from .woodbury_kernel import woodbury_amplitudes

        f, z = X[:, 0::2], X[:, 1::2]
        ok = np.all(np.isfinite(X), axis=1) & np.all(f > 0, axis=1) & np.all(z >= 0, axis=1)
        out = np.full(len(X), math.inf)
        if ok.any():
            k, d = _spring_and_damper(f[ok], z[ok], self.masses)
            amp = np.empty((int(ok.sum()), self._Y0.shape[1] // 2, len(self.freqs)))
            woodbury_amplitudes(k, d, self._S, self._u, self._Y0, self._YE, self._iomega, self._wp, amp)
            if self.kind == "area":
                vals = (self._dfh * (amp[:, :, 1:] + amp[:, :, :-1])).sum(axis=(1, 2))
            else:
                vals = np.array([objective_from_amplitude(a, self.freqs, self.kind) for a in amp])
            vals[~np.isfinite(vals)] = math.inf
            out[ok] = vals
        return out

    def evaluate_with_reasons(self, X) -> tuple[np.ndarray, None]:
        """:meth:`evaluate_batch` in the form of :class:`~rollerbattery.design.problem.DesignProblem`.

        Parameters
        ----------
        X : array_like, shape (m, n_params)
            One tuning per row.

        Returns
        -------
        values : ndarray, shape (m,)
            ``inf`` for f <= 0, zeta < 0 or a failed eigen-decomposition.
        reasons : None
            No reasons (the evolution records ``objective returned inf``).
        """
        return self.evaluate_batch(X), None

    def uncontrolled_objective(self) -> float:
        """Objective of the battery without absorbers under the same roller forces (cached)."""
        if self._uncontrolled is None:
            bare = System(self.params.with_absorbers(None)).linearize()
            spec = self._load_spec
            if isinstance(spec, str) or np.asarray(spec).shape == (len(bare.rollers),):
                p = roller_load(bare, spec, self._F)
            else:  # generalized force of the controlled system: drop the absorber coordinates
                p = np.array([self.load[self.dofs.index(d)] for d in bare.dofs])
            res = frequency_response(bare, p, self.freqs, outputs=self.points)
            self._uncontrolled = frc_objective(res, self.kind, self.quantity, self.points)
        return self._uncontrolled

    def __repr__(self) -> str:
        return (f"LinearAbsorberProblem(absorbers={self.absorbers}, kind={self.kind!r}, quantity={self.quantity!r}, "
                f"n_freqs={len(self.freqs)}, n_dofs={self.n})")


__all__ = ["OBJECTIVE_KINDS", "QUANTITIES", "check_kind", "frc_objective", "objective_from_amplitude",
           "default_points", "check_masses", "absorber_masses", "LinearAbsorberProblem"]
