"""The reference paper's result figures and the points or absorbers each one shows.

One table, :data:`FIGURES`, read from the paper's captions (its Figs. 3-7 and 10-21; Figs. 1, 2, 8 and
9 are sketches). Everything that draws or cites a paper figure takes its points from here: the ``frc``
command and the FRC stage of the report (Figs. 10-13), the transit stages of the report and
:mod:`rollerbattery.design.compare` (Figs. 16-21), the report's list of paper items.

``items`` lists the panels top to bottom, as the caption does, e.g. Fig. 19 "Force-displacement cycles
for nonlinearly visco-elastic VAs at A_1 (top) and A_2 (bottom)": ``("A1", "A2")``.
"""

from __future__ import annotations

from dataclasses import dataclass

FIGURE_KINDS: tuple[str, ...] = ("absorber_law", "mode", "frc", "de_history", "transit_acceleration",
                                 "absorber_cycles")
"""``absorber_law``: force-stroke loops of Eqs. 6-7 under a sinusoid (Figs. 3-4); ``mode``: a mode
shape (Figs. 5-7); ``frc``: acceleration FRCs (Figs. 10-13); ``de_history``: DE convergence (Figs. 14-15);
``transit_acceleration``: |a|(t) during the transit (Figs. 16-18); ``absorber_cycles``: absorber
force-stroke cycles during the transit (Figs. 19-21)."""


@dataclass(frozen=True)
class PaperFigure:
    """One figure of the paper.

    Attributes
    ----------
    number : int
        Figure number.
    kind : str
        One of :data:`FIGURE_KINDS`.
    items : tuple of str
        Points (P1..P8, A1..A4, B1, B2, C) or absorbers (A1..C) of the panels, top to bottom;
        empty when the figure shows no named point.
    caption : str
        The paper's caption, shortened.
    load : str or None
        ``skew`` or ``nonsym`` for the FRC figures (the roller-force distribution), else None.
    mode : int or None
        The mode number of a mode-shape figure, else None.
    note : str
        What the paper's text says about the figure (e.g. the frequency of a mode), or "".
    """

    number: int
    kind: str
    items: tuple[str, ...]
    caption: str
    load: str | None = None
    mode: int | None = None
    note: str = ""

    @property
    def label(self) -> str:
        """``"Fig. 19"``: the figure as cited in tables, figure captions and the report."""
        return f"Fig. {self.number}"

    @property
    def slug(self) -> str:
        """``"fig19"``: the figure in file names."""
        return f"fig{self.number}"


_ALL: tuple[PaperFigure, ...] = (
    PaperFigure(3, "absorber_law", (), "Nonlinearly visco-elastic force-displacement cycles, softening case"),
    PaperFigure(4, "absorber_law", (), "Nonlinearly visco-elastic force-displacement cycles, hardening case"),
    PaperFigure(5, "mode", (), "Lowest mode shape of the cable-tower-roller battery system", mode=1,
                note="lowest mode, skew-symmetric (paper: f = 0.059)"),
    PaperFigure(6, "mode", (), "Second mode shape of the cable-tower-roller battery system", mode=2,
                note="second mode, symmetric (paper: f = 0.092)"),
    PaperFigure(7, "mode", (), "Eighth mode shape of the cable-tower-roller battery system", mode=8,
                note="eighth mode, dominated by the hoisting beam (paper: f = 0.279)"),
    PaperFigure(10, "frc", ("P8", "A4"), "Controlled vs uncontrolled FRCs at P8 (top) and A4 (bottom), "
                "skew-symmetric load", load="skew"),
    PaperFigure(11, "frc", ("B2", "C"), "Controlled vs uncontrolled FRCs at B2 (top) and C (bottom), "
                "skew-symmetric load", load="skew"),
    PaperFigure(12, "frc", ("P4", "A2"), "Controlled vs uncontrolled FRCs at P4 (top) and A2 (bottom), "
                "nonsymmetric load", load="nonsym"),
    PaperFigure(13, "frc", ("B1", "C"), "Controlled vs uncontrolled FRCs at B1 (top) and C (bottom), "
                "nonsymmetric load", load="nonsym"),
    PaperFigure(14, "de_history", (), "Normalized objective (Lambda, Eq. 8) vs DE iterations, skew-symmetric (top) "
                "and nonsymmetric (bottom) load"),
    PaperFigure(15, "de_history", (), "Normalized objective (Gamma, Eq. 9) vs DE iterations, nonlinear absorbers"),
    PaperFigure(16, "transit_acceleration", ("P1", "P3"), "Acceleration vs time at P1 (top) and P3 (bottom), "
                "v_T = 0.025, uncontrolled vs nonlinear absorbers"),
    PaperFigure(17, "transit_acceleration", ("A2", "A3"), "Acceleration vs time at A2 (top) and A3 (bottom), "
                "v_T = 0.025, uncontrolled vs nonlinear absorbers"),
    PaperFigure(18, "transit_acceleration", ("B1", "C"), "Acceleration vs time at B1 (top) and C (bottom), "
                "v_T = 0.025, uncontrolled vs nonlinear absorbers"),
    PaperFigure(19, "absorber_cycles", ("A1", "A2"), "Force-displacement cycles of the nonlinear absorbers at A1 "
                "(top) and A2 (bottom), v_T = 0.025"),
    PaperFigure(20, "absorber_cycles", ("A3", "A4"), "Force-displacement cycles of the nonlinear absorbers at A3 "
                "(top) and A4 (bottom), v_T = 0.025"),
    PaperFigure(21, "absorber_cycles", ("B1", "B2", "C"), "Force-displacement cycles of the nonlinear absorbers at "
                "B1 (top), B2 (middle) and C (bottom), v_T = 0.025"),
)

FIGURES: dict[int, PaperFigure] = {f.number: f for f in _ALL}
"""The paper's result figures by number (Figs. 3-7, 10-21), from its captions."""


def figure(number: int) -> PaperFigure:
    """The paper's figure ``number``.

    Parameters
    ----------
    number : int
        Figure number (3-7 or 10-21).

    Returns
    -------
    PaperFigure

    Raises
    ------
    KeyError
        For a figure that is not in :data:`FIGURES` (a sketch or a number the paper does not have).
    """
    try:
        return FIGURES[number]
    except KeyError:
        raise KeyError(f"no result figure {number} in the paper; known: {', '.join(map(str, FIGURES))}") from None


def figures_of_kind(kind: str, load: str | None = None) -> tuple[PaperFigure, ...]:
    """The figures of one kind, in order, optionally only those of one load case.

    Parameters
    ----------
    kind : str
        One of :data:`FIGURE_KINDS`.
    load : {"skew", "nonsym"}, optional
        Only the figures of this load case (FRC figures).

    Returns
    -------
    tuple of PaperFigure
    """
    if kind not in FIGURE_KINDS:
        raise ValueError(f"unknown figure kind {kind!r}; allowed: {', '.join(FIGURE_KINDS)}")
    return tuple(f for f in _ALL if f.kind == kind and (load is None or f.load == load))


def frc_figures(load: str) -> tuple[PaperFigure, ...]:
    """The FRC figures of a load case: Figs. 10-11 (``skew``) or Figs. 12-13 (``nonsym``).

    Parameters
    ----------
    load : {"skew", "nonsym"}
        The roller-force distribution.

    Returns
    -------
    tuple of PaperFigure
    """
    out = figures_of_kind("frc", load)
    if not out:
        raise ValueError(f"unknown load {load!r}; allowed: skew, nonsym")
    return out


def figure_labels() -> tuple[str, ...]:
    """``("Fig. 3", ..., "Fig. 21")``: the labels of all result figures, in order."""
    return tuple(f.label for f in _ALL)


__all__ = ["FIGURES", "FIGURE_KINDS", "PaperFigure", "figure", "figure_labels", "figures_of_kind", "frc_figures"]
