"""The transit stages: the vehicle transit without and with absorbers (Tables 7-8, Figs. 16-21).

:func:`transit` runs and caches the transits, which the animation stage draws. The controlled stage
computes its transits and their Tables 7-8 comparisons with
:func:`rollerbattery.design.compare.compare_transits`, the implementation of the ``compare`` command.
"""

from __future__ import annotations

import numpy as np

from ...figures import figures_of_kind
from ...graphics import pyplot, save
from ...parameters import Absorber
from ...reference import PAPER_SPEED, TRANSIT_COLUMNS, is_paper_speed
from ..runner import Context
from ..tables import Figure, Row, StageResult, Table

MAX_TOL = 0.30
"""Acceptance tolerance on the uncontrolled Max(|a|) against Table 8, relative (not an independent check:
theta0 and the pendulum pivot were fitted to that column, docs/model.md items 12 and 16)."""

TRANSIT_DESCRIPTIONS: dict[str, str] = {
    "none": "without absorbers",
    "paper-linear-nonsym": "with the paper's Table 3 linear absorbers (nonsymmetric-load design)",
    "paper-nonlinear": "with the paper's Table 6 nonlinear absorbers",
}
"""Description of each transit of :data:`~rollerbattery.reference.TRANSIT_COLUMNS` (absorbers -> Tables 7-8
column)."""

UNRELIABLE_CELLS: frozenset[tuple[str, str]] = frozenset(
    (col, pt) for col in ("linear", "nonlinear") for pt in ("B1", "B2"))
"""Paper cells of Table 8 flagged as unreliable (its controlled B1/B2 peaks repeat the A1/A2 values)."""

ACCEL_FIGURES: tuple[tuple[str, tuple[str, ...]], ...] = tuple(
    (f.label, f.items) for f in figures_of_kind("transit_acceleration"))
"""The points of the paper's acceleration time histories (Figs. 16-18, :data:`rollerbattery.figures.FIGURES`)."""

CYCLE_FIGURES: tuple[tuple[str, tuple[str, ...]], ...] = tuple(
    (f.label, f.items) for f in figures_of_kind("absorber_cycles"))
"""The absorbers of the paper's force-displacement cycles during the transit (Figs. 19-21:
(A1, A2), (A3, A4), (B1, B2, C), :data:`rollerbattery.figures.FIGURES`)."""

_TRANSITS: dict[str, object] = {}


def transit(params) -> object:
    """The transit of a parameter set (absorbers included) with the default solver, cached per run.

    The uncontrolled, controlled and animation stages share the same transits; the cache holds a few of
    them (a transit is deterministic, so a cached one equals a new one).

    Parameters
    ----------
    params : Parameters
        Parameters with the installed absorbers.

    Returns
    -------
    TransitResult
    """
    from ...transit.simulate import simulate_transit

    key = params.model_dump_json()
    if key not in _TRANSITS:
        if len(_TRANSITS) >= 8:
            _TRANSITS.pop(next(iter(_TRANSITS)))
        _TRANSITS[key] = simulate_transit(params)
    return _TRANSITS[key]


def _solver_text() -> str:
    from ...transit.simulate import Solver

    s = Solver()
    return (f"solver {s.method} (rtol {s.rtol:g}, atol {s.atol:g}), {s.sample_rate:g} samples per unit time; "
            "Mean(|a|) is the time average of |a| over the transit window [0, T] and Max(|a|) its largest sample")


def _at_paper_speed(ctx: Context) -> bool:
    return is_paper_speed(ctx.params.transit.speed)


def _write_transit(ctx: Context, res: StageResult, r, name: str) -> None:
    nc = ctx.data_path(f"transit_{name}.nc")
    r.to_netcdf(nc)
    res.netcdf.append(ctx.rel(nc))


def transit_uncontrolled(ctx: Context) -> StageResult:
    """Tables 7-8 (uncontrolled column): the vehicle transit without absorbers.

    Parameters
    ----------
    ctx : Context
        The run's context (``params.transit.speed``; the paper's tables are at 0.025).

    Returns
    -------
    StageResult
    """
    from ...model.system import POINTS
    from ...reference import transit_table

    r = transit(ctx.params.with_absorbers(None))
    if not r.ok:
        raise RuntimeError(f"uncontrolled transit: {r.message}")
    speed = ctx.params.transit.speed
    paper = transit_table("none") if _at_paper_speed(ctx) else None
    res = StageResult(notes=[
        f"Vehicle speed v_T = {speed:g}, transit window [0, {r.time[-1]:.2f}]; {_solver_text()}. "
        f"Integration: {r.counts.get('n_accepted', '?')} steps, {1e3 * r.timing.get('integrate_s', 0):.0f} ms."])
    if paper is None:
        res.notes.append(f"The paper's Tables 7-8 are at v_T = {PAPER_SPEED}: no paper column at this speed.")
    rows_max, rows_mean = [], []
    for k, pt in enumerate(POINTS):
        pm = None if paper is None else paper["max"][k]
        pa = None if paper is None else paper["mean"][k]
        rows_max.append(Row(f"{pt}: Max(|a|)", pm, r.max[k], MAX_TOL if paper is not None else None))
        rows_mean.append(Row(f"{pt}: Mean(|a|)", pa, r.mean[k], extra={"ours / paper": "" if pa is None else
                                                                       f"{r.mean[k] / pa:.2f}"}))
    rollers = [p for p in POINTS if p.startswith("P")]
    top = rollers[int(np.argmax([r.max[POINTS.index(p)] for p in rollers]))]
    res.notes.append(f"Largest roller peak: ours at {top}" + (", the paper's at "
                     + rollers[int(np.argmax(paper['max'][:len(rollers)]))] if paper is not None else "") + ".")
    res.tables.append(Table("Table 8 (uncontrolled column): peak accelerations Max(|a|)", rows_max,
                            paper_ref="Table 8",
                            note=f"Acceptance: every point within \u00b1{100 * MAX_TOL:g} % of Table 8. Not an "
                                 "independent check: the grip's entry angle \u03b80 = 5\u00b0 and the pendulum "
                                 "pivot were fitted to this column (docs/model.md items 12 and 16). The controlled "
                                 "columns (Tables 3 nonsym and 6 absorbers) were not fitted."))
    res.tables.append(Table("Table 7 (uncontrolled column): mean accelerations Mean(|a|)", rows_mean,
                            paper_ref="Table 7", extra_columns=("ours / paper",), note=_mean_note(r, paper)))
    res.tables.append(Table("Objective \u0393 (Eq. 9) without absorbers", [Row("\u0393 (Eq. 9)", None, r.gamma)],
                            note="\u222b(|a_C| + |a_B1| + |a_B2| + |a_A1| + ... + |a_A4|) dt over the window; the "
                                 "paper prints no value."))
    path = ctx.figure_path("transit_uncontrolled_accelerations.png")
    r.plot(kind="acceleration", path=path)
    res.figures.append(Figure(ctx.rel(path), "Acceleration magnitudes |a|(t) at the 15 points during the transit "
                              f"without absorbers (v_T = {speed:g}); the red curves of paper Figs. 16-18.", None))
    _write_transit(ctx, res, r, "uncontrolled")
    res.data = {"speed": speed, "gamma": r.gamma, "points": r.table(), "largest_roller_peak": top,
                "paper_column": None if paper is None else paper["column"], "counts": r.counts, "timing": r.timing}
    return res


def _mean_note(r, paper) -> str:
    """The caveat under a Table 7 comparison, with the range of our/paper ratios."""
    text = ("Shown without a tolerance: ours differs from the paper by a factor of up to about 2, and the cause is "
            "unknown. It is not the averaging window: no sub-window of the transit brings all 15 points of the three "
            "columns near the paper at once (scripts/table7_mean_windows.py; docs/model.md), since the "
            "point-to-point pattern differs, not only the level. The peaks (Table 8) agree.")
    if paper is None:
        return text
    ratio = np.asarray(r.mean) / np.asarray(paper["mean"])
    k = list(paper["points"]).index("C")
    others = np.delete(ratio, k)
    return (f"Our Mean(|a|) is {others.min():.2f}-{others.max():.2f}x the paper's at the battery points other "
            f"than C, {ratio[k]:.2f}x at C. " + text)


def _our_design(ctx: Context, stage: str, load: str | None = None) -> dict[str, Absorber] | None:
    """Our design from a stage that ran (``design_linear``: ``data[load]["absorbers"]``; ``design_nonlinear``:
    ``data["absorbers"]``, a ``design_file`` or ``data[...]["absorbers"]``), or None."""
    from ...parameters import TABLE2_MASSES, load_absorbers

    r = ctx.results.get(stage)
    if r is None or r.status != "ok":
        return None
    d = r.data.get(load, {}) if load is not None else r.data
    table = d.get("absorbers")
    if table is None and d.get("design_file"):
        f = ctx.out / d["design_file"]
        if f.is_file():
            return load_absorbers(f)
    if table is None:
        return None
    out = {}
    for a, v in table.items():
        v = dict(v)
        v.setdefault("mass", ctx.params.absorbers[a].mass if a in ctx.params.absorbers else TABLE2_MASSES[a])
        if "zeta_pct" in v and "zeta" not in v:
            v["zeta"] = v.pop("zeta_pct") / 100
        out[a] = Absorber(**{k: v[k] for k in ("mass", "f", "zeta", "xi_k", "xi_d", "x") if k in v})
    return out


def transit_controlled(ctx: Context) -> StageResult:
    """Tables 7-8 (linear and nonlinear columns) and Figs. 16-21: transits with the paper's absorbers.

    When the stages ``design_linear`` and ``design_nonlinear`` have run, our own designs are simulated
    too (extra tables, compared with the paper's columns without a tolerance).

    Parameters
    ----------
    ctx : Context
        The run's context; reads ``ctx.results["transit_uncontrolled"]`` and, when present, our designs.

    Returns
    -------
    StageResult
    """
    from ...design.compare import TRANSIT_KINDS, DesignEntry, compare_transits
    from ...model.system import POINTS
    from ...reference import tables

    speed = ctx.params.transit.speed
    at_paper = _at_paper_speed(ctx)
    entries = [DesignEntry(a, a, a, TRANSIT_KINDS[a], col) for a, col in TRANSIT_COLUMNS.items() if a != "none"]
    described = dict(TRANSIT_DESCRIPTIONS)
    ours_lin = _our_design(ctx, "design_linear", "nonsym")
    if ours_lin is not None:
        entries.append(DesignEntry("ours-linear-nonsym", "design_linear", ours_lin, "linear", "linear"))
        described["ours-linear-nonsym"] = "with our DE linear design (nonsymmetric load)"
    ours_nl = _our_design(ctx, "design_nonlinear")
    if ours_nl is not None:
        entries.append(DesignEntry("ours-nonlinear", "design_nonlinear", ours_nl, "nonlinear", "nonlinear"))
        described["ours-nonlinear"] = "with our DE nonlinear design"
    # the transits at the run's speed (params.transit.speed), from the cache shared with the other stages
    comp = compare_transits(entries, ctx.params, paper=at_paper, simulate=lambda p, v: transit(p),
                            progress=lambda i, n: ctx.progress(i, n + 2))
    unc = comp.uncontrolled.result
    runs: list[tuple[str, str, str, object, dict | None]] = []  # (name, paper column, text, result, paper table)
    for e in entries:
        t = comp.transits[e.label]
        if not t.result.ok:
            raise RuntimeError(f"transit {described[e.label]}: {t.result.message}")
        runs.append((e.label, e.paper_column, described[e.label], t.result, t.paper))
    t8_notes = tables()["table8_peak_abs_acceleration_v0025"].get("notes", "")
    res = StageResult(notes=[
        f"Vehicle speed v_T = {speed:g}; {_solver_text()}. The paper's linear column is its Table 3 "
        "nonsymmetric-load design, its nonlinear column its Table 6 design, both in our model here.",
        "The controlled columns are predictions of our model (nothing was fitted to them) and are compared "
        "without a tolerance; the columns 'ours / uncontrolled' and 'paper / uncontrolled' compare the "
        "reductions, which do not depend on the uncontrolled differences. "
        + ("Marked cells \u2020: the paper's controlled B1/B2 peaks repeat its A1/A2 values (paper_tables.json: "
           f"\u201c{t8_notes}\u201d)." if at_paper else "")])
    if not at_paper:
        res.notes.append(f"The paper's Tables 7-8 are at v_T = {PAPER_SPEED}: no paper column at this speed.")
    pu = None if comp.paper is None else comp.paper["uncontrolled"]
    for name, col, text, r, paper in runs:
        t = comp.transits[name]
        for key, ref, what in (("max", "Table 8", "peak accelerations Max(|a|)"),
                               ("mean", "Table 7", "mean accelerations Mean(|a|)")):
            rows = []
            for k, pt in enumerate(POINTS):
                ours = getattr(r, key)[k]
                pv = None if paper is None else float(paper[key][k])
                bad = key == "max" and (col, pt) in UNRELIABLE_CELLS and paper is not None
                rows.append(Row(f"{pt}: {'Max' if key == 'max' else 'Mean'}(|a|)" + (" \u2020" if bad else ""), pv, ours,
                                extra={"ours / uncontrolled": f"{t.ratio[key][k]:.2f}",
                                       "paper / uncontrolled": "" if pv is None else f"{t.paper_ratio[key][k]:.2f}",
                                       "paper cell": "unreliable (repeats A1/A2)" if bad else ""}))
            note = (f"Paper column: the {col} column of {ref}"
                    + (f", i.e. the paper's own {col} design: ours is a different design" if name.startswith("ours")
                       else "") + "; the difference is shown, not judged.")
            if key == "mean":
                note += " " + _mean_note(r, paper)
            cols = ("ours / uncontrolled", "paper / uncontrolled") + (("paper cell",) if key == "max" else ())
            res.tables.append(Table(f"{ref} ({text}): {what}", rows, paper_ref=ref, note=note, extra_columns=cols))
        _write_transit(ctx, res, r, name.replace("-", "_"))
    g_rows = [Row("\u0393 without absorbers", None, unc.gamma)]
    for name, col, text, r, _ in runs:
        ratio = comp.gamma_ratio(name)
        g_rows.append(Row(f"\u0393 {text}", None, r.gamma,
                          extra={"ratio to uncontrolled": "n/a" if ratio is None else f"{ratio:.3f}"}))
    res.tables.append(Table("Objective \u0393 (Eq. 9) of each transit", g_rows, extra_columns=("ratio to uncontrolled",),
                            note="The paper prints no \u0393 (only the convergence of its normalized history, Fig. 15)."))
    ctx.progress(len(entries), len(entries) + 2)

    by = {name: r for name, _, _, r, _ in runs}
    nl = by["paper-nonlinear"]
    for fig, pts in ACCEL_FIGURES:
        path = ctx.figure_path(f"{fig.lower().replace('. ', '')}_transit_{'_'.join(pts)}.png")
        _plot_accel_pair(unc, nl, pts, path, "Table 6 nonlinear absorbers")
        res.figures.append(Figure(ctx.rel(path), (
            f"Paper {fig}: acceleration magnitude |a| vs time at {pts[0]} (top) and {pts[1]} (bottom), v_T = {speed:g}: "
            "uncontrolled (red) and controlled by the paper's Table 6 nonlinear absorbers (black), in our model."), fig))
    for fig, names in CYCLE_FIGURES:
        path = ctx.figure_path(f"{fig.lower().replace('. ', '')}_cycles_{'_'.join(names)}.png")
        _plot_transit_cycles(nl, names, path)
        pos = ("top", "bottom") if len(names) == 2 else ("top", "middle", "bottom")
        res.figures.append(Figure(ctx.rel(path), (
            f"Paper {fig}: force-displacement cycles during the transit (v_T = {speed:g}) of the paper's Table 6 "
            "nonlinear absorbers at " + ", ".join(f"{n} ({p})" for n, p in zip(names, pos)) + "."), fig))
    if "ours-nonlinear" in by:
        ours = by["ours-nonlinear"]
        pts = tuple(p for _, ps in ACCEL_FIGURES for p in ps)
        path = ctx.figure_path("fig16_18_transit_ours_nonlinear.png")
        _plot_accel_pair(unc, ours, pts, path, "our nonlinear design")
        res.figures.append(Figure(ctx.rel(path), (
            "Paper Figs. 16-18 with our nonlinear design: |a| vs time at " + ", ".join(pts)
            + ", uncontrolled (red) and controlled by our DE nonlinear design (black)."), "Fig. 16"))
        path = ctx.figure_path("fig19_21_cycles_ours_nonlinear.png")
        _plot_transit_cycles(ours, [n for _, ns in CYCLE_FIGURES for n in ns], path)
        res.figures.append(Figure(ctx.rel(path), "Paper Figs. 19-21 with our nonlinear design: force-displacement "
                                  "cycles of the seven absorbers during the transit.", "Fig. 19"))
    path = ctx.figure_path("tables7_8_transit_points.png")
    _plot_point_summary(unc, runs, pu, path)
    res.figures.append(Figure(ctx.rel(path), (
        "Tables 7-8 as a figure: Max(|a|) (top) and Mean(|a|) (bottom) at the 15 points; filled markers ours, "
        "open markers the paper's, red uncontrolled, blue linear (Table 3 nonsymmetric), black nonlinear (Table 6)."),
        "Table 8"))
    ctx.progress(len(entries) + 2, len(entries) + 2)
    res.data = {"speed": speed, "gamma_uncontrolled": unc.gamma,
                **{name: {"gamma": r.gamma, "points": r.table(), "paper_column": col, "description": text,
                          "counts": r.counts} for name, col, text, r, _ in runs}}
    if ours_nl is not None:
        res.data["ours-nonlinear"]["absorbers"] = {a: v.model_dump() for a, v in ours_nl.items()}
        res.tables.append(Table("Acceptance: \u0393 of our nonlinear design", [
            Row("\u0393 ours vs the Table 6 design in our model", by["paper-nonlinear"].gamma, by["ours-nonlinear"].gamma,
                0.0, "max_rel"),
            Row("\u0393 ours vs the best linear design in our model",
                min(r.gamma for n, c, _, r, _ in runs if c == "linear"), by["ours-nonlinear"].gamma, 0.0, "max_rel")],
            note=("Paper column: \u0393 of the paper's design evaluated by us (the paper prints no \u0393). Tolerance 0, "
                  "one-sided: the design minimizes \u0393, so ours must be no larger than that of the Table 6 design "
                  "and than that of the best linear design, as in the design_nonlinear stage.")))
    return res


_RED, _BLACK, _BLUE = "#d62728", "k", "#1f77b4"


def _plot_accel_pair(unc, ctl, points, path, label: str) -> None:
    from ...model.system import POINTS
    plt = pyplot()
    fig, axes = plt.subplots(len(points), 1, figsize=(7.5, 2.4 * len(points)), sharex=True, squeeze=False)
    au, ac = unc.acceleration_magnitude, ctl.acceleration_magnitude
    for ax, pt in zip(axes[:, 0], points):
        k = POINTS.index(pt)
        ax.plot(unc.time, au[:, k], color=_RED, lw=0.7, label=f"uncontrolled (max {unc.max[k]:.3g})")
        ax.plot(ctl.time, ac[:, k], color=_BLACK, lw=0.7, label=f"{label} (max {ctl.max[k]:.3g})")
        ax.set_ylabel(f"|a| at {pt}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time t (nondimensional)", fontsize=9)
    fig.tight_layout()
    save(fig, path, dpi=100)


def _plot_transit_cycles(r, names, path) -> None:
    plt = pyplot()
    n = len(names)
    cols = 1 if n <= 3 else 2
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 2.7 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names):
        k = r.absorbers.index(name)
        force = -(r.spring_force[:, k] + r.damper_force[:, k])
        ax.plot(r.stroke[:, k], force, color=_BLACK, lw=0.6)
        ax.set_title(f"absorber at {name}", fontsize=9)
        ax.set_xlabel("displacement \u03b4", fontsize=8)
        ax.set_ylabel("restoring force", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.ticklabel_format(style="sci", scilimits=(-2, 2), axis="both")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    save(fig, path, dpi=100)


def _plot_point_summary(unc, runs, paper_unc, path) -> None:
    from ...model.system import POINTS
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    x = np.arange(len(POINTS))
    series = [("uncontrolled", unc, paper_unc, _RED, -0.2)]
    colors = {"paper-linear-nonsym": (_BLUE, 0.0), "paper-nonlinear": (_BLACK, 0.2)}
    series += [(name, r, p, *colors[name]) for name, _, _, r, p in runs if name in colors]
    for ax, key, title in zip(axes, ("max", "mean"), ("Max(|a|) (Table 8)", "Mean(|a|) (Table 7)")):
        for name, r, p, col, dx in series:
            ax.plot(x + dx, getattr(r, key), "o", color=col, ms=5, label=f"ours, {name}")
            if p is not None:
                ax.plot(x + dx, p[key], "o", mfc="none", color=col, ms=7, label=f"paper, {name}")
        ax.set_yscale("log")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, ncol=3)
    axes[1].set_xticks(x, POINTS)
    fig.tight_layout()
    save(fig, path, dpi=100)


__all__ = ["ACCEL_FIGURES", "CYCLE_FIGURES", "MAX_TOL", "TRANSIT_DESCRIPTIONS", "UNRELIABLE_CELLS", "transit",
           "transit_controlled", "transit_uncontrolled"]
