"""Absorber designs side by side on one transit (the analog of the paper's Tables 7-8, Figs. 16-21).

:func:`compare_designs` simulates the transit (default solver) of: the uncontrolled battery, the
paper's Table 3 nonsymmetric linear design, any linear designs given (ours), the paper's Table 6
nonlinear design and any nonlinear designs given (ours), and returns Gamma (Eq. 9) and Mean/Max(|a|)
at the 15 points of each, with the paper's Tables 7-8 columns when the speed is the paper's 0.025.
:func:`print_comparison` prints it; :func:`comparison_figures` draws our nonlinear design like the
paper's Figs. 16-21.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

from ..figures import figures_of_kind
from ..parameters import Parameters, load_absorbers

REFERENCE_DESIGNS: tuple[tuple[str, str], ...] = (("uncontrolled", "none"), ("paper_linear", "paper-linear-nonsym"),
                                                  ("paper_nonlinear", "paper-nonlinear"))
"""(label, absorber spec) of the designs always compared."""

FIG_ACCELERATION_POINTS: tuple[str, ...] = tuple(p for f in figures_of_kind("transit_acceleration") for p in f.items)
"""Points of the paper's Figs. 16-18 (acceleration time histories): P1, P3, A2, A3, B1, C
(from :data:`rollerbattery.figures.FIGURES`)."""

FIG_CYCLES: dict[str, tuple[str, ...]] = {f.slug: f.items for f in figures_of_kind("absorber_cycles")}
"""Absorbers of the paper's Figs. 19-21 (force-stroke cycles): (A1, A2), (A3, A4), (B1, B2, C), from
:data:`rollerbattery.figures.FIGURES` (the paper's captions)."""


def _label(spec: str, taken: set[str]) -> str:
    base = Path(spec).stem if spec.lower().endswith(".toml") else spec
    label, k = base, 2
    while label in taken:
        label, k = f"{base}_{k}", k + 1
    return label


def compare_designs(designs: Sequence[str] = (), speed: float | None = None, params: Parameters | None = None,
                    keep_results: bool = False) -> dict[str, Any]:
    """Gamma and Mean/Max(|a|) of the reference designs and ours on one transit.

    Parameters
    ----------
    designs : sequence of str
        Our designs: TOML files (``design-linear --out`` / ``design-nonlinear --out``) or presets.
        A design whose absorbers all have xi_k = xi_d = 0 counts as linear.
    speed : float, optional
        Vehicle speed v_T (default the parameters', 0.025).
    params : Parameters, optional
        Model parameters (default: the defaults).
    keep_results : bool
        Also return the :class:`TransitResult` objects under ``"_results"`` (not JSON).

    Returns
    -------
    dict
        ``speed``, ``order`` (labels, in the order uncontrolled, paper linear, our linear designs,
        paper nonlinear, our nonlinear designs), ``designs`` {label: {source, kind, gamma,
        gamma_ratio (to uncontrolled), status, points {P: {mean, max}}, paper_column}}, ``paper``
        ({column: {P: {mean, max}}} from Tables 7-8, only at v_T = 0.025 with default parameters).
    """
    from ..reference import TRANSIT_COLUMNS, transit_table
    from ..transit.simulate import simulate_transit

    p = Parameters() if params is None else params
    v = float(p.transit.speed if speed is None else speed)
    entries: list[tuple[str, str, Any, str]] = []  # label, source, absorbers spec, kind
    taken: set[str] = {lab for lab, _ in REFERENCE_DESIGNS}
    ours_lin, ours_nl = [], []
    for spec in designs:
        table = load_absorbers(spec)
        lab = _label(str(spec), taken)
        taken.add(lab)
        kind = "linear" if all(a.is_linear for a in table.values()) else "nonlinear"
        (ours_lin if kind == "linear" else ours_nl).append((lab, str(spec), table, kind))
    kinds = {"none": "none", "paper-linear-nonsym": "linear", "paper-nonlinear": "nonlinear"}
    ref = {lab: (lab, spec, spec, kinds[spec]) for lab, spec in REFERENCE_DESIGNS}
    entries = [ref["uncontrolled"], ref["paper_linear"], *ours_lin, ref["paper_nonlinear"], *ours_nl]
    paper_ok = params is None and abs(v - 0.025) < 1e-12
    out: dict[str, Any] = {"speed": v, "order": [e[0] for e in entries], "designs": {}, "paper": None}
    results = {}
    for lab, src, spec, kind in entries:
        r = simulate_transit(p, v, absorbers=spec)
        results[lab] = r
        col = TRANSIT_COLUMNS.get(src) if paper_ok else None
        out["designs"][lab] = {"source": src, "kind": kind, "gamma": float(r.gamma) if r.ok else None,
                               "status": r.message, "points": r.table(), "paper_column": col}
    g0 = out["designs"]["uncontrolled"]["gamma"]
    for d in out["designs"].values():
        d["gamma_ratio"] = d["gamma"] / g0 if d["gamma"] is not None and g0 else None
    if paper_ok:
        out["paper"] = {}
        for spec, col in TRANSIT_COLUMNS.items():
            t = transit_table(spec)
            out["paper"][col] = {pt: {"mean": float(t["mean"][k]), "max": float(t["max"][k])}
                                 for k, pt in enumerate(t["points"])}
    if keep_results:
        out["_results"] = results
    return out


def comparison_figures(comparison: dict[str, Any], directory) -> list[str]:
    """Figures of our nonlinear designs like the paper's Figs. 16-21 (uncontrolled in grey behind).

    Parameters
    ----------
    comparison : dict
        From :func:`compare_designs` with ``keep_results=True``.
    directory : str or Path
        Output directory (created).

    Returns
    -------
    list of str
        The files written: per design ``<label>_fig16-18_acceleration.png`` (P1, P3, A2, A3, B1, C),
        ``<label>_acceleration_all.png`` and ``<label>_fig19_cycles_A1_A2.png``,
        ``..._fig20_cycles_A3_A4.png``, ``..._fig21_cycles_B1_B2_C.png`` (the absorbers of the paper's
        Figs. 19-21); with no design of ours, the paper's Table 6 design.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    res = comparison["_results"]
    ours = [lab for lab in comparison["order"] if comparison["designs"][lab]["kind"] == "nonlinear"
            and lab != "paper_nonlinear"] or ["paper_nonlinear"]
    files = []
    unc = res["uncontrolled"]
    for lab in ours:
        r = res[lab]
        path = d / f"{lab}_fig16-18_acceleration.png"
        r.plot("acceleration", points=FIG_ACCELERATION_POINTS, reference=unc, path=path)
        files.append(str(path))
        path = d / f"{lab}_acceleration_all.png"
        r.plot("acceleration", reference=unc, path=path)
        files.append(str(path))
        for fig, names in FIG_CYCLES.items():
            path = d / f"{lab}_{fig}_cycles_{'_'.join(names)}.png"
            r.plot("cycles", points=names, path=path)
            files.append(str(path))
    return files


def _fmt(v, spec=".3e") -> str:
    return "n/a" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def print_comparison(comparison: dict[str, Any], file=None) -> None:
    """Gamma per design, then Mean and Max |a| at the 15 points beside the paper's Tables 7-8.

    Parameters
    ----------
    comparison : dict
        From :func:`compare_designs`.
    file : file-like, optional
        Where to print (default stdout).
    """
    from rich.console import Console
    from rich.table import Table

    con = Console(width=200, file=file, markup=False, highlight=False)
    order, ds, paper = comparison["order"], comparison["designs"], comparison["paper"]
    t = Table(title=f"Gamma (Eq. 9) at v_T = {comparison['speed']:g}")
    for c in ("design", "source", "kind", "Gamma", "ratio to uncontrolled", "status"):
        t.add_column(c, justify="right")
    for lab in order:
        d = ds[lab]
        t.add_row(lab, d["source"], d["kind"], _fmt(d["gamma"], ".5g"), _fmt(d["gamma_ratio"], ".4f"), d["status"])
    con.print(t)
    cols = ("uncontrolled", "linear", "nonlinear")
    for stat, table_no in (("mean", 7), ("max", 8)):
        t = Table(title=f"{'Mean' if stat == 'mean' else 'Max'}(|a|) at the 15 points"
                        + (f" beside the paper's Table {table_no} (columns 'paper ...')" if paper else ""))
        t.add_column("point", justify="right")
        for lab in order:
            t.add_column(lab, justify="right")
        if paper:
            for c in cols:
                t.add_column(f"paper {c}", justify="right")
        points = list(ds[order[0]]["points"])
        for pt in points:
            row = [pt] + [_fmt(ds[lab]["points"][pt][stat]) for lab in order]
            if paper:
                row += [_fmt(paper[c][pt][stat]) for c in cols]
            t.add_row(*row)
        con.print(t)


__all__ = ["REFERENCE_DESIGNS", "FIG_ACCELERATION_POINTS", "FIG_CYCLES", "compare_designs", "comparison_figures",
           "print_comparison"]
