"""Drawing of frequency-response curves (paper Figs. 10-13): draws results, computes no dynamics."""

from __future__ import annotations

import math

from .plotting import _figure

CONTROLLED_COLOR = "k"
UNCONTROLLED_COLOR = "tab:red"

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
    plt = _figure()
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
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig


__all__ = ["plot_frc", "CONTROLLED_COLOR", "UNCONTROLLED_COLOR"]
