"""Modal analysis of the linearized model: frequencies, damping ratios, modal masses, shapes.

Natural frequencies ``f`` are undamped, from K phi = (2 pi f)^2 M phi, in cycles per unit
nondimensional time (as the paper's f-bar). Damping ratios come from the complex eigenvalues
lambda of the damped state-space system, zeta = -Re(lambda)/|lambda|, paired with the undamped
modes by order of |lambda|. Mode shapes are real, normalized so that the largest-magnitude
generalized coordinate equals +1; the modal mass is phi^T M phi and the modal stiffness
phi^T K phi (= (2 pi f)^2 times the modal mass). The paper's normalization of its modal masses is
not known (MODEL_NOTES section 4.1), so those two columns are not comparable with the paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..model.system import DOF_GROUPS, LinearSystem, dof_group


@dataclass(frozen=True)
class ModalResult:
    """Result of :func:`modal_analysis`.

    Attributes
    ----------
    f : ndarray, shape (m,)
        Undamped natural frequencies, cycles per unit time.
    zeta : ndarray, shape (m,)
        Modal damping ratios (fractions).
    modal_mass, modal_stiffness : ndarray, shape (m,)
        phi^T M phi and phi^T K phi of the max-normalized shapes.
    shapes : ndarray, shape (n, m)
        Mode shapes (columns), in the DOFs ``dofs``.
    energy_shares : ndarray, shape (n, m)
        Share of each coordinate in each mode's kinetic energy, phi_i (M phi)_i / phi^T M phi.
    dofs : tuple of str
    linear : LinearSystem
        The linearization the modes belong to.
    """

    f: np.ndarray
    zeta: np.ndarray
    modal_mass: np.ndarray
    modal_stiffness: np.ndarray
    shapes: np.ndarray
    energy_shares: np.ndarray
    dofs: tuple[str, ...]
    linear: LinearSystem

    @property
    def n_modes(self) -> int:
        return len(self.f)

    def group_shares(self) -> dict[str, np.ndarray]:
        """Kinetic-energy share of each coordinate group (theta_A, theta_B, theta_C, cable, beam, absorbers)."""
        groups = np.array([dof_group(d) for d in self.dofs])
        return {g: self.energy_shares[groups == g].sum(axis=0) for g in DOF_GROUPS if np.any(groups == g)}

    def dominant(self) -> list[str]:
        """Name of the coordinate with the largest kinetic-energy share in each mode."""
        return [self.dofs[i] for i in np.argmax(np.abs(self.energy_shares), axis=0)]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: ``{"modes": [...], "dofs": [...]}``; ``zeta`` as a fraction."""
        shares = self.group_shares()
        dom = self.dominant()
        modes = []
        for k in range(self.n_modes):
            modes.append({
                "index": k + 1,
                "f": float(self.f[k]),
                "zeta": float(self.zeta[k]),
                "modal_mass": float(self.modal_mass[k]),
                "modal_stiffness": float(self.modal_stiffness[k]),
                "dominant": dom[k],
                "shares": {g: float(v[k]) for g, v in shares.items()},
                "shape": {d: float(self.shapes[i, k]) for i, d in enumerate(self.dofs)},
            })
        return {"modes": modes, "dofs": list(self.dofs)}

    def to_dataset(self):
        """xarray Dataset with coords ``mode``, ``dof`` and ``group``."""
        import xarray as xr

        shares = self.group_shares()
        mode = np.arange(1, self.n_modes + 1)
        return xr.Dataset(
            {
                "f": ("mode", self.f, {"units": "cycles per unit nondimensional time"}),
                "zeta": ("mode", self.zeta, {"units": "1"}),
                "modal_mass": ("mode", self.modal_mass),
                "modal_stiffness": ("mode", self.modal_stiffness),
                "shape": (("dof", "mode"), self.shapes),
                "energy_share": (("dof", "mode"), self.energy_shares),
                "group_share": (("group", "mode"), np.array([shares[g] for g in shares])),
                "dominant": ("mode", np.array(self.dominant(), dtype=object).astype(str)),
            },
            coords={"mode": mode, "dof": list(self.dofs), "group": list(shares)},
            attrs={"normalization": "largest generalized coordinate = +1"},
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
        from ..plotting import plot_modes

        return plot_modes(self, modes=modes, system=system, path=path)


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

    # damped complex eigenvalues of the first-order system
    Minv = np.linalg.inv(M)
    Asys = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam = np.linalg.eigvals(Asys)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    zeta = np.full(n, np.nan)
    m = min(len(lam), n)
    zeta[:m] = -lam[:m].real / np.abs(lam[:m])

    # normalize: largest-magnitude coordinate = +1
    big = phi[np.argmax(np.abs(phi), axis=0), np.arange(n)]
    phi = phi / big
    mm = np.einsum("im,ij,jm->m", phi, M, phi)
    km = np.einsum("im,ij,jm->m", phi, K, phi)
    shares = phi * (M @ phi) / mm

    k = n if n_modes is None else min(int(n_modes), n)
    return ModalResult(f=f[:k], zeta=zeta[:k], modal_mass=mm[:k], modal_stiffness=km[:k], shapes=phi[:, :k],
                       energy_shares=shares[:, :k], dofs=linear.dofs, linear=linear)
