"""Assembly of the whole model: named DOFs, points, nonlinear equations and linearization.

The global equations are

    M(q) q'' = F(q, q', t),
    M = sum_e A_e^T M_e(A_e q) A_e + M_lin,
    F = -sum_e A_e^T f_e(A_e q, A_e q', w(t)) - K_lin q - D q' + F_ext,

where A_e maps the global DOFs to the local coordinates of element e (a gather, except for
v_C = sum_l psi_l(1) eta_l), M_e and f_e come from :mod:`rollerbattery.model.derive`, M_lin and
K_lin are the cable and beam quadratic energies, and D is the diagonal structural damping
(Eq. 5, d_m q'_m). No equation of motion is written here: only the maps A_e.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from ..parameters import Parameters
from . import beam as _beam
from . import cable as _cable
from .derive import generated
from .elements import VEHICLE_PARAMS, battery_params
from .geometry import cable_nodes, roller_nodes

POINTS: tuple[str, ...] = ("P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "A1", "A2", "A3", "A4", "B1", "B2", "C")
"""The fifteen output points of the paper's Tables 7-8 (P_i: sheave centres); another battery:
:attr:`System.points` (its rollers, then its hinges in DOF order)."""

DOF_GROUPS: tuple[str, ...] = ("theta_A", "theta_B", "theta_C", "vehicle", "cable", "beam", "absorbers")


def dof_group(name: str, tree=None) -> str:
    """Coordinate group of a DOF name (for kinetic-energy shares, damping groups).

    Parameters
    ----------
    name : str
        a DOF name such as ``theta_A1`` or ``X_7``
    tree : BatteryTree, optional
        the battery, whose balancer rotations are grouped by
        :meth:`~rollerbattery.battery.BatteryTree.damping_group` (default: the paper's stages)
    """
    if tree is not None and name.startswith("theta_"):
        return tree.damping_group(name.removeprefix("theta_"))
    if name.startswith("theta_A"):
        return "theta_A"
    if name.startswith("theta_B"):
        return "theta_B"
    if name == "theta_C":
        return "theta_C"
    if name in ("u_cab", "w_cab"):
        return "vehicle"
    if name.startswith("X_"):
        return "cable"
    if name.startswith("eta_"):
        return "beam"
    if name.startswith("delta_"):
        return "absorbers"
    raise KeyError(name)


@dataclass(frozen=True)
class LinearSystem:
    """Linearization M q'' + C q' + K q = B_h h(t) + F about the reference configuration.

    Attributes
    ----------
    M, C, K : ndarray, shape (n, n)
        Mass, damping and stiffness matrices (nondimensional).
    dofs : tuple of str
        DOF names, length n.
    B_h : ndarray, shape (n, n_rollers)
        Generalized force per unit grip separation h_i at roller P_i.
    point_jacobians : dict of str to ndarray (2, n)
        Linear map from q to the displacement (e1, e2 components) of each named point.
    points : tuple of str
        The output points: rollers, then hinges (the paper's fifteen :data:`POINTS`).
    rollers : tuple of str
        P1..Pn.
    tree : BatteryTree or None
        The battery, which groups its balancer rotations (:func:`dof_group`); None for the paper's stages
        or a structure without balancers.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    dofs: tuple[str, ...]
    B_h: np.ndarray
    point_jacobians: dict[str, np.ndarray] = field(repr=False)
    points: tuple[str, ...] = POINTS
    rollers: tuple[str, ...] = POINTS[:8]
    tree: Any = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return len(self.dofs)

    def index(self, dof: str) -> int:
        """Position of a named DOF.

        Parameters
        ----------
        dof : str
            DOF name
        """
        return self.dofs.index(dof)


class System:
    """The roller-battery model for one parameter set.

    Parameters
    ----------
    params : Parameters
        Nondimensional parameters; ``params.absorbers`` lists the installed absorbers.
    vehicle : bool
        Include the cabin DOFs ``u_cab`` and ``w_cab`` (the cabin's horizontal and vertical
        displacement; the paper's theta_cab and b follow from them, see
        :func:`rollerbattery.model.elements.vehicle`). The paper's eigen-analyses omit them.

    Attributes
    ----------
    dofs : tuple of str
        Names of the generalized coordinates, in the order of the paper's Eq. 5.
    A_battery : ndarray, shape (nu, n)
        Gather u = A q of the battery element's nu local coordinates (``BATTERY_COORDS``).
    A_idx, A_coef : ndarray, shape (nu, width)
        ``A_battery`` by sparse rows: global DOF (int64) and coefficient of each nonzero of a row.
    A_cnt : ndarray of int64, shape (nu,)
        Number of nonzeros of each row.
    """

    def __init__(self, params: Parameters, *, vehicle: bool = False) -> None:
        self.params = params
        self.has_vehicle = vehicle
        self.tree = tree = params.tree
        self.sites: tuple[str, ...] = tree.balancer_names
        self.rollers: tuple[str, ...] = tree.roller_names
        self.points: tuple[str, ...] = self.rollers + self.sites
        self.battery_params: tuple[str, ...] = tuple(battery_params(tree))
        self.absorbers = tuple(n for n in self.sites if n in params.absorbers)
        self.nodes = cable_nodes(params)
        self.roller_nodes = roller_nodes(params)
        n_nodes = len(self.nodes)
        nl = params.beam.modes
        dofs = [f"theta_{b}" for b in self.sites]
        if vehicle:
            dofs += ["u_cab", "w_cab"]
        dofs += [f"X_{i + 1}" for i in range(1, n_nodes - 1)]
        dofs += [f"eta_{l}" for l in range(1, nl + 1)]
        dofs += [f"delta_{a}" for a in self.absorbers]
        self.dofs: tuple[str, ...] = tuple(dofs)
        self.n = len(dofs)
        ix = {d: i for i, d in enumerate(dofs)}
        self._ix = ix

        # battery element gather: local u = A q
        gen = generated(tree)
        self._gen = gen
        coords = gen.BATTERY_COORDS
        A = np.zeros((len(coords), self.n))
        psi1 = _beam.tip_values(nl)
        for k, c in enumerate(coords):
            if c in ix:
                A[k, ix[c]] = 1.0
            elif c == "v_C":
                for l in range(nl):
                    A[k, ix[f"eta_{l + 1}"]] = psi1[l]
            elif c.startswith("XP"):
                node = self.roller_nodes[int(c[2:]) - 1]
                A[k, ix[f"X_{node + 1}"]] = 1.0
            elif c.startswith("delta_"):
                pass  # absent absorber: local coordinate held at zero
            else:  # pragma: no cover - elements and system out of step
                raise KeyError(c)
        self.A_battery = A
        self.A_idx, self.A_coef, self.A_cnt = _sparse_rows(A)
        self.p_battery = battery_parameter_vector(params, self.battery_params)
        self.p_vehicle = vehicle_parameter_vector(params)

        # linear continua: cable string and beam modes
        M_lin = np.zeros((self.n, self.n))
        K_lin = np.zeros((self.n, self.n))
        Mc, Kc = _cable.assemble(self.nodes, params.cable.tension, params.cable.mass_per_length)
        xi = [ix[f"X_{i + 1}"] for i in range(1, n_nodes - 1)]
        M_lin[np.ix_(xi, xi)] = Mc
        K_lin[np.ix_(xi, xi)] = Kc
        ei = [ix[f"eta_{l}"] for l in range(1, nl + 1)]
        M_lin[ei, ei] = 1.0
        K_lin[ei, ei] = _beam.stiffness_diagonal(nl)
        self.M_lin, self.K_lin = M_lin, K_lin
        self.D = self._structural_damping()

    # -- structure --------------------------------------------------------------------------
    @property
    def gamma_points(self) -> tuple[str, ...]:
        """Points of Gamma (Eq. 9): the hinges, root first, stage by stage, left to right (the paper's C, B1, B2, A1..A4)."""
        nodes = self.tree.nodes
        return tuple(sorted(self.sites, key=lambda b: (nodes[b].depth, nodes[b].x)))

    @property
    def gamma_index(self) -> tuple[int, ...]:
        """Positions of :attr:`gamma_points` in :attr:`points`."""
        return tuple(self.points.index(p) for p in self.gamma_points)

    def index(self, dof: str) -> int:
        """Position of a named DOF in the state vector.

        Parameters
        ----------
        dof : str
            DOF name
        """
        return self._ix[dof]

    def _structural_damping(self) -> np.ndarray:
        """Diagonal d_m = 2 c_g M_mm from the absorber-free linear mass matrix (Eq. 5)."""
        p = self.params
        bare = battery_parameter_vector(p.with_absorbers(None), self.battery_params)
        M0u = self._gen.battery_linear(bare)[0]
        Mdiag = np.diag(self.A_battery.T @ M0u @ self.A_battery + self.M_lin)
        c = {"theta_A": p.damping.theta_A, "theta_B": p.damping.theta_B, "theta_C": p.damping.theta_C,
             "cable": p.damping.cable, "beam": p.damping.beam, "absorbers": 0.0}
        d = np.array([2.0 * c.get(dof_group(n, self.tree), 0.0) * Mdiag[i] for i, n in enumerate(self.dofs)])
        return d  # the cabin's suspension and pendulum damping act through the vehicle element

    # -- linearization --------------------------------------------------------------------------
    def linearize(self) -> LinearSystem:
        """Linearize about the reference configuration (at rest, grip inputs zero)."""
        if self.has_vehicle:
            raise NotImplementedError("the linearization omits the vehicle, as the paper's eigen-analysis")
        M0u, G0u, K0u, B0u, J0u = self._gen.battery_linear(self.p_battery)
        A = self.A_battery
        M = A.T @ M0u @ A + self.M_lin
        K = A.T @ K0u @ A + self.K_lin
        C = A.T @ G0u @ A + np.diag(self.D)
        B_h = -(A.T @ B0u)
        names = self._gen.BATTERY_POINTS
        J = {name: J0u[k] @ A for k, name in enumerate(names)}
        return LinearSystem(M=M, C=C, K=K, dofs=self.dofs, B_h=B_h, point_jacobians=J, points=self.points,
                            rollers=self.rollers, tree=self.tree)

    # -- nonlinear equations ---------------------------------------------------------------------
    def mass_and_force(self, q: np.ndarray, qd: np.ndarray, h: np.ndarray | None = None,
                       hd: np.ndarray | None = None, hdd: np.ndarray | None = None,
                       damping: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """M(q) and F(q, q', h) of M q'' = F (no vehicle), shapes (n, n) and (n,).

        Parameters
        ----------
        q, qd : ndarray, shape (n,)
            generalized coordinates and velocities
        h, hd, hdd : ndarray, shape (n_rollers,), optional
            grip separations and their first two time derivatives (default zero)
        damping : bool
            include the structural and absorber damping
        """
        z = np.zeros(len(self.rollers))
        M = np.empty((self.n, self.n))
        F = np.empty(self.n)
        D = self.D if damping else np.zeros(self.n)
        p = self.p_battery if damping else _undamped(self.p_battery, self.battery_params)
        _assemble(self._gen, q, qd, z if h is None else h, z if hd is None else hd, z if hdd is None else hdd, p,
                  self.A_idx, self.A_coef, self.A_cnt, self.M_lin, self.K_lin, D, M, F)
        return M, F

    def rhs(self, damping: bool = True):
        """A numba-compiled y' = g(t, y) for the free system (no vehicle, no grip), y = [q, q'].

        Parameters
        ----------
        damping : bool
            include the structural and absorber damping
        """
        n = self.n
        D = self.D if damping else np.zeros(n)
        p = self.p_battery if damping else _undamped(self.p_battery, self.battery_params)
        args = (p, self.A_idx, self.A_coef, self.A_cnt, self.M_lin, self.K_lin, D)
        gen = self._gen

        def g(t: float, y: np.ndarray) -> np.ndarray:
            return _free_rhs(gen, y, n, *args)

        return g

    def energy(self, q: np.ndarray, qd: np.ndarray) -> float:
        """Total mechanical energy T + V of the free system (no vehicle, h = 0).

        Parameters
        ----------
        q, qd : ndarray, shape (n,)
            generalized coordinates and velocities
        """
        u = self.A_battery @ q
        ud = self.A_battery @ qd
        z = np.zeros(len(self.rollers))
        E = self._gen.battery_energy(u, ud, z, z, z, self.p_battery)[0]
        return float(E + 0.5 * qd @ self.M_lin @ qd + 0.5 * q @ self.K_lin @ q)

    def point_kinematics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> dict[str, np.ndarray]:
        """Position, velocity and acceleration (rows) of each named point, arrays of shape (3, 2).

        Parameters
        ----------
        q, qd, qdd : ndarray, shape (n,)
            generalized coordinates, velocities and accelerations
        """
        z = np.zeros(len(self.rollers))
        A = self.A_battery
        names = self._gen.BATTERY_POINTS
        out = np.zeros((len(names), 3, 2))
        self._gen.battery_points(A @ q, A @ qd, z, z, z, self.p_battery, A @ qdd, out)
        return {n: out[k] for k, n in enumerate(names)}


def _undamped(p: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    q = p.copy()
    for k, name in enumerate(names):
        if name.startswith("c_"):
            q[k] = 0.0
    return q


def vehicle_parameter_vector(params: Parameters) -> np.ndarray:
    """Flat runtime parameter vector of the vehicle element, in the order of ``VEHICLE_PARAMS``.

    d_b = 2 zeta_b sqrt(k_b m_cab) and d_theta = 2 zeta_theta m_cab L_cab^2 sqrt(g/L_cab) turn the
    paper's suspension and pendulum damping ratios into coefficients (docs/model.md item 12);
    w_on = 1.0 when ``cabin.weight_on_cable`` puts the cabin's weight on the cable, else 0.0
    (:func:`rollerbattery.model.elements.vehicle`).

    Parameters
    ----------
    params : Parameters
        model parameters
    """
    cab, g = params.cabin, params.geometry
    vals = {"phi": g.phi_R, "m_cab": cab.mass, "L_cab": cab.arm_length, "k_b": cab.suspension_stiffness,
            "g": cab.gravity,
            "d_b": 2 * cab.suspension_damping_ratio * np.sqrt(cab.suspension_stiffness * cab.mass),
            "d_theta": 2 * cab.pendulum_damping_ratio * cab.mass * cab.arm_length**2
            * np.sqrt(cab.gravity / cab.arm_length),
            "w_on": 1.0 if cab.weight_on_cable else 0.0}
    return np.array([vals[k] for k in VEHICLE_PARAMS], dtype=float)


def battery_parameter_vector(params: Parameters, names: tuple[str, ...] | None = None) -> np.ndarray:
    """Flat runtime parameter vector of the battery element, in the order of :func:`~.elements.battery_params`.

    Parameters
    ----------
    params : Parameters
        model parameters; ``params.absorbers`` are installed, the other sites get zero mass and stiffness
    names : tuple of str, optional
        the parameter names of ``params.tree`` (computed when not given)
    """
    tree = params.tree
    names = tuple(battery_params(tree)) if names is None else names
    vals = {"phi": params.geometry.phi_R, "K": params.cable.contact_stiffness}
    for name, node in tree.nodes.items():
        if node.is_roller:
            vals.update({f"mr_{name}": node.mass, f"xp_{name}": node.position, f"yo_{name}": node.offset})
        else:
            vals.update({f"mh_{name}": node.mass, f"J_{name}": node.inertia, f"xp_{name}": node.position,
                         f"yo_{name}": node.offset})
    for n in tree.balancer_names:
        a = params.absorbers.get(n)
        if a is None:
            vals.update({f"m_{n}": 0.0, f"k_{n}": 0.0, f"c_{n}": 0.0, f"xik_{n}": 0.0, f"xid_{n}": 0.0, f"x_{n}": 1.0})
        else:
            vals.update({f"m_{n}": a.mass, f"k_{n}": a.stiffness, f"c_{n}": a.damping,
                         f"xik_{n}": a.xi_k, f"xid_{n}": a.xi_d, f"x_{n}": a.x})
    return np.array([vals[k] for k in names], dtype=float)


def _sparse_rows(A: np.ndarray):
    cnt = (A != 0).sum(axis=1).astype(np.int64)
    width = max(int(cnt.max()), 1)
    idx = np.zeros((A.shape[0], width), dtype=np.int64)
    coef = np.zeros((A.shape[0], width))
    for k in range(A.shape[0]):
        nz = np.nonzero(A[k])[0]
        idx[k, : len(nz)] = nz
        coef[k, : len(nz)] = A[k, nz]
    return idx, coef, cnt


# -- compiled kernels --------------------------------------------------------------------------
@numba.njit(cache=True)
def gather(idx, coef, cnt, q):
    """u = A q for a matrix A stored by sparse rows (as ``System.A_idx``, ``A_coef``, ``A_cnt``).

    Parameters
    ----------
    idx : ndarray of int64, shape (rows, width)
        Column of each nonzero of a row.
    coef : ndarray, shape (rows, width)
        Value of each nonzero.
    cnt : ndarray of int64, shape (rows,)
        Number of nonzeros of each row.
    q : ndarray, shape (n,)
        The vector multiplied.

    Returns
    -------
    ndarray, shape (rows,)
    """
    u = np.zeros(idx.shape[0])
    gather_into(idx, coef, cnt, q, u)
    return u


@numba.njit(cache=True, _nrt=False)  # no allocation: callable from the kernels compiled without reference counting
def gather_into(idx, coef, cnt, q, out):
    """:func:`gather` into ``out`` (rows,)."""
    for k in range(idx.shape[0]):
        s = 0.0
        for m in range(cnt[k]):
            s += coef[k, m] * q[idx[k, m]]
        out[k] = s


def _make_kernels(battery_eval, n_rollers):
    """Compile the global assembly and the free-vibration right-hand side around the generated element."""

    @numba.njit
    def assemble(q, qd, h, hd, hdd, p, idx, coef, cnt, M_lin, K_lin, D, M, F):
        nu = idx.shape[0]
        u = gather(idx, coef, cnt, q)
        ud = gather(idx, coef, cnt, qd)
        Mu = np.empty((nu, nu))
        fu = np.empty(nu)
        battery_eval(u, ud, h, hd, hdd, p, Mu, fu)
        n = q.shape[0]
        for i in range(n):
            s = 0.0
            for j in range(n):
                M[i, j] = M_lin[i, j]
                s += K_lin[i, j] * q[j]
            F[i] = -s - D[i] * qd[i]
        for a in range(nu):
            for ma in range(cnt[a]):
                ia = idx[a, ma]
                ca = coef[a, ma]
                F[ia] -= ca * fu[a]
                for b in range(nu):
                    mab = Mu[a, b]
                    if mab != 0.0:
                        for mb in range(cnt[b]):
                            M[ia, idx[b, mb]] += ca * coef[b, mb] * mab

    @numba.njit
    def free_rhs(y, n, p, idx, coef, cnt, M_lin, K_lin, D):
        z = np.zeros(n_rollers)
        M = np.empty((n, n))
        F = np.empty(n)
        assemble(y[:n], y[n:], z, z, z, p, idx, coef, cnt, M_lin, K_lin, D, M, F)
        out = np.empty(2 * n)
        out[:n] = y[n:]
        out[n:] = np.linalg.solve(M, F)
        return out

    return assemble, free_rhs


_KERNELS: dict[str, tuple] = {}


def _kernels(gen) -> tuple:
    k = _KERNELS.get(gen.__name__)
    if k is None:
        k = _KERNELS[gen.__name__] = _make_kernels(gen.battery_eval, gen.N_ROLLERS)
    return k


def _assemble(gen, *args) -> None:
    _kernels(gen)[0](*args)


def _free_rhs(gen, *args) -> np.ndarray:
    return _kernels(gen)[1](*args)
