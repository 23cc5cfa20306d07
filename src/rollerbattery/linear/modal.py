"""Modal analysis of the linearized model: frequencies, damping ratios, modal masses, shapes.

Natural frequencies ``f`` are undamped, from K phi = (2 pi f)^2 M phi, in cycles per unit
nondimensional time (as the paper's f-bar). Damping ratios come from the eigenvalues lambda of the
damped first-order system y' = A y, y = [q, q'] (docs/model.md, item 14). Each undamped mode is paired
with the eigenvalue whose eigenvector it resembles most, not with the eigenvalue of the same rank in
|lambda|: the displacement part psi_j of eigenvector j is compared with the undamped shape phi_k by the
mass-weighted modal assurance criterion

    MAC_kj = |phi_k^T M psi_j|^2 / ((phi_k^T M phi_k) (psi_j^H M psi_j)),

the share of mode k in psi_j (each column of MAC over all n modes sums to one), and the pairs are the
one-to-one assignment of largest total MAC (Hungarian algorithm). A mode paired with a complex root
lambda has zeta = -Re(lambda)/|lambda|. A mode paired with a real root is overdamped: its second root is
the real root left unpaired that resembles the mode most, and zeta = -(r1 + r2)/(2 sqrt(r1 r2)) >= 1,
the damping ratio of the single-degree-of-freedom oscillator with the roots r1, r2. All real roots of
the damped system are listed in ``real_roots``.

Mode shapes are real, normalized so that the largest-magnitude generalized coordinate equals +1; the
modal mass is phi^T M phi and the modal stiffness phi^T K phi (= (2 pi f)^2 times the modal mass). The
paper's normalization of its modal masses is not known (docs/model.md item 14), so those two columns
are not comparable with the paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from ..model.system import DOF_GROUPS, LinearSystem, dof_group


@dataclass(frozen=True)
class ModalResult:
    """Result of :func:`modal_analysis`.

    Attributes
    ----------
    f : ndarray, shape (m,)
        Undamped natural frequencies, cycles per unit time.
    zeta : ndarray, shape (m,)
        Modal damping ratios (fractions); >= 1 for an overdamped mode, NaN for an overdamped mode
        left without a second real root.
    modal_mass, modal_stiffness : ndarray, shape (m,)
        phi^T M phi and phi^T K phi of the max-normalized shapes.
    shapes : ndarray, shape (n, m)
        Mode shapes (columns), in the DOFs ``dofs``.
    energy_shares : ndarray, shape (n, m)
        Share of each coordinate in each mode's kinetic energy, phi_i (M phi)_i / phi^T M phi.
    dofs : tuple of str
    linear : LinearSystem
        The linearization the modes belong to.
    roots : ndarray, shape (m, 2), complex
        The two eigenvalues of the damped first-order system paired with each mode (1/unit time): a
        complex-conjugate pair (Im > 0 first) or, for an overdamped mode, two real roots (the one the
        pairing chose first; NaN when no second real root was left).
    mac : ndarray, shape (m,)
        MAC between the undamped shape and the displacement part of the eigenvector of ``roots[:, 0]``
        (1: same shape; a low value means the damping mixes the undamped modes).
    overdamped : ndarray of bool, shape (m,)
        True for a mode paired with real roots.
    real_roots : ndarray, shape (r,)
        Every real eigenvalue of the damped system (all n modes, not only the m kept), ascending
        (1/unit time); empty when no mode is overdamped.
    """

    f: np.ndarray
    zeta: np.ndarray
    modal_mass: np.ndarray
    modal_stiffness: np.ndarray
    shapes: np.ndarray
    energy_shares: np.ndarray
    dofs: tuple[str, ...]
    linear: LinearSystem
    roots: np.ndarray
    mac: np.ndarray
    overdamped: np.ndarray
    real_roots: np.ndarray

    @property
    def n_modes(self) -> int:
        return len(self.f)

    def group_shares(self) -> dict[str, np.ndarray]:
        """Kinetic-energy share of each coordinate group (theta_A, theta_B, theta_C, cable, beam, absorbers).

        A battery's balancer rotations are grouped by its tree (:func:`~rollerbattery.model.system.dof_group`).
        """
        groups = np.array([dof_group(d, self.linear.tree) for d in self.dofs])
        return {g: self.energy_shares[groups == g].sum(axis=0) for g in DOF_GROUPS if np.any(groups == g)}

    def dominant(self) -> list[str]:
        """Name of the coordinate with the largest kinetic-energy share in each mode."""
        return [self.dofs[i] for i in np.argmax(np.abs(self.energy_shares), axis=0)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``{"modes": [...], "dofs": [...], "real_roots": [...]}``; ``zeta`` as a fraction.

        Each mode holds ``index``, ``f``, ``zeta``, ``overdamped``, ``mac``, ``roots`` (two
        ``{"re", "im"}``), ``modal_mass``, ``modal_stiffness``, ``dominant``, ``shares`` and ``shape``.
        """
        shares = self.group_shares()
        dom = self.dominant()
        modes = []
        for k in range(self.n_modes):
            modes.append({
                "index": k + 1,
                "f": float(self.f[k]),
                "zeta": float(self.zeta[k]),
                "overdamped": bool(self.overdamped[k]),
                "mac": float(self.mac[k]),
                "roots": [{"re": float(r.real), "im": float(r.imag)} for r in self.roots[k]],
                "modal_mass": float(self.modal_mass[k]),
                "modal_stiffness": float(self.modal_stiffness[k]),
                "dominant": dom[k],
                "shares": {g: float(v[k]) for g, v in shares.items()},
                "shape": {d: float(self.shapes[i, k]) for i, d in enumerate(self.dofs)},
            })
        return {"modes": modes, "dofs": list(self.dofs), "real_roots": [float(r) for r in self.real_roots]}

    def to_dataset(self):
        """xarray Dataset with coords ``mode``, ``dof``, ``group``, ``root`` (1, 2) and dimension ``real_root``.

        The complex ``roots`` are stored as ``root_re`` and ``root_im`` (netCDF has no complex type).
        """
        import xarray as xr

        shares = self.group_shares()
        mode = np.arange(1, self.n_modes + 1)
        return xr.Dataset(
            {
                "f": ("mode", self.f, {"units": "cycles per unit nondimensional time"}),
                "zeta": ("mode", self.zeta, {"units": "1"}),
                "overdamped": ("mode", np.asarray(self.overdamped, dtype=bool)),
                "mac": ("mode", self.mac, {"units": "1"}),
                "root_re": (("mode", "root"), self.roots.real, {"units": "1 per unit nondimensional time"}),
                "root_im": (("mode", "root"), self.roots.imag, {"units": "1 per unit nondimensional time"}),
                "real_roots": ("real_root", self.real_roots, {"units": "1 per unit nondimensional time"}),
                "modal_mass": ("mode", self.modal_mass),
                "modal_stiffness": ("mode", self.modal_stiffness),
                "shape": (("dof", "mode"), self.shapes),
                "energy_share": (("dof", "mode"), self.energy_shares),
                "group_share": (("group", "mode"), np.array([shares[g] for g in shares])),
                "dominant": ("mode", np.array(self.dominant(), dtype=object).astype(str)),
            },
            coords={"mode": mode, "dof": list(self.dofs), "group": list(shares), "root": [1, 2]},
            attrs={"normalization": "largest generalized coordinate = +1",
                   "pairing": "undamped mode to damped eigenvalue by largest total MAC (docs/model.md item 14)"},
        )

    def to_netcdf(self, path) -> None:
        """Write :meth:`to_dataset` to a netCDF file.

        Parameters
        ----------
        path : str or Path
            The netCDF file written.
        """
        self.to_dataset().to_netcdf(path)

    def plot(self, modes=(1, 2, 8), system=None, path=None):
        """Deformed battery, cable and beam with the coordinate-share bars (paper Figs. 5-7).

        Parameters
        ----------
        modes : sequence of int
            1-based mode numbers.
        system : System
            The model the modes belong to (reference positions and cable mesh).
        path : str or Path, optional
            Where to save the figure (PNG/SVG by suffix).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .plotting import plot_modes

        return plot_modes(self, modes=modes, system=system, path=path)


def mac_matrix(M: np.ndarray, phi: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Mass-weighted modal assurance criterion between real shapes and complex vectors.

    Parameters
    ----------
    M : ndarray, shape (n, n)
        Mass matrix (symmetric positive definite).
    phi : ndarray, shape (n, m)
        Undamped mode shapes (columns, any normalization).
    psi : ndarray, shape (n, p)
        Displacement parts of eigenvectors of the damped first-order system (columns, complex).

    Returns
    -------
    ndarray, shape (m, p)
        |phi_k^T M psi_j|^2 / ((phi_k^T M phi_k)(psi_j^H M psi_j)), in [0, 1]; when ``phi`` holds all n
        modes, each column sums to one.
    """
    cross = phi.T @ M @ psi
    norm_phi = np.einsum("ik,ij,jk->k", phi, M, phi)
    norm_psi = np.einsum("ik,ij,jk->k", psi.conj(), M, psi).real
    return np.abs(cross) ** 2 / (norm_phi[:, None] * norm_psi[None, :])


def pair_damped_roots(M: np.ndarray, C: np.ndarray, K: np.ndarray, phi: np.ndarray):
    """Pair each undamped mode with eigenvalues of the damped first-order system by eigenvector.

    Parameters
    ----------
    M, C, K : ndarray, shape (n, n)
        Mass, damping and stiffness matrices.
    phi : ndarray, shape (n, n)
        All n undamped mode shapes (columns).

    Returns
    -------
    roots : ndarray, shape (n, 2), complex
        Per mode: the root of Im > 0 and its conjugate, or two real roots (second NaN if none was left).
    zeta : ndarray, shape (n,)
        -Re(lambda)/|lambda| for a complex pair, -(r1 + r2)/(2 sqrt(r1 r2)) for two real roots.
    mac : ndarray, shape (n,)
        MAC of each mode with the eigenvector of ``roots[:, 0]``.
    overdamped : ndarray of bool, shape (n,)
        Modes paired with real roots.
    real_roots : ndarray, shape (r,)
        All real eigenvalues, ascending.
    """
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam, V = sla.eig(A)
    # LAPACK returns a real root with an imaginary part of exactly zero; a complex pair appears twice
    real = lam.imag == 0.0
    cand = np.nonzero(real | (lam.imag > 0.0))[0]
    mac_all = mac_matrix(M, phi, V[:n, cand])
    # n modes, at least n candidates (p complex pairs and r real roots with 2p + r = 2n): every mode gets one
    _, cols = linear_sum_assignment(mac_all, maximize=True)
    assigned = cand[cols]
    mac = mac_all[np.arange(n), cols]

    roots = np.full((n, 2), np.nan + 1j * np.nan)
    roots[:, 0] = lam[assigned]
    overdamped = real[assigned]
    roots[~overdamped, 1] = np.conj(lam[assigned[~overdamped]])
    od = np.nonzero(overdamped)[0]
    spare = np.setdiff1d(np.nonzero(real)[0], assigned[od])
    if len(od) and len(spare):
        r2, c2 = linear_sum_assignment(mac_matrix(M, phi[:, od], V[:n, spare]), maximize=True)
        roots[od[r2], 1] = lam[spare[c2]]

    zeta = np.full(n, np.nan)
    lc = roots[~overdamped, 0]
    zeta[~overdamped] = -lc.real / np.abs(lc)
    r1, r2 = roots[od, 0].real, roots[od, 1].real
    with np.errstate(invalid="ignore"):
        zeta[od] = -(r1 + r2) / (2.0 * np.sqrt(r1 * r2))
    return roots, zeta, mac, overdamped, np.sort(lam[real].real)


def modal_analysis(linear: LinearSystem, n_modes: int | None = None) -> ModalResult:
    """Modes of a :class:`~rollerbattery.model.system.LinearSystem`.

    Parameters
    ----------
    linear : LinearSystem
        M, C, K of the linearized model.
    n_modes : int, optional
        Number of lowest modes to keep (default: all).

    Returns
    -------
    ModalResult
    """
    M, C, K = linear.M, linear.C, linear.K
    n = M.shape[0]
    w2, phi = sla.eigh(K, M)
    order = np.argsort(w2)
    w2, phi = w2[order], phi[:, order]
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)

    roots, zeta, mac, overdamped, real_roots = pair_damped_roots(M, C, K, phi)

    # normalize: largest-magnitude coordinate = +1
    big = phi[np.argmax(np.abs(phi), axis=0), np.arange(n)]
    phi = phi / big
    mm = np.einsum("im,ij,jm->m", phi, M, phi)
    km = np.einsum("im,ij,jm->m", phi, K, phi)
    shares = phi * (M @ phi) / mm

    k = n if n_modes is None else min(int(n_modes), n)
    return ModalResult(f=f[:k], zeta=zeta[:k], modal_mass=mm[:k], modal_stiffness=km[:k], shapes=phi[:, :k],
                       energy_shares=shares[:, :k], dofs=linear.dofs, linear=linear, roots=roots[:k],
                       mac=mac[:k], overdamped=overdamped[:k], real_roots=real_roots)
