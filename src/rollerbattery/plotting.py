"""Thin plotting layer: draws results, computes no dynamics."""

from __future__ import annotations

import numpy as np

GROUP_COLORS = {"theta_A": "tab:red", "theta_B": "tab:orange", "theta_C": "m", "cable": "tab:blue",
                "beam": "tab:gray", "absorbers": "tab:green", "vehicle": "k"}
"""Colours of the coordinate groups, after the paper's Figs. 5-7."""

_LINKS = [("C", "B1"), ("C", "B2"), ("B1", "A1"), ("B1", "A2"), ("B2", "A3"), ("B2", "A4"),
          ("A1", "P1"), ("A1", "P2"), ("A2", "P3"), ("A2", "P4"), ("A3", "P5"), ("A3", "P6"),
          ("A4", "P7"), ("A4", "P8")]


def _figure():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_modes(result, modes=(1, 2, 8), system=None, path=None, scale: float | None = None):
    """Deformed configuration and coordinate-share bars of selected modes (paper Figs. 5-7).

    Parameters
    ----------
    result : ModalResult
    modes : sequence of int
        1-based mode numbers.
    system : System
        The model the modes belong to (gives reference positions and the cable mesh).
    path : str or Path, optional
        Where to save the figure (PNG/SVG by suffix).
    scale : float, optional
        Magnification of the displacements (default: largest point displacement = 0.15).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .model import beam as _beam

    plt = _figure()
    lin = result.linear
    modes = [m for m in modes if 1 <= m <= result.n_modes]
    fig, axes = plt.subplots(len(modes), 2, figsize=(11, 3.2 * len(modes)), squeeze=False,
                             gridspec_kw={"width_ratios": [3, 1]})
    z = np.zeros(len(lin.dofs))
    ref = system.point_kinematics(z, z, z) if system is not None else None
    groups = result.group_shares()
    for row, m in zip(axes, modes):
        ax, axb = row
        phi = result.shapes[:, m - 1]
        disp = {n: J @ phi for n, J in lin.point_jacobians.items()}
        big = max(np.linalg.norm(d) for d in disp.values()) or 1.0
        s = scale if scale is not None else 0.15 / big
        if ref is not None:
            for a, b in _LINKS:
                p0 = np.array([ref[a][0], ref[b][0]])
                ax.plot(p0[:, 0], p0[:, 1], color="0.8", lw=1)
                p1 = p0 + s * np.array([disp[a], disp[b]])
                ax.plot(p1[:, 0], p1[:, 1], color="k", lw=1.5)
            x = system.nodes
            w = np.zeros(len(x))
            for i in range(1, len(x) - 1):
                w[i] = phi[lin.dofs.index(f"X_{i + 1}")]
            y0 = ref["P1"][0][1]
            ax.plot(x, np.full_like(x, y0), color="0.8", lw=1)
            ax.plot(x, y0 + s * w, color=GROUP_COLORS["cable"], lw=1.5, marker=".", label="cable")
            # beam above the battery: its deflection v(x) = sum psi_l(x) eta_l, tip at C
            xb = np.linspace(0, 1, 60)
            eta = [phi[lin.dofs.index(d)] for d in lin.dofs if d.startswith("eta_")]
            v = sum(_beam.mode_shape(l + 1, xb) * e for l, e in enumerate(eta))
            ax.plot(xb - 1, 0.25 + 0 * xb, color="0.8", lw=1)
            ax.plot(xb - 1, 0.25 + s * v, color=GROUP_COLORS["beam"], lw=2, label="beam (tip at C)")
        ax.set_title(f"mode {m}: f = {result.f[m - 1]:.4f}, zeta = {100 * result.zeta[m - 1]:.2f} %  "
                     f"(displacements x{s:.3g})", fontsize=9)
        ax.set_xlabel("e1 (battery frame)")
        names = list(groups)
        vals = [groups[g][m - 1] for g in names]
        axb.bar(range(len(names)), vals, color=[GROUP_COLORS.get(g, "k") for g in names])
        axb.set_xticks(range(len(names)), names, rotation=45, fontsize=8)
        axb.set_ylim(min(0, min(vals)) - 0.02, 1.0)
        axb.set_title("kinetic-energy share", fontsize=9)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
