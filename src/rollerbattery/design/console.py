"""Text output of the ``frc`` and ``design-linear`` commands (rich tables); computes nothing new."""

from __future__ import annotations

import math
from typing import Any

from ..figures import frc_figures
from ..reference import MODAL_TABLES, modal_table

FIGURE_POINTS: dict[str, dict[str, tuple[str, ...]]] = {
    load: {f.slug: f.items for f in frc_figures(load)} for load in ("skew", "nonsym")}
"""The points of the paper's Figs. 10-13 for each load case ({load: {"fig10": ("P8", "A4"), ...}}),
a view of :data:`rollerbattery.figures.FIGURES`."""


def _console(file=None):
    from rich.console import Console

    return Console(width=130, file=file, markup=False, highlight=False)


def _fmt(v: float | None, spec: str = ".6g") -> str:
    if v is None or math.isnan(v):
        return "n/a"
    return format(v, spec) if math.isfinite(v) else "inf"


def print_frc_summary(summary: dict[str, Any], file=None) -> None:
    """Peaks per point, controlled vs uncontrolled, and the three objectives.

    Parameters
    ----------
    summary : dict
        The ``frc --json`` document.
    file : file-like, optional
        Where to print (default stdout).
    """
    from rich.table import Table

    band = summary.get("band")
    on = f" on [{band[0]:g}, {band[1]:g}]" if band else ""
    tab = Table(title=f"FRC peaks, load {summary['load']}, absorbers {summary['absorbers']} "
                      f"(acceleration amplitude; {summary['n_freqs']} frequencies{on})")
    for c in ("point", "f peak", "peak", "f peak unc.", "peak unc.", "ratio"):
        tab.add_column(c, justify="right")
    for p, pk in summary["peaks"].items():
        pu = summary["peaks_uncontrolled"][p]
        tab.add_row(p, f"{pk['f']:.4f}", f"{pk['amplitude']:.4g}", f"{pu['f']:.4f}", f"{pu['amplitude']:.4g}",
                    f"{pk['amplitude'] / pu['amplitude']:.3f}")
    con = _console(file)
    con.print(tab)
    for k in ("area", "peak", "h2"):
        o, u = summary["objective"][k], summary["objective_uncontrolled"][k]
        con.print(f"{k:>5}: controlled {o:.6g}, uncontrolled {u:.6g} (ratio {o / u:.4f})"
                  + ("  [area = Lambda of Eq. 8]" if k == "area" else ""))


def print_design(design, paper_tuning: dict | None = None, modes=None, file=None) -> None:
    """Tunings (beside the paper's Table 3 for the battery), objectives and the controlled modal table.

    Parameters
    ----------
    design : LinearDesign
        The result.
    paper_tuning : dict, optional
        {name: {"f", "zeta"}}: the paper's Table 3 tuning of the load case.
    modes : ModalResult, optional
        Modal analysis of the designed battery (printed beside the paper's Table 4 or 5).
    file : file-like, optional
        Where to print (default stdout).
    """
    from rich.table import Table

    con = _console(file)
    title = ("Optimal linear absorbers beside the paper's Table 3" if paper_tuning
             else "Optimal absorbers") + (f" (load {design.load})" if design.load else "")
    tab = Table(title=title)
    cols = ["absorber", "mass", "f"] + (["f Table 3"] if paper_tuning else []) + ["zeta %"] + \
        (["zeta % Table 3"] if paper_tuning else [])
    for c in cols:
        tab.add_column(c, justify="right")
    for n, a in design.absorbers.items():
        row = [n, f"{a['mass']:.4g}", f"{a['f']:.4f}"]
        if paper_tuning:
            row.append(f"{paper_tuning[n]['f']:.3f}")
        row.append(f"{100 * a['zeta']:.2f}")
        if paper_tuning:
            row.append(f"{100 * paper_tuning[n]['zeta']:.2f}")
        tab.add_row(*row)
    con.print(tab)
    name = "Lambda (Eq. 8)" if design.kind == "area" and design.load else f"objective ({design.kind})"
    band = getattr(design, "band", None)
    if band is not None:
        name += f" on [{band[0]:g}, {band[1]:g}] ({band[2]} frequencies)"
    con.print(f"{name}: ours {_fmt(design.objective)}"
              + (f", paper's Table 3 design in our model {_fmt(design.objective_paper)}"
                 if design.objective_paper is not None else "")
              + f", uncontrolled {_fmt(design.objective_uncontrolled)}")
    u = design.objective_uncontrolled
    if u and math.isfinite(u):
        con.print(f"ratio to uncontrolled: ours {design.objective / u:.4f}"
                  + (f", paper {design.objective_paper / u:.4f}" if design.objective_paper is not None else ""))
    ev = design.evolution
    con.print(f"{ev.generations} generations x {len(ev.population)} members, {ev.nfev} evaluations, "
              f"DE wall time {ev.wall_s:.1f} s")
    if modes is not None:
        paper = modal_table(f"paper-linear-{design.load}") if design.load else None
        key = MODAL_TABLES.get(f"paper-linear-{design.load}", "")
        t = Table(title="Modes of the battery with the designed absorbers"
                        + (f" (paper's {key}: with its Table 3 absorbers)" if paper else ""))
        for c in ("mode", "f", "zeta %", "dominant") + (("f paper", "zeta % paper") if paper else ()):
            t.add_column(c, justify="right")
        dom = modes.dominant()
        for k in range(modes.n_modes):
            row = [str(k + 1), f"{modes.f[k]:.4f}", f"{100 * modes.zeta[k]:.2f}", dom[k]]
            if paper:
                row += ([f"{paper['f'][k]:.3f}", f"{100 * paper['zeta'][k]:.2f}"] if k < len(paper["f"]) else ["", ""])
            t.add_row(*row)
        con.print(t)


__all__ = ["FIGURE_POINTS", "print_frc_summary", "print_design"]
