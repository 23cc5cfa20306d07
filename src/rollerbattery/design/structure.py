"""Absorber design for any linear structure given in a TOML file.

A structure is ``M q'' + C q' + K q = p e^{i omega t}`` with named DOFs, plus absorbers to tune.
Absorber ``a`` is a mass ``m_a`` with its own absolute coordinate ``y_a``, joined to the attachment
DOF ``q_j`` by a spring ``k_a = (2 pi f_a)^2 m_a`` and a dashpot ``d_a = 4 pi zeta_a f_a m_a``
(the same law as the battery's absorbers, paper Eqs. 6-7), so that

    K(x) = K_s (+) 0 + sum_a k_a (e_j - e_a)(e_j - e_a)^T,   C(x) likewise with d_a,

with ``x = [f_1, zeta_1, f_2, zeta_2, ...]`` (f in cycles per unit time of the matrices, zeta a
fraction). The objective is evaluated on the amplitudes omega^p |X| of the response DOFs over a
uniform frequency band, as for the battery (:mod:`rollerbattery.design.objectives`):
``area`` (sum of the integrals over f), ``h2`` (sum of the integrals of the squares) or ``peak``
(the largest amplitude, refined between grid points by a parabola through each local maximum).

File format (all keys; see ``examples/tmd_one_dof.toml``)::

    name = "one-DOF primary"          # optional
    dofs = ["x"]                      # DOF names, length n
    M = [[1.0]]                       # (n, n), symmetric positive definite
    K = [[39.478417604357]]           # (n, n)
    C = [[0.0]]                       # (n, n), optional (default zeros)
    load = {x = 1.0}                  # harmonic force amplitudes: {dof = value} or a list of n numbers

    [response]
    dofs = ["x"]                      # structure DOFs and/or absorber names (absolute displacement)
    quantity = "displacement"         # displacement | velocity | acceleration

    [band]                            # uniform grid of f (cycles per unit time)
    f_min = 0.5
    f_max = 1.5
    n = 4001

    [objective]
    kind = "peak"                     # area | peak | h2

    [[absorbers]]
    name = "TMD"
    dof = "x"                         # attachment DOF
    mass = 0.05
    f = [0.8, 1.1]                    # bounds of its frequency
    zeta = [0.01, 0.4]                # bounds of its damping ratio (fraction)

:func:`load_structure` validates a file and raises :class:`StructureError` naming the offending
key; :class:`StructureProblem` is the batched objective handed to
:func:`~rollerbattery.design.evolution.evolve`, a :class:`~rollerbattery.design.problem.DesignProblem`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal, Sequence

import numpy as np
import tomli_w
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..linear.frc import QUANTITIES, FRCResult
from ..parameters import ParameterError, read_toml
from .bounds import param_names
from .objectives import OBJECTIVE_KINDS

MAX_BAND_POINTS = 200_000


class StructureError(ParameterError):
    """A structure file or value was refused; the message names the key and the allowed values."""


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ResponseSpec(_Model):
    """Response DOFs and quantity entering the objective."""

    dofs: list[str] = Field(min_length=1, description="structure DOFs and/or absorber names")
    quantity: Literal["displacement", "velocity", "acceleration"] = "displacement"


class BandSpec(_Model):
    """Uniform frequency grid (cycles per unit time of the matrices)."""

    f_min: float = Field(ge=0, description="lowest frequency")
    f_max: float = Field(gt=0, description="highest frequency")
    n: int = Field(2001, ge=3, le=MAX_BAND_POINTS, description="number of grid points")

    @model_validator(mode="after")
    def _ordered(self) -> "BandSpec":
        if not self.f_max > self.f_min:
            raise ValueError(f"band: f_max = {self.f_max} must exceed f_min = {self.f_min}")
        return self

    def freqs(self) -> np.ndarray:
        """The grid, shape (n,)."""
        return np.linspace(self.f_min, self.f_max, self.n)


class ObjectiveSpec(_Model):
    """Objective kind."""

    kind: Literal["area", "peak", "h2"] = "peak"


def _bounds(name: str, lo_min: float, strict: bool):
    def check(v: list[float]) -> list[float]:
        if len(v) != 2:
            raise ValueError(f"{name} bounds must be [low, high], got {len(v)} numbers")
        lo, hi = v
        if (lo <= lo_min if strict else lo < lo_min) or not hi > lo:
            rel = ">" if strict else ">="
            raise ValueError(f"{name} bounds [{lo}, {hi}] must satisfy {lo_min} {'<' if strict else '<='} low < high "
                             f"(low {rel} {lo_min})")
        return v
    return check


class AbsorberSpec(_Model):
    """One absorber to tune: a mass on a spring and dashpot attached to a DOF."""

    name: str = Field(min_length=1, description="absorber name (its DOF name in results)")
    dof: str = Field(description="attachment DOF")
    mass: float = Field(gt=0, description="absorber mass m_a")
    f: list[float] = Field(description="bounds [low, high] of the absorber frequency f_a (> 0)")
    zeta: list[float] = Field(description="bounds [low, high] of the damping ratio zeta_a (fraction, >= 0)")

    _check_f = field_validator("f")(_bounds("f", 0.0, True))
    _check_zeta = field_validator("zeta")(_bounds("zeta", 0.0, False))


def _matrix(name: str, v: list[list[float]], n: int) -> np.ndarray:
    rows = [len(r) for r in v]
    if len(v) != n or any(r != n for r in rows):
        raise ValueError(f"{name} must be {n} x {n} (one row and column per DOF); got {len(v)} rows of lengths {rows}")
    return np.array(v, dtype=float)


class StructureSpec(_Model):
    """A linear structure with absorbers to tune (the TOML file's content)."""

    name: str = ""
    dofs: list[str] = Field(min_length=1, description="DOF names")
    M: list[list[float]] = Field(description="mass matrix (n, n)")
    K: list[list[float]] = Field(description="stiffness matrix (n, n)")
    C: list[list[float]] | None = Field(None, description="damping matrix (n, n); default zeros")
    load: list[float] | dict[str, float] = Field(description="force amplitudes: {dof = value} or n numbers")
    response: ResponseSpec
    band: BandSpec
    objective: ObjectiveSpec = ObjectiveSpec()
    absorbers: list[AbsorberSpec] = Field(min_length=1, description="absorbers to tune")

    @model_validator(mode="after")
    def _consistent(self) -> "StructureSpec":
        n = len(self.dofs)
        if len(set(self.dofs)) != n:
            dup = sorted({d for d in self.dofs if self.dofs.count(d) > 1})
            raise ValueError(f"dofs: duplicate names {dup}")
        M = _matrix("M", self.M, n)
        _matrix("K", self.K, n)
        if self.C is not None:
            _matrix("C", self.C, n)
        if not np.allclose(M, M.T, rtol=1e-12, atol=0):
            raise ValueError("M must be symmetric")
        if np.linalg.eigvalsh(M).min() <= 0:
            raise ValueError("M must be positive definite")
        if isinstance(self.load, dict):
            bad = [k for k in self.load if k not in self.dofs]
            if bad:
                raise ValueError(f"load: unknown DOF(s) {bad}; allowed: {', '.join(self.dofs)}")
        elif len(self.load) != n:
            raise ValueError(f"load must have {n} entries (one per DOF) or be a table {{dof = value}}; "
                             f"got {len(self.load)}")
        names = [a.name for a in self.absorbers]
        if len(set(names)) != len(names):
            raise ValueError(f"absorbers: duplicate names {sorted({a for a in names if names.count(a) > 1})}")
        clash = [a for a in names if a in self.dofs]
        if clash:
            raise ValueError(f"absorbers: names {clash} are also structure DOF names")
        for k, a in enumerate(self.absorbers):
            if a.dof not in self.dofs:
                raise ValueError(f"absorbers[{k}] ({a.name}).dof = {a.dof!r}: unknown DOF; "
                                 f"allowed: {', '.join(self.dofs)}")
        allowed = list(self.dofs) + names
        bad = [d for d in self.response.dofs if d not in allowed]
        if bad:
            raise ValueError(f"response.dofs: unknown {bad}; allowed: {', '.join(allowed)}")
        return self

    # -- arrays ------------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of structure DOFs."""
        return len(self.dofs)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Structure matrices (M, C, K), each of shape (n, n)."""
        n = self.n
        C = np.zeros((n, n)) if self.C is None else np.array(self.C, dtype=float)
        return np.array(self.M, dtype=float), C, np.array(self.K, dtype=float)

    def load_vector(self) -> np.ndarray:
        """Force amplitudes per structure DOF, shape (n,)."""
        if isinstance(self.load, dict):
            p = np.zeros(self.n)
            for k, v in self.load.items():
                p[self.dofs.index(k)] = v
            return p
        return np.array(self.load, dtype=float)

    def bounds(self) -> list[tuple[float, float]]:
        """DE bounds [(f_lo, f_hi), (zeta_lo, zeta_hi), ...] in the order of x."""
        out: list[tuple[float, float]] = []
        for a in self.absorbers:
            out += [tuple(a.f), tuple(a.zeta)]
        return out


# -- loading and errors -----------------------------------------------------------------------------
def _format_errors(exc: ValidationError, source: str | None) -> str:
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "(structure)"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "missing":
            lines.append(f"{loc}: missing required value")
        elif err["type"] == "extra_forbidden":
            lines.append(f"{loc}: unknown key")
        elif err["type"] == "literal_error":
            lines.append(f"{loc} = {err.get('input')!r}: {msg}")
        elif isinstance(err.get("input"), (dict, list)) or loc == "(structure)":
            lines.append(msg if loc == "(structure)" else f"{loc}: {msg}")
        else:
            lines.append(f"{loc} = {err.get('input')!r}: {msg}")
    head = f"invalid structure in {source}" if source else "invalid structure"
    return head + ":\n  " + "\n  ".join(lines)


def structure_from_dict(data: dict[str, Any], source: str | None = None) -> StructureSpec:
    """Validate a structure given as a dict (the parsed TOML).

    Parameters
    ----------
    data : dict
        Keys as in the module docstring.
    source : str, optional
        File name used in error messages.

    Returns
    -------
    StructureSpec

    Raises
    ------
    StructureError
        Naming each refused key and the allowed values.
    """
    try:
        return StructureSpec.model_validate(data)
    except ValidationError as exc:
        raise StructureError(_format_errors(exc, source)) from None


def load_structure(path: str | Path) -> StructureSpec:
    """Read and validate a structure TOML file.

    Parameters
    ----------
    path : str or Path
        The TOML file (format in the module docstring).

    Returns
    -------
    StructureSpec

    Raises
    ------
    StructureError
        For an unreadable or malformed file or a refused value (the message names the key).
    """
    try:
        data = read_toml(path)
    except ParameterError as exc:
        raise StructureError(str(exc).replace("parameter file", "structure file")) from None
    return structure_from_dict(data, source=str(path))


# -- objective helpers ----------------------------------------------------------------------------
def refined_peak(amp: np.ndarray) -> np.ndarray:
    """Largest value of sampled curves, refined by a parabola through each interior local maximum.

    Parameters
    ----------
    amp : ndarray, shape (..., n_freqs)
        Amplitudes on a uniform grid.

    Returns
    -------
    ndarray, shape amp.shape[:-1]
        Max over the grid ends and the parabola vertices ``y1 - (y0 - y2)^2 / (8 (y0 - 2 y1 + y2))``
        of the local maxima (exact for a parabola; error O(h^4) for a smooth peak of grid step h).
    """
    y0, y1, y2 = amp[..., :-2], amp[..., 1:-1], amp[..., 2:]
    curv = y0 - 2.0 * y1 + y2
    local = (y1 >= y0) & (y1 >= y2) & (curv < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(local, y1 - (y0 - y2) ** 2 / (8.0 * np.where(local, curv, -1.0)), -np.inf)
    return np.maximum(vertex.max(axis=-1), np.maximum(amp[..., 0], amp[..., -1]))


# -- the problem ----------------------------------------------------------------------------------
class StructureProblem:
    """Batched objective of an absorber tuning on a linear structure.

    Parameters
    ----------
    spec : StructureSpec or str or Path
        The structure (or its TOML file).
    kind : {"area", "peak", "h2"}, optional
        Objective; default the file's ``objective.kind``.
    method : {"modal", "direct"}
        ``modal``: complex modal superposition of the state-space system, vectorized over the
        population (falls back to ``direct`` for a member whose eigenvectors are ill-conditioned);
        ``direct``: one complex solve per frequency.

    Attributes
    ----------
    absorbers : tuple of str
        Absorber names, in the order of x = [f_1, zeta_1, f_2, zeta_2, ...].
    names : list of str
        Names of the coordinates of x: ``f_<absorber>``, ``zeta_<absorber>``.
    bounds : list of (float, float)
        DE bounds of x, from the file's absorber tables.
    masses : ndarray, shape (n_absorbers,)
    dofs : tuple of str
        DOFs of the controlled system: the structure DOFs, then the absorber names.
    freqs : ndarray, shape (n_freqs,)
        Frequency grid, cycles per unit time.
    n_params : int
        2 n_absorbers.
    """

    def __init__(self, spec: "StructureSpec | str | Path", kind: str | None = None, method: str = "modal") -> None:
        if not isinstance(spec, StructureSpec):
            spec = load_structure(spec)
        self.spec = spec
        self.kind = spec.objective.kind if kind is None else kind
        if self.kind not in OBJECTIVE_KINDS:
            raise ValueError(f"kind = {self.kind!r}: unknown objective kind; allowed: {', '.join(OBJECTIVE_KINDS)}")
        if method not in ("modal", "direct"):
            raise ValueError(f"unknown method {method!r}; allowed: modal, direct")
        self.method = method
        self.quantity = spec.response.quantity
        self._p = QUANTITIES[self.quantity]
        self.absorbers = tuple(a.name for a in spec.absorbers)
        self.names = param_names(self.absorbers)
        self.n_params = 2 * len(self.absorbers)
        self.masses = np.array([a.mass for a in spec.absorbers])
        self.bounds = spec.bounds()
        self.freqs = spec.band.freqs()
        self.omega = 2 * np.pi * self.freqs
        self._wp = self.omega ** self._p
        self._dfh = 0.5 * np.diff(self.freqs)

        Ms, Cs, Ks = spec.matrices()
        ns, na = spec.n, len(self.absorbers)
        N = ns + na
        self.n = N
        self.dofs = tuple(spec.dofs) + self.absorbers
        self.M = np.zeros((N, N))
        self.M[:ns, :ns] = Ms
        self.M[ns:, ns:] = np.diag(self.masses)
        self.K0 = np.zeros((N, N))
        self.K0[:ns, :ns] = Ks
        self.C0 = np.zeros((N, N))
        self.C0[:ns, :ns] = Cs
        # connection vectors e_j - e_a, shape (na, N)
        self._E = np.zeros((na, N))
        for k, a in enumerate(spec.absorbers):
            self._E[k, spec.dofs.index(a.dof)] = 1.0
            self._E[k, ns + k] = -1.0
        self.load = np.zeros(N)
        self.load[:ns] = spec.load_vector()
        self.outputs = tuple(spec.response.dofs)
        self._out_idx = np.array([self.dofs.index(d) for d in self.outputs])
        self._Minv = np.linalg.inv(self.M)
        self._b = np.zeros(2 * N, dtype=complex)
        self._b[N:] = self._Minv @ self.load
        self._uncontrolled: float | None = None

    # -- parameter vector --------------------------------------------------------------------------
    def _split(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return X[:, 0::2], X[:, 1::2]

    def absorbers_from_x(self, x) -> dict[str, dict[str, float]]:
        """Absorber table {name: {"mass", "f", "zeta"}} of a parameter vector x, shape (n_params,).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, ...] (zeta a fraction).

        Returns
        -------
        dict of str to dict
        """
        x = self._check_x(x)
        return {n: {"mass": float(m), "f": float(x[2 * k]), "zeta": float(x[2 * k + 1])}
                for k, (n, m) in enumerate(zip(self.absorbers, self.masses))}

    def x_from_absorbers(self, absorbers: dict[str, Any]) -> np.ndarray:
        """Parameter vector of a table {name: {"f", "zeta", ...}} (dicts or objects with ``f``, ``zeta``).

        Parameters
        ----------
        absorbers : dict
            Must hold every absorber of the problem.

        Returns
        -------
        ndarray, shape (n_params,)
        """
        missing = [n for n in self.absorbers if n not in absorbers]
        if missing:
            raise ValueError(f"absorbers {', '.join(missing)} missing from the table")

        def get(a, k):
            return a[k] if isinstance(a, dict) else getattr(a, k)
        return np.array([float(get(absorbers[n], k)) for n in self.absorbers for k in ("f", "zeta")])

    def _check_x(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_params,):
            raise ValueError(f"x must have shape ({self.n_params},) = [f, zeta] per absorber "
                             f"({', '.join(self.absorbers)}); got {x.shape}")
        return x

    def matrices(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Controlled (M, C(x), K(x)), each (N, N), N = n + n_absorbers.

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, ...] (zeta a fraction).

        Returns
        -------
        (ndarray, ndarray, ndarray)
        """
        x = self._check_x(x)
        k, d = self._kd(x[None, :])
        K = self.K0 + np.einsum("a,ai,aj->ij", k[0], self._E, self._E)
        C = self.C0 + np.einsum("a,ai,aj->ij", d[0], self._E, self._E)
        return self.M.copy(), C, K

    def _kd(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, z = self._split(X)
        return (2 * np.pi * f) ** 2 * self.masses, 4 * np.pi * z * f * self.masses

    # -- responses ---------------------------------------------------------------------------------
    def _direct(self, K: np.ndarray, C: np.ndarray, load: np.ndarray, idx: np.ndarray) -> np.ndarray:
        w = self.omega
        nk = len(load)  # N, or the structure block only (uncontrolled)
        M = self.M[:nk, :nk]
        Z = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
        X = np.linalg.solve(Z, np.broadcast_to(load.astype(complex), (len(w), len(load)))[..., None])[..., 0]
        return X[:, idx].T  # (n_out, n_freqs)

    def complex_response(self, X) -> np.ndarray:
        """Complex displacement amplitudes at the response DOFs.

        Parameters
        ----------
        X : array_like, shape (m, n_params) or (n_params,)
            Tunings.

        Returns
        -------
        ndarray, shape (m, n_outputs, n_freqs), complex
        """
        X = np.atleast_2d(np.asarray(X, dtype=float))
        N, m = self.n, X.shape[0]
        k, d = self._kd(X)
        Ks = self.K0[None] + np.einsum("ma,ai,aj->mij", k, self._E, self._E)
        Cs = self.C0[None] + np.einsum("ma,ai,aj->mij", d, self._E, self._E)
        out = np.empty((m, len(self.outputs), len(self.freqs)), dtype=complex)
        if self.method == "direct":
            for i in range(m):
                out[i] = self._direct(Ks[i], Cs[i], self.load, self._out_idx)
            return out
        A = np.zeros((m, 2 * N, 2 * N))
        A[:, :N, N:] = np.eye(N)
        A[:, N:, :N] = -self._Minv @ Ks
        A[:, N:, N:] = -self._Minv @ Cs
        lam, V = np.linalg.eig(A)
        iw = 1j * self.omega
        for i in range(m):
            if not np.all(np.isfinite(lam[i])) or np.linalg.cond(V[i]) > 1e10:
                out[i] = self._direct(Ks[i], Cs[i], self.load, self._out_idx)
                continue
            beta = np.linalg.solve(V[i], self._b)
            res = V[i][self._out_idx] * beta  # (n_out, 2N)
            out[i] = res @ (1.0 / (iw[None, :] - lam[i][:, None]))
        return out

    def amplitudes(self, X) -> np.ndarray:
        """omega^p |X| at the response DOFs, shape (m, n_outputs, n_freqs), for tunings X (m, n_params).

        Parameters
        ----------
        X : array_like, shape (m, n_params)
            One tuning per row.

        Returns
        -------
        ndarray, shape (m, n_outputs, n_freqs)
        """
        R = self.complex_response(X)
        return np.abs(R) * self._wp

    def _reduce(self, amp: np.ndarray) -> np.ndarray:
        """Objective per member from amplitudes (m, n_outputs, n_freqs)."""
        if self.kind == "area":
            return (self._dfh * (amp[..., 1:] + amp[..., :-1])).sum(axis=(-1, -2))
        if self.kind == "h2":
            a2 = amp**2
            return (self._dfh * (a2[..., 1:] + a2[..., :-1])).sum(axis=(-1, -2))
        return refined_peak(amp).max(axis=-1)

    def evaluate_batch(self, X) -> np.ndarray:
        """Objectives of the rows of X, shape (m, n_params) -> (m,); ``inf`` for f <= 0, zeta < 0 or failures.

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
        f, z = self._split(X)
        ok = np.all(np.isfinite(X), axis=1) & np.all(f > 0, axis=1) & np.all(z >= 0, axis=1)
        out = np.full(X.shape[0], np.inf)
        if ok.any():
            try:
                vals = self._reduce(self.amplitudes(X[ok]))
            except np.linalg.LinAlgError:
                vals = np.array([self._safe_one(x) for x in X[ok]])
            out[ok] = np.where(np.isfinite(vals), vals, np.inf)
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
            ``inf`` for f <= 0, zeta < 0 or failures.
        reasons : None
            No reasons (the evolution records ``objective returned inf``).
        """
        return self.evaluate_batch(X), None

    def _safe_one(self, x: np.ndarray) -> float:
        try:
            return float(self._reduce(self.amplitudes(x[None, :]))[0])
        except np.linalg.LinAlgError:
            return math.inf

    def evaluate(self, x) -> float:
        """Objective of one tuning x, shape (n_params,).

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, ...] (zeta a fraction).

        Returns
        -------
        float
        """
        return float(self.evaluate_batch(self._check_x(x)[None, :])[0])

    __call__ = evaluate

    def uncontrolled_objective(self) -> float:
        """Objective of the structure without absorbers (``inf`` if it is undamped at a grid frequency)."""
        if self._uncontrolled is None:
            ns = self.spec.n
            if any(d not in self.spec.dofs for d in self.outputs):
                self._uncontrolled = math.nan  # an absorber DOF is a response: no uncontrolled analog
            else:
                idx = np.array([self.spec.dofs.index(d) for d in self.outputs])
                with np.errstate(all="ignore"):
                    try:
                        R = self._direct(self.K0[:ns, :ns], self.C0[:ns, :ns], self.load[:ns], idx)
                        val = float(self._reduce((np.abs(R) * self._wp)[None])[0])
                    except np.linalg.LinAlgError:
                        val = math.inf
                self._uncontrolled = val if math.isfinite(val) else math.inf
        return self._uncontrolled

    def response(self, x) -> FRCResult:
        """Full :class:`~rollerbattery.linear.frc.FRCResult` of a tuning x (n_params,) at the response DOFs.

        Parameters
        ----------
        x : array_like, shape (n_params,)
            Tuning [f_1, zeta_1, ...] (zeta a fraction).

        Returns
        -------
        FRCResult
        """
        R = self.complex_response(self._check_x(x)[None, :])[0]
        resp = np.zeros((len(self.outputs), 2, len(self.freqs)), dtype=complex)
        resp[:, 0] = R
        return FRCResult(freqs=self.freqs.copy(), response=resp, outputs=self.outputs,
                         components=(1,) * len(self.outputs), load=self.load.copy(), dofs=self.dofs, method=self.method)

    def __repr__(self) -> str:
        return (f"StructureProblem({self.spec.name!r}, absorbers={self.absorbers}, kind={self.kind!r}, "
                f"quantity={self.quantity!r}, n_freqs={len(self.freqs)})")


# -- design files ---------------------------------------------------------------------------------
def design_to_toml(absorbers: dict[str, dict[str, float]]) -> str:
    """A design file ``[absorbers.<name>]`` with ``mass``, ``f``, ``zeta`` (read by :func:`load_design`).

    Parameters
    ----------
    absorbers : dict
        {name: {"mass": float, "f": float, "zeta": float}} (zeta a fraction).

    Returns
    -------
    str
        TOML text.
    """
    return tomli_w.dumps({"absorbers": {n: {k: float(v) for k, v in a.items()} for n, a in absorbers.items()}})


def load_design(path: str | Path, problem: StructureProblem | None = None) -> dict[str, dict[str, float]]:
    """Read a design file written by :func:`design_to_toml` (or ``design-linear --structure ... --out``).

    Parameters
    ----------
    path : str or Path
        TOML file with ``[absorbers.<name>]`` tables holding ``f`` and ``zeta`` (and ``mass``).
    problem : StructureProblem, optional
        If given, the file must name exactly the problem's absorbers.

    Returns
    -------
    dict
        {name: {"f": float, "zeta": float, ...}}.

    Raises
    ------
    StructureError
        Missing or unknown absorbers, or missing/non-positive f or negative zeta.
    """
    data = read_toml(path).get("absorbers")
    if not isinstance(data, dict) or not data:
        raise StructureError(f"{path}: expected [absorbers.<name>] tables")
    out: dict[str, dict[str, float]] = {}
    for name, t in data.items():
        if not isinstance(t, dict) or "f" not in t or "zeta" not in t:
            raise StructureError(f"{path}: absorbers.{name} needs f and zeta")
        f, z = float(t["f"]), float(t["zeta"])
        if not (f > 0 and z >= 0 and math.isfinite(f) and math.isfinite(z)):
            raise StructureError(f"{path}: absorbers.{name}: need f > 0 and zeta >= 0; got f = {f}, zeta = {z}")
        out[name] = {k: float(v) for k, v in t.items()}
    if problem is not None and set(out) != set(problem.absorbers):
        raise StructureError(f"{path}: absorbers {sorted(out)} do not match the structure's {list(problem.absorbers)}")
    return out


def den_hartog(mu: float) -> tuple[float, float]:
    """Den Hartog's equal-peak tuning (f_a / f_p, zeta_a) of a TMD on an undamped one-DOF primary.

    Parameters
    ----------
    mu : float
        Mass ratio m_a / m_p.

    Returns
    -------
    (float, float)
        ``1 / (1 + mu)`` and ``sqrt(3 mu / (8 (1 + mu)))`` (zeta relative to the absorber's own
        frequency). An approximation of the exact H-infinity optimum (:func:`hinf_exact`): within
        0.005 % in f and 0.5 % in zeta for mu <= 0.1.
    """
    return 1.0 / (1.0 + mu), math.sqrt(3.0 * mu / (8.0 * (1.0 + mu)))


def hinf_exact(mu: float) -> tuple[float, float]:
    """Exact H-infinity optimum (f_a / f_p, zeta_a) of a TMD on a force-excited undamped primary.

    Parameters
    ----------
    mu : float
        Mass ratio m_a / m_p.

    Returns
    -------
    (float, float)
        The closed form of Nishihara & Asami (2002, J. Vib. Acoust. 124:576),
        ``f = 2/(1+mu) sqrt(2 (16 + 23 mu + 9 mu^2 + 2 (2 + mu) sqrt(4 + 3 mu)) / (3 (64 + 80 mu + 27 mu^2)))``,
        ``zeta = sqrt((8 + 9 mu - 4 sqrt(4 + 3 mu)) / (1 + mu)) / 4`` (checked numerically in the tests).
    """
    s = math.sqrt(4.0 + 3.0 * mu)
    f = 2.0 / (1.0 + mu) * math.sqrt(2.0 * (16 + 23 * mu + 9 * mu**2 + 2 * (2 + mu) * s) / (3 * (64 + 80 * mu + 27 * mu**2)))
    return f, 0.25 * math.sqrt((8 + 9 * mu - 4 * s) / (1 + mu))


def warburton_h2(mu: float) -> tuple[float, float]:
    """Warburton's H2 optimum (f_a / f_p, zeta_a): displacement of a force-excited undamped primary.

    Parameters
    ----------
    mu : float
        Mass ratio m_a / m_p.

    Returns
    -------
    (float, float)
        ``sqrt(1 + mu/2) / (1 + mu)`` and ``sqrt(mu (4 + 3 mu) / (8 (1 + mu) (2 + mu)))``; exact
        minimizer of the integral of |X|^2 over all frequencies (Warburton 1982, Earthq. Eng.
        Struct. Dyn. 10:381).
    """
    return math.sqrt(1.0 + mu / 2.0) / (1.0 + mu), math.sqrt(mu * (4 + 3 * mu) / (8 * (1 + mu) * (2 + mu)))


def one_dof_structure(mu: float, kind: str = "peak", f_p: float = 1.0, band: tuple[float, float, int] | None = None,
                      f_bounds: tuple[float, float] = (0.7, 1.1), zeta_bounds: tuple[float, float] = (0.005, 0.4)
                      ) -> StructureSpec:
    """A unit-mass undamped one-DOF primary of frequency f_p with one TMD of mass mu (for validation).

    Parameters
    ----------
    mu : float
        Absorber mass (= mass ratio, the primary mass is 1).
    kind : {"area", "peak", "h2"}
        Objective on the primary's displacement.
    f_p : float
        Primary natural frequency, cycles per unit time.
    band : (f_min, f_max, n), optional
        Frequency grid in units of f_p; default (0.5, 1.5, 4001) for ``peak``, (0, 10, 20001) otherwise.
    f_bounds, zeta_bounds : (float, float)
        DE bounds of f_a / f_p and zeta_a.

    Returns
    -------
    StructureSpec
    """
    if band is None:
        band = (0.5, 1.5, 4001) if kind == "peak" else (0.0, 10.0, 20001)
    return structure_from_dict({
        "name": f"one-DOF primary, TMD mass ratio {mu}", "dofs": ["x"], "M": [[1.0]],
        "K": [[(2 * math.pi * f_p) ** 2]], "C": [[0.0]], "load": {"x": 1.0},
        "response": {"dofs": ["x"], "quantity": "displacement"},
        "band": {"f_min": band[0] * f_p, "f_max": band[1] * f_p, "n": int(band[2])},
        "objective": {"kind": kind},
        "absorbers": [{"name": "TMD", "dof": "x", "mass": mu, "f": [f_bounds[0] * f_p, f_bounds[1] * f_p],
                       "zeta": list(zeta_bounds)}],
    })


__all__ = ["StructureError", "StructureSpec", "AbsorberSpec", "BandSpec", "ResponseSpec", "ObjectiveSpec",
           "load_structure", "structure_from_dict", "StructureProblem", "refined_peak", "design_to_toml",
           "load_design", "den_hartog", "hinf_exact", "warburton_h2", "one_dof_structure"]
