"""Figures of linear results: mode shapes (paper Figs. 5-7) and frequency-response curves (Figs. 10-13).

Only drawing: every number comes from a :class:`~rollerbattery.linear.modal.ModalResult` or a
:class:`~rollerbattery.linear.frc.FRCResult` (their ``plot`` methods call these functions).
"""

from __future__ import annotations

import math

import numpy as np

from ..graphics import LINKS, pyplot, save

GROUP_COLORS = {"theta_A": "tab:red", "theta_B": "tab:orange", "theta_C": "m", "cable": "tab:blue",
                "beam": "tab:gray", "absorbers": "tab:green", "vehicle": "k"}
"""Colours of the coordinate groups, after the paper's Figs. 5-7."""

CONTROLLED_COLOR = "k"
"""Colour of the controlled system's FRCs (black, as in the paper's Figs. 10-13)."""
UNCONTROLLED_COLOR = "tab:red"
"""Colour of the uncontrolled system's FRCs (red, as in the paper's Figs. 10-13)."""

_YLABEL = {"acceleration": "|acceleration|", "velocity": "|velocity|", "displacement": "|displacement|"}


def plot_frc(result, points=None, reference=None, path=None, quantity: str = "acceleration", ncols: int | None = None):
    """Amplitude vs frequency, one panel per point, log y axis.

    Parameters
    ----------
    result : FRCResult
        Drawn in black (the controlled system in the paper's figures).
    points : sequence of str, optional
        Outputs to draw (default: all outputs of ``result``).
    reference : FRCResult, optional
        Drawn in red beside ``result`` (the uncontrolled system), for the points it has.
    path : str or Path, optional
        Where to save the figure (PNG/SVG by suffix).
    quantity : {"acceleration", "velocity", "displacement"}
    ncols : int, optional
        Panels per row (default: up to 5).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = pyplot()
    names = list(result.outputs if points is None else ([points] if isinstance(points, str) else points))
    amp = result.amplitude(quantity, points=names)
    ref_amp = {}
    if reference is not None:
        have = [p for p in names if p in reference.outputs]
        if have:
            ra = reference.amplitude(quantity, points=have)
            ref_amp = {p: ra[i] for i, p in enumerate(have)}
    nc = ncols or min(5, len(names))
    nr = math.ceil(len(names) / nc)
    fig, axes = plt.subplots(nr, nc, figsize=(3.0 * nc, 2.4 * nr), squeeze=False, sharex=True)
    for k, name in enumerate(names):
        ax = axes[k // nc][k % nc]
        if name in ref_amp:
            ax.semilogy(reference.freqs, ref_amp[name], color=UNCONTROLLED_COLOR, lw=1.0, label="uncontrolled")
        ax.semilogy(result.freqs, amp[k], color=CONTROLLED_COLOR, lw=1.0,
                    label="controlled" if reference is not None else None)
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
        if k % nc == 0:
            ax.set_ylabel(_YLABEL.get(quantity, quantity), fontsize=8)
        if k // nc == nr - 1:
            ax.set_xlabel("f", fontsize=8)
    for k in range(len(names), nr * nc):
        axes[k // nc][k % nc].set_visible(False)
    if reference is not None:
        axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    if path is not None:
        save(fig, path)
    return fig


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
    from ..model import beam as _beam

    plt = pyplot()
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
            for a, b in LINKS:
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
        save(fig, path)
    return fig


__all__ = ["CONTROLLED_COLOR", "GROUP_COLORS", "UNCONTROLLED_COLOR", "plot_frc", "plot_modes"]
