"""Shared helpers of the plotting modules: pyplot with a file backend, saving, the battery's drawn links.

The plotting modules (:mod:`rollerbattery.linear.plotting`, :mod:`rollerbattery.transit.plotting`,
:mod:`rollerbattery.study.plotting` and the report's figures) only draw: every number comes from a result
object. They get ``matplotlib.pyplot`` from :func:`pyplot`, so that a figure written to a file needs no
display, and close what they saved with :func:`save`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

LINKS: tuple[tuple[str, str], ...] = (
    ("C", "B1"), ("C", "B2"), ("B1", "A1"), ("B1", "A2"), ("B2", "A3"), ("B2", "A4"),
    ("A1", "P1"), ("A1", "P2"), ("A2", "P3"), ("A2", "P4"), ("A3", "P5"), ("A3", "P6"),
    ("A4", "P7"), ("A4", "P8"))
"""The segments that draw the battery: hinge C to the stage-1 balancers B_k, B_k to the stage-2
balancers A_j, A_j to the sheave centres P_i (point names of :data:`rollerbattery.model.system.POINTS`)."""


def pyplot(agg: bool = True) -> Any:
    """``matplotlib.pyplot``, with the non-interactive Agg backend selected first when ``agg``.

    Parameters
    ----------
    agg : bool
        Select the Agg backend (figures written to files, no display needed) unless another backend
        can no longer be replaced; ``False`` leaves matplotlib's choice (e.g. an interactive session).

    Returns
    -------
    module
        ``matplotlib.pyplot``.
    """
    import matplotlib

    if agg:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def save(fig: Any, path: str | Path, dpi: int = 110) -> None:
    """Write ``fig`` to ``path`` (PNG/SVG by suffix) and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        The file.
    dpi : int
        Resolution.
    """
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=dpi)
    plt.close(fig)


__all__ = ["LINKS", "pyplot", "save"]
