"""The report's comparison table: rows of paper value and ours, tables, figures, a stage's result.

A :class:`Row` compares one number of ours with the paper's and judges it against a tolerance; a
:class:`Table` holds rows, a :class:`Figure` a figure file, and a :class:`StageResult` everything a
stage of the reproduction produced. :func:`fmt` is the one number format of the report's cells (HTML
and ``summary.md``); :func:`fmt_diff` and :func:`fmt_tol` show a row's difference and tolerance.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

TOL_KINDS = ("rel", "abs", "max_rel")
"""How a :class:`Row`'s tolerance applies: ``rel``: |ours/paper - 1| <= tol; ``abs``: |ours - paper| <= tol
(in the row's units, e.g. percentage points); ``max_rel``: ours/paper - 1 <= tol (one-sided: ours may be
smaller than the paper's value by any amount)."""


def _num(v: Any) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass
class Row:
    """One number of ours beside the paper's.

    Parameters
    ----------
    quantity : str
        What the number is (e.g. ``"mode 1: f"``).
    paper : float or None
        The paper's value (``None`` when the paper prints none).
    ours : float or None
        Our value (``None`` when we have none).
    tolerance : float or None
        Acceptance tolerance, or ``None`` (the difference is shown, not judged). Give one only when the
        comparison has an acceptance criterion, and state it and its reason in the table's note.
    tol_kind : {"rel", "abs", "max_rel"}
        How ``tolerance`` applies (see :data:`TOL_KINDS`).
    unit : str
        Unit of ``paper`` and ``ours`` (and of an absolute difference), e.g. ``"%"``.
    extra : dict
        Further cells, keyed by the table's ``extra_columns``.
    """

    quantity: str
    paper: float | None
    ours: float | None
    tolerance: float | None = None
    tol_kind: str = "rel"
    unit: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.tol_kind not in TOL_KINDS:
            raise ValueError(f"tol_kind {self.tol_kind!r}: allowed {', '.join(TOL_KINDS)}")
        self.paper = _num(self.paper)
        self.ours = _num(self.ours)

    @property
    def abs_diff(self) -> float | None:
        """ours - paper (``None`` when either is missing)."""
        if self.paper is None or self.ours is None:
            return None
        return self.ours - self.paper

    @property
    def rel_diff(self) -> float | None:
        """ours / paper - 1 (``None`` when either is missing or paper is 0)."""
        if self.paper is None or self.ours is None or self.paper == 0:
            return None
        return self.ours / self.paper - 1.0

    @property
    def within(self) -> bool | None:
        """Whether the difference is within the tolerance (``None``: no tolerance or no comparison)."""
        if self.tolerance is None:
            return None
        d = self.abs_diff if self.tol_kind == "abs" else self.rel_diff
        if d is None:
            return None
        if self.tol_kind == "max_rel":
            return d <= self.tolerance
        return abs(d) <= self.tolerance

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: quantity, paper, ours, rel_diff, abs_diff, tolerance, tol_kind, within, unit, extra."""
        return {"quantity": self.quantity, "paper": self.paper, "ours": self.ours, "rel_diff": self.rel_diff,
                "abs_diff": self.abs_diff, "tolerance": self.tolerance, "tol_kind": self.tol_kind,
                "within": self.within, "unit": self.unit, "extra": dict(self.extra)}


@dataclass
class Table:
    """A comparison table of a stage.

    Parameters
    ----------
    title : str
        Heading shown in the report.
    rows : list of Row
        The compared numbers.
    paper_ref : str or None
        The paper's table this corresponds to (e.g. ``"Table 1"``), or ``None``.
    note : str
        A sentence under the table (what is compared, where the paper column comes from).
    extra_columns : tuple of str
        Names of extra cells of the rows (:attr:`Row.extra`), shown after the standard columns.
    """

    title: str
    rows: list[Row]
    paper_ref: str | None = None
    note: str = ""
    extra_columns: tuple[str, ...] = ()

    @property
    def n_beyond(self) -> int:
        """Number of rows beyond their tolerance."""
        return sum(r.within is False for r in self.rows)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of the table and its rows."""
        return {"title": self.title, "paper_ref": self.paper_ref, "note": self.note,
                "extra_columns": list(self.extra_columns), "n_beyond_tolerance": self.n_beyond,
                "rows": [r.to_dict() for r in self.rows]}


@dataclass
class Figure:
    """A figure file of a stage.

    Parameters
    ----------
    path : str
        Path relative to the output directory (e.g. ``"figures/fig5_mode1.png"``).
    caption : str
        Caption; it names the paper figure (e.g. ``"Paper Fig. 5: ..."``).
    paper_ref : str or None
        The paper's figure (e.g. ``"Fig. 5"``).
    """

    path: str
    caption: str
    paper_ref: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return asdict(self)


STATUSES = ("ok", "failed", "skipped", "pending")
"""``ok``: ran; ``failed``: raised (traceback in ``message``); ``skipped``: a required stage did not
run; ``pending``: the stage's physics is not implemented yet."""


@dataclass
class StageResult:
    """What a stage produced.

    A stage function fills ``tables``, ``figures``, ``netcdf``, ``files``, ``data`` and ``notes``; the
    runner fills ``name``, ``title``, ``covers``, ``status``, ``message`` and ``wall_s``.

    Parameters
    ----------
    tables : list of Table
        Comparison tables.
    figures : list of Figure
        Figure files.
    netcdf : list of str
        netCDF files written, relative to the output directory.
    files : list of str
        Other files written (e.g. designs as TOML), relative to the output directory.
    data : dict
        JSON-ready numbers (written to ``results.json``; read by dependent stages).
    notes : list of str
        Sentences shown at the top of the stage's section (budgets, caveats).
    name : str
        Stage name (from :class:`Stage`).
    title : str
        Stage title.
    covers : tuple of str
        Paper items the stage covers.
    status : {"ok", "failed", "skipped", "pending"}
        See :data:`STATUSES`.
    message : str
        Why the stage is pending or skipped, or the traceback of a failure.
    wall_s : float
        Wall-clock time of the stage, s.
    """

    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    netcdf: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    data: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    name: str = ""
    title: str = ""
    covers: tuple[str, ...] = ()
    status: str = "ok"
    message: str = ""
    wall_s: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of everything the stage produced."""
        return {"name": self.name, "title": self.title, "covers": list(self.covers), "status": self.status,
                "message": self.message, "wall_s": self.wall_s, "notes": list(self.notes),
                "tables": [t.to_dict() for t in self.tables], "figures": [f.to_dict() for f in self.figures],
                "netcdf": list(self.netcdf), "files": list(self.files), "data": self.data}


# -- cell formats ----------------------------------------------------------------------------------
def fmt(v: float | None, digits: int = 4) -> str:
    """A number as the report shows it: ``digits`` significant digits, or an em dash for ``None``.

    The one format of the numbers in the report's tables (paper and ours columns, and numeric extra
    cells), in ``index.html`` and ``summary.md`` alike.

    Parameters
    ----------
    v : float or None
        The number.
    digits : int
        Significant digits.

    Returns
    -------
    str
    """
    if v is None:
        return "\u2014"
    return f"{v:.{digits}g}"


def fmt_diff(r: Row) -> str:
    """The row's difference as shown: absolute (with unit) for ``tol_kind="abs"``, else relative in %.

    Parameters
    ----------
    r : Row
        The row.

    Returns
    -------
    str
    """
    if r.tol_kind == "abs":
        return "\u2014" if r.abs_diff is None else f"{r.abs_diff:+.2g} {_diff_unit(r.unit)}".strip()
    return "\u2014" if r.rel_diff is None else f"{100 * r.rel_diff:+.2f} %"


def _diff_unit(unit: str) -> str:
    """Unit of a difference of values in ``unit`` (percentage points for percentages)."""
    return "pp" if unit == "%" else unit


def fmt_tol(r: Row) -> str:
    """The row's tolerance as shown (``"\u2014"`` when none).

    Parameters
    ----------
    r : Row
        The row.

    Returns
    -------
    str
    """
    if r.tolerance is None:
        return "\u2014"
    if r.tol_kind == "abs":
        return f"\u00b1{r.tolerance:g} {_diff_unit(r.unit)}".strip()
    if r.tol_kind == "max_rel":
        return f"\u2264 {100 * r.tolerance:g} %"
    return f"\u00b1{100 * r.tolerance:g} %"


__all__ = ["STATUSES", "TOL_KINDS", "Figure", "Row", "StageResult", "Table", "fmt", "fmt_diff", "fmt_tol"]
