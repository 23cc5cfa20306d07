"""The implemented stages of the reproduction (see :mod:`rollerbattery.report` for the stage list).

Each function takes a :class:`~rollerbattery.report.Context` and returns a
:class:`~rollerbattery.report.StageResult`; they compute with the package's public API and write
their figures and data through ``ctx.figure_path`` / ``ctx.data_path``.
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import ABSORBER_NAMES, Absorber, absorbers_to_toml, preset
from .report import F_TOL, ZETA_TOL_PP, Context, Figure, Row, StageResult, Table

LOADS: tuple[tuple[str, str], ...] = (("skew", "paper-linear-skew"), ("nonsym", "paper-linear-nonsym"))
"""The two harmonic load cases and the paper's Table 3 design for each."""

LOAD_TEXT = {"skew": "skew-symmetric", "nonsym": "nonsymmetric"}

MODAL_CONFIGS: tuple[tuple[str, int, str, str], ...] = (
    ("none", 9, "Table 1", "without absorbers"),
    ("paper-linear-skew", 16, "Table 4", "with the paper's Table 3 absorbers, skew-symmetric load design"),
    ("paper-linear-nonsym", 16, "Table 5", "with the paper's Table 3 absorbers, nonsymmetric load design"),
)
"""(absorbers, modes, paper table, description) of the modal stage."""

MODE_FIGURES: tuple[tuple[int, str, str], ...] = (
    (1, "Fig. 5", "lowest mode, skew-symmetric (paper: f = 0.059)"),
    (2, "Fig. 6", "second mode, symmetric (paper: f = 0.092)"),
    (8, "Fig. 7", "eighth mode, dominated by the hoisting beam (paper: f = 0.279)"),
)
"""(mode, paper figure, description) of the mode-shape figures."""

FRC_FIGURES: dict[str, tuple[tuple[str, tuple[str, str]], ...]] = {
    "skew": (("Fig. 10", ("P8", "A4")), ("Fig. 11", ("B2", "C"))),
    "nonsym": (("Fig. 12", ("P4", "A2")), ("Fig. 13", ("B1", "C"))),
}
"""The points of the paper's FRC figures per load case."""

FREQ_BAND = (0.02, 0.40)
"""Frequency band of the FRCs and of the linear design objective, cycles per unit time."""


def _freqs(ctx: Context) -> np.ndarray:
    return np.linspace(FREQ_BAND[0], FREQ_BAND[1], int(ctx.budget.frc_points))


def _modal_table(result, paper: dict | None, title: str, paper_ref: str, f_tol: float | None,
                 zeta_tol: float | None, note: str) -> tuple[Table, list[dict]]:
    dom = result.dominant()
    rows: list[Row] = []
    data: list[dict] = []
    for k in range(result.n_modes):
        fp = float(paper["f"][k]) if paper is not None and k < len(paper["f"]) else None
        zp = 100 * float(paper["zeta"][k]) if paper is not None and k < len(paper["zeta"]) else None
        f, z = float(result.f[k]), 100 * float(result.zeta[k])
        rows.append(Row(f"mode {k + 1}: f", fp, f, f_tol, "rel", extra={"dominant": dom[k]}))
        rows.append(Row(f"mode {k + 1}: \u03b6", zp, z, zeta_tol, "abs", unit="%", extra={"dominant": dom[k]}))
        data.append({"index": k + 1, "f": f, "zeta": z / 100, "f_paper": fp,
                     "zeta_paper": None if zp is None else zp / 100, "dominant": dom[k]})
    return Table(title, rows, paper_ref=paper_ref, note=note, extra_columns=("dominant",)), data


def inputs(ctx: Context) -> StageResult:
    """Table 2: the absorber masses of the parameter set beside the paper's.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    StageResult
    """
    from .parameters import TABLE2_MASSES
    from .reference import tables

    paper = tables()["table2_absorber_masses"]
    rows = [Row(f"m_{a}", paper[a], ctx.params.absorbers[a].mass if a in ctx.params.absorbers else TABLE2_MASSES[a],
                1e-9) for a in ABSORBER_NAMES]
    return StageResult(
        tables=[Table("Table 2: absorber masses", rows, paper_ref="Table 2",
                      note="An input of the model: the parameter set must carry the paper's values.")],
        data={"absorber_masses": {a: r.ours for a, r in zip(ABSORBER_NAMES, rows)}})


def modal(ctx: Context) -> StageResult:
    """Tables 1, 4, 5 and Figs. 5-7: modes without absorbers and with the paper's Table 3 absorbers.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    StageResult
    """
    from .linear.modal import modal_analysis
    from .model.system import System
    from .reference import MODAL_TABLES, modal_table

    res = StageResult(notes=["Frequencies f in cycles per unit nondimensional time, damping ratios \u03b6 in %. "
                             "The modal masses and stiffnesses of the paper are not compared: its normalization "
                             "could not be identified (docs/model.md)."])
    for i, (absorbers, n, ref, text) in enumerate(MODAL_CONFIGS):
        ctx.progress(i, len(MODAL_CONFIGS))
        system = System(ctx.params.with_absorbers(absorbers))
        result = modal_analysis(system.linearize(), n)
        nc = ctx.data_path(f"modal_{absorbers}.nc")
        result.to_netcdf(nc)
        res.netcdf.append(ctx.rel(nc))
        zeta_tol = ZETA_TOL_PP if absorbers == "none" else None
        note = (f"Tolerances of issue 2: f within {100 * F_TOL[absorbers]:g} %"
                + (f", \u03b6 within {ZETA_TOL_PP} percentage points." if zeta_tol is not None else
                   "; the damping ratios are predictions (only Table 1 was used in the damping fit), not judged."))
        table, rows = _modal_table(result, modal_table(absorbers), f"{ref}: modes {text}", ref, F_TOL[absorbers],
                                   zeta_tol, note)
        res.tables.append(table)
        res.data[absorbers] = {"table": MODAL_TABLES[absorbers], "modes": rows}
        if absorbers == "none":
            for mode, fig, desc in MODE_FIGURES:
                path = ctx.figure_path(f"{fig.lower().replace('. ', '')}_mode{mode}.png")
                result.plot(modes=(mode,), system=system, path=path)
                res.figures.append(Figure(ctx.rel(path), f"Paper {fig}: mode {mode} without absorbers, {desc}; "
                                          f"ours f = {result.f[mode - 1]:.4f}. Deformed battery, cable and beam, "
                                          "and the kinetic-energy share of each coordinate group.", fig))
    ctx.progress(len(MODAL_CONFIGS), len(MODAL_CONFIGS))
    return res


def frc(ctx: Context) -> StageResult:
    """Figs. 10-13: acceleration FRCs, uncontrolled and with the paper's Table 3 absorbers.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    StageResult
    """
    from .design.objectives import frc_objective
    from .linear.frc import DEFAULT_FORCE, frequency_response, roller_load
    from .model.system import System

    freqs = _freqs(ctx)
    res = StageResult(notes=[
        f"Harmonic e2 roller forces at P1..P8 (F = {DEFAULT_FORCE:g}), {len(freqs)} frequencies on "
        f"[{FREQ_BAND[0]}, {FREQ_BAND[1]}]. Red: without absorbers; black: the paper's Table 3 absorbers in our "
        "model. The paper shows these curves only as figures: the tables give our numbers without a paper column."])
    bare = System(ctx.params.with_absorbers(None)).linearize()
    for i, (load, pre) in enumerate(LOADS):
        ctx.progress(i, len(LOADS))
        lin = System(ctx.params.with_absorbers(pre)).linearize()
        unc = frequency_response(bare, roller_load(bare, load), freqs)
        ctl = frequency_response(lin, roller_load(lin, load), freqs)
        for tag, r in (("uncontrolled", unc), ("table3", ctl)):
            nc = ctx.data_path(f"frc_{load}_{tag}.nc")
            r.to_netcdf(nc)
            res.netcdf.append(ctx.rel(nc))
        lam_u, lam_c = frc_objective(unc), frc_objective(ctl)
        rows = [Row("\u039b (Eq. 8), without absorbers", None, lam_u),
                Row("\u039b (Eq. 8), Table 3 absorbers", None, lam_c),
                Row("\u039b ratio, Table 3 / without", None, lam_c / lam_u)]
        pu, pc = unc.peaks(), ctl.peaks()
        for fig, pts in FRC_FIGURES[load]:
            for pt in pts:
                rows.append(Row(f"peak |a| at {pt}, without absorbers", None, pu[pt][1],
                                extra={"at f": f"{pu[pt][0]:.4f}", "figure": fig}))
                rows.append(Row(f"peak |a| at {pt}, Table 3 absorbers", None, pc[pt][1],
                                extra={"at f": f"{pc[pt][0]:.4f}", "figure": fig}))
            path = ctx.figure_path(f"{fig.lower().replace('. ', '')}_frc_{load}.png")
            ctl.plot(points=list(pts), reference=unc, path=path)
            res.figures.append(Figure(ctx.rel(path), f"Paper {fig}: acceleration FRCs at {pts[0]} and {pts[1]}, "
                                      f"{LOAD_TEXT[load]} load; black with the paper's Table 3 absorbers, "
                                      "red without absorbers.", fig))
        res.tables.append(Table(f"FRC summary, {LOAD_TEXT[load]} load", rows, paper_ref=None,
                                note="\u039b: area under the acceleration amplitudes of the 15 points (Eq. 8).",
                                extra_columns=("at f", "figure")))
        res.data[load] = {"lambda_uncontrolled": lam_u, "lambda_table3": lam_c,
                          "peaks_uncontrolled": {k: list(v) for k, v in pu.items()},
                          "peaks_table3": {k: list(v) for k, v in pc.items()}}
    ctx.progress(len(LOADS), len(LOADS))
    return res


def _design_blocks(generations: int) -> list[int]:
    """Cumulative generation counts at which the design reports progress (about 20 blocks)."""
    step = max(1, math.ceil(generations / 20))
    return list(range(step, generations, step)) + [generations]


def design_linear(ctx: Context) -> StageResult:
    """Table 3 and Fig. 14: Differential-Evolution design of the seven linear absorbers, both loads.

    The design runs in blocks of generations, each resuming from the previous block's checkpoint
    (bit-identical to one uninterrupted run), so that the progress bar moves with any ``workers``.

    Parameters
    ----------
    ctx : Context
        The run's context (``budget.de_popsize``, ``budget.de_generations``, ``budget.seed``).

    Returns
    -------
    StageResult
    """
    from .design.evolution import evolve
    from .design.linear import DE_DEFAULTS, battery_bounds, param_names
    from .design.objectives import LinearAbsorberProblem
    from .reference import tables

    b = ctx.budget
    freqs = _freqs(ctx)
    bounds = battery_bounds(ABSORBER_NAMES)  # the bounds of `rollerbattery design-linear`
    names = param_names(ABSORBER_NAMES)
    mut, cr = DE_DEFAULTS["mutation"], DE_DEFAULTS["recombination"]
    budget_text = (f"{b.de_popsize} members x {b.de_generations} generations (the paper: 25 x 350), seed {b.seed}, "
                   f"mutation {mut}, crossover {cr}, strategy best1bin")
    bounds_text = "; ".join(f"{n} in [{lo:g}, {hi:g}]" for n, (lo, hi) in zip(names, bounds))
    res = StageResult(notes=[
        f"Budget {b.name!r}: {budget_text}. Objective \u039b of Eq. 8 on {len(freqs)} frequencies.",
        f"Bounds (those of rollerbattery design-linear; zeta as a fraction): {bounds_text}."])
    t3 = tables()["table3_linear_absorbers_optimal"]
    cols = t3["columns"]
    paper_rows = {r[0]: r for r in t3["rows"]}
    histories = {}
    total = len(LOADS) * b.de_generations
    for li, (load, pre) in enumerate(LOADS):
        prob = LinearAbsorberProblem(ctx.params, load, freqs=freqs)
        ck = ctx.data_path(f"design_linear_{load}_checkpoint.npz")
        ck.unlink(missing_ok=True)
        r = None
        for k, gen in enumerate(_design_blocks(b.de_generations)):
            r = evolve(prob.evaluate_batch, bounds, popsize=b.de_popsize, mutation=mut, recombination=cr,
                       generations=gen, seed=b.seed, workers=ctx.workers, checkpoint=ck, resume=ck if k else None,
                       names=names)
            ctx.progress(li * b.de_generations + gen, total)
        design = prob.absorbers_from_x(r.x)
        lam_ours = float(r.fun)
        lam_paper = float(prob.evaluate(prob.x_from_absorbers(preset(pre))))
        lam_unc = float(prob.uncontrolled_objective())
        toml_path = ctx.data_path(f"design_linear_{load}.toml")
        toml_path.write_text(f"# linear DE design, {LOAD_TEXT[load]} load, {budget_text}\n"
                             + absorbers_to_toml(design), encoding="utf-8")
        res.files += [ctx.rel(toml_path), ctx.rel(ck)]
        histories[load] = r.normalized_history()
        res.data[load] = {"absorbers": {a: {"mass": d.mass, "f": d.f, "zeta": d.zeta} for a, d in design.items()},
                          "objective": lam_ours, "objective_paper": lam_paper, "objective_uncontrolled": lam_unc,
                          "generations": r.generations, "popsize": b.de_popsize, "seed": b.seed, "nfev": r.nfev,
                          "wall_s": r.wall_s, "history": [float(v) for v in r.history],
                          "design_file": ctx.rel(toml_path)}
        rows = [Row("\u039b (Eq. 8): ours vs the Table 3 design in our model", lam_paper, lam_ours, 0.0, "max_rel"),
                Row("\u039b without absorbers", None, lam_unc),
                Row("\u039b ratio: ours / without absorbers", None, lam_ours / lam_unc)]
        for a in ABSORBER_NAMES:
            pr = paper_rows[a]
            rows.append(Row(f"{a}: f", pr[cols.index(f"{load}_f")], design[a].f))
            rows.append(Row(f"{a}: \u03b6", pr[cols.index(f"{load}_zeta_pct")], 100 * design[a].zeta, None, "abs", unit="%"))
        res.tables.append(Table(
            f"Table 3 ({LOAD_TEXT[load]} load): optimal linear absorbers", rows, paper_ref="Table 3",
            note=("Acceptance (issue 3): our \u039b is no larger than the Table 3 design's \u039b in our model (the paper "
                  "prints no \u039b, so the paper column of that row is Table 3 evaluated by us). The tunings are "
                  f"compared without a tolerance: the optimum need not be unique. Design file: {ctx.rel(toml_path)}.")))
    path = ctx.figure_path("fig14_de_history.png")
    _plot_histories(histories, path)
    res.figures.append(Figure(ctx.rel(path), "Paper Fig. 14: normalized objective \u039b/\u039b\u2080 vs generation of our DE "
                              f"runs ({budget_text}), skew-symmetric (top) and nonsymmetric (bottom) load.", "Fig. 14"))
    return res


def _plot_histories(histories: dict[str, np.ndarray], path) -> None:
    from .plotting import _figure

    plt = _figure()
    fig, axes = plt.subplots(len(histories), 1, figsize=(6.0, 2.4 * len(histories)), sharex=True, squeeze=False)
    for ax, (load, h) in zip(axes[:, 0], histories.items()):
        ax.plot(np.arange(len(h)), h, color="k", lw=1.2)
        ax.set_ylabel("\u039b / \u039b\u2080", fontsize=9)
        ax.set_title(f"{LOAD_TEXT[load]} load", fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("generation", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def design_linear_modal(ctx: Context) -> StageResult:
    """Modes of the battery with our linear designs beside Tables 4 and 5 (the paper's designs).

    Parameters
    ----------
    ctx : Context
        The run's context; reads ``ctx.results["design_linear"].data``.

    Returns
    -------
    StageResult
    """
    from .linear.modal import modal_analysis
    from .model.system import System
    from .reference import modal_table

    designs = ctx.results["design_linear"].data
    res = StageResult(notes=["Our DE designs differ from the paper's Table 3, so these tables compare two different "
                             "batteries: the differences are shown, not judged. The modal stage compares Tables 4 and 5 "
                             "with the paper's own designs (tolerance 1 % in f)."])
    for i, ((load, pre), ref) in enumerate(zip(LOADS, ("Table 4", "Table 5"))):
        ctx.progress(i, len(LOADS))
        absorbers = {a: Absorber(**v) for a, v in designs[load]["absorbers"].items()}
        result = modal_analysis(System(ctx.params.with_absorbers(absorbers)).linearize(), 16)
        nc = ctx.data_path(f"modal_design_linear_{load}.nc")
        result.to_netcdf(nc)
        res.netcdf.append(ctx.rel(nc))
        table, rows = _modal_table(result, modal_table(pre), f"{ref} analog: modes with our {LOAD_TEXT[load]}-load design",
                                   ref, None, None, f"Paper column: {ref} (the paper's Table 3 design).")
        res.tables.append(table)
        res.data[load] = {"modes": rows}
    ctx.progress(len(LOADS), len(LOADS))
    return res


__all__ = ["FRC_FIGURES", "LOADS", "MODAL_CONFIGS", "MODE_FIGURES", "design_linear", "design_linear_modal", "frc",
           "inputs", "modal"]
