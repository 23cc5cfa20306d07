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




# -- absorber laws (Figs. 3-4) ------------------------------------------------------------------------
LAW_SETTINGS = {"k": 1.0, "d": 0.01, "x": 0.5, "omega": 2 * math.pi, "amplitude": 1.0}
"""The paper's settings of Figs. 3-4: k_n = 1, d_n = 0.01, x_n = 0.5, delta = sin(2 pi t) (amplitude 1)."""

LAW_FIGURES: tuple[tuple[str, str, float, tuple[float, float]], ...] = (
    ("Fig. 3", "softening", -0.9, (-0.9, 0.9)),
    ("Fig. 4", "hardening", 0.9, (-0.9, 0.9)),
)
"""(paper figure, behaviour, xi_k, (xi_d of the top panel, xi_d of the bottom panel))."""

LAW_AMPLITUDES: tuple[float, ...] = (0.25, 0.5, 1.0)
"""Stroke amplitudes of the loop families (1.0 is the paper's)."""

LAW_FAMILY = (-0.9, -0.5, 0.0, 0.5, 0.9)
"""xi values of the supplementary families (one xi varied, the other zero)."""


def law_absorber(xi_k: float, xi_d: float, k: float = LAW_SETTINGS["k"], d: float = LAW_SETTINGS["d"],
                 x: float = LAW_SETTINGS["x"]) -> Absorber:
    """The absorber of the paper's Figs. 3-4 (unit mass, given k, d, x and nonlinearities).

    Parameters
    ----------
    xi_k, xi_d : float
        Stiffness and damping nonlinearities of Eqs. 6-7, in (-1, 1).
    k, d : float
        Linear stiffness and damping coefficient (the paper: 1 and 0.01).
    x : float
        Stroke scale x_n (the paper: 0.5).

    Returns
    -------
    Absorber
        Mass 1, f = sqrt(k) / (2 pi), zeta = d / (4 pi f), so that k = (2 pi f)^2 m and d = 4 pi zeta f m.
    """
    f = math.sqrt(k) / (2 * math.pi)
    return Absorber(mass=1.0, f=f, zeta=d / (4 * math.pi * f), xi_k=xi_k, xi_d=xi_d, x=x)


def absorber_laws(ctx: Context) -> StageResult:
    """Figs. 3-4: force-stroke loops of the nonlinearly visco-elastic absorber under a prescribed sinusoid.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    StageResult
    """
    from .model.absorber_law import absorber_forces, force_cycle

    s = LAW_SETTINGS
    freq = s["omega"] / (2 * math.pi)
    res = StageResult(notes=[
        f"The paper's settings: k = {s['k']:g}, d = {s['d']:g}, x = {s['x']:g}, stroke delta(t) = A sin(2 pi t) with "
        f"A = {s['amplitude']:g} (circular frequency 2 pi); we add A = "
        + ", ".join(f"{a:g}" for a in LAW_AMPLITUDES if a != s["amplitude"])
        + " to show how the loops change with the stroke. The forces are the generated element forces of the "
          "model (rollerbattery.model.absorber_law), drawn as the restoring force k delta (1 - xi_k e^(-delta^2/x^2)) "
          "+ d (1 - xi_d e^(-delta^2/x^2)) delta'. The paper prints no numbers for these figures: the table of "
          "cycle characteristics has no paper column; the limits of Eqs. 6-7 are checked against their closed forms."])
    # limits of Eqs. 6-7 (paper column: the closed forms of the paper's equations)
    eps, big = 1e-5, 20.0 * s["x"]
    lim_rows = []
    for xk in (-0.9, 0.9):
        a = law_absorber(xk, 0.0)
        sp, _ = absorber_forces(a, np.array([eps, big]), np.zeros(2))
        lim_rows.append(Row(f"small-stroke stiffness, \u03be_k = {xk:+g}: k (1 - \u03be_k)", s["k"] * (1 - xk),
                            -sp[0] / eps, 1e-6))
        lim_rows.append(Row(f"large-stroke stiffness, \u03be_k = {xk:+g}: k", s["k"], -sp[1] / big, 1e-6))
    for xd in (-0.9, 0.9):
        a = law_absorber(0.0, xd)
        _, dm = absorber_forces(a, np.array([0.0, big]), np.ones(2))
        lim_rows.append(Row(f"small-stroke damping, \u03be_d = {xd:+g}: d (1 - \u03be_d)", s["d"] * (1 - xd), -dm[0], 1e-6))
        lim_rows.append(Row(f"large-stroke damping, \u03be_d = {xd:+g}: d", s["d"], -dm[1], 1e-6))
    res.tables.append(Table("Eqs. 6-7: limits of the absorber law", lim_rows, paper_ref=None,
                            note="Paper column: the closed-form limits of the paper's Eqs. 6-7 at strokes 1e-5 and "
                                 f"{big:g} (= 20 x); ours: the model's generated force functions."))
    rows, data = [], {"settings": dict(s), "cycles": []}
    lin_diss = math.pi * s["d"] * s["omega"]  # linear absorber: pi d omega A^2
    for fig, behaviour, xk, xds in LAW_FIGURES:
        panels = []
        for pos, xd in zip(("top", "bottom"), xds):
            cycles = [force_cycle(law_absorber(xk, xd), amp, frequency=freq) for amp in LAW_AMPLITUDES]
            linear = force_cycle(law_absorber(0.0, 0.0), s["amplitude"], frequency=freq)
            panels.append((pos, xd, cycles, linear))
            for c in cycles:
                dct = c.to_dict()
                data["cycles"].append({"figure": fig, "panel": pos, **dct})
                rows.append(Row(f"{fig} ({pos}) \u03be_k = {xk:+g}, \u03be_d = {xd:+g}, A = {c.amplitude:g}: "
                                "energy dissipated per cycle", None, dct["dissipated_per_cycle"],
                                extra={"linear absorber": fmt_g(lin_diss * c.amplitude ** 2),
                                       "max |force|": fmt_g(dct["max_force"]),
                                       "secant stiffness": fmt_g(dct["secant_stiffness"])}))
        path = ctx.figure_path(f"{fig.lower().replace('. ', '')}_absorber_{behaviour}.png")
        _plot_law_figure(panels, xk, path)
        res.figures.append(Figure(ctx.rel(path), (
            f"Paper {fig}: force-displacement cycles of the nonlinearly visco-elastic absorber, {behaviour} case, "
            f"k = {s['k']:g}, d = {s['d']:g}, x = {s['x']:g}, \u03be_k = {xk:+g}; top \u03be_d = {xds[0]:+g}, bottom "
            f"\u03be_d = {xds[1]:+g}. Black: the paper's amplitude A = 1; lighter: A = 0.5, 0.25; grey dashed: the "
            "linear absorber (\u03be = 0) at A = 1. Insets: the damper force alone (pinching for \u03be_d > 0)."), fig))
    path = ctx.figure_path("fig3_fig4_absorber_families.png")
    _plot_law_families(path, freq)
    res.figures.append(Figure(ctx.rel(path), (
        "Supplement to paper Figs. 3-4: families at A = 1. Left: spring force for \u03be_k = "
        + ", ".join(f"{v:+g}" for v in LAW_FAMILY) + " (\u03be_d = 0). Right: damper force for \u03be_d = "
        + ", ".join(f"{v:+g}" for v in LAW_FAMILY) + " (\u03be_k = 0): positive \u03be_d pinches the loop at the "
        "origin, negative \u03be_d widens it there."), "Fig. 3"))
    res.tables.append(Table("Figs. 3-4: cycle characteristics", rows, paper_ref=None,
                            note="Energy dissipated per cycle (-\u222b damper force d\u03b4), beside that of the linear "
                                 "absorber (\u03c0 d \u03c9 A\u00b2); secant stiffness: restoring spring force at the "
                                 "largest stroke over the stroke (k (1 - \u03be_k e^(-A\u00b2/x\u00b2))).",
                            extra_columns=("linear absorber", "max |force|", "secant stiffness")))
    res.data = data
    return res


def fmt_g(v: float, digits: int = 4) -> str:
    """A number with ``digits`` significant digits (for the extra cells of a table).

    Parameters
    ----------
    v : float
        The number.
    digits : int
        Significant digits.

    Returns
    -------
    str
    """
    return f"{v:.{digits}g}"


def _plot_law_figure(panels, xi_k: float, path) -> None:
    from .plotting import _figure

    plt = _figure()
    fig, axes = plt.subplots(len(panels), 1, figsize=(5.6, 3.3 * len(panels)), squeeze=False)
    shades = {a: str(0.65 - 0.65 * i / max(1, len(LAW_AMPLITUDES) - 1)) for i, a in enumerate(LAW_AMPLITUDES)}
    for ax, (pos, xi_d, cycles, linear) in zip(axes[:, 0], panels):
        ax.plot(linear.stroke, -linear.force, "--", color="0.6", lw=1.0, label="linear, A = 1")
        for c in cycles:
            ax.plot(c.stroke, -c.force, color=shades[c.amplitude], lw=1.6 if c.amplitude == 1.0 else 1.0,
                    label=f"A = {c.amplitude:g}")
        ax.set_title(f"\u03be_k = {xi_k:+g}, \u03be_d = {xi_d:+g} ({pos})", fontsize=9)
        ax.set_xlabel("displacement \u03b4", fontsize=9)
        ax.set_ylabel("restoring force", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        ins = ax.inset_axes([0.64, 0.08, 0.33, 0.33])
        for c in cycles:
            ins.plot(c.stroke, -c.damper, color=shades[c.amplitude], lw=0.9)
        ins.plot(linear.stroke, -linear.damper, "--", color="0.6", lw=0.7)
        ins.set_title("damper force", fontsize=7)
        ins.tick_params(labelsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_law_families(path, freq: float) -> None:
    from .model.absorber_law import force_cycle
    from .plotting import _figure

    plt = _figure()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    cmap = plt.get_cmap("coolwarm")
    for i, v in enumerate(LAW_FAMILY):
        col = cmap(i / (len(LAW_FAMILY) - 1))
        c = force_cycle(law_absorber(v, 0.0), 1.0, frequency=freq)
        a1.plot(c.stroke, -c.spring, color=col, label=f"\u03be_k = {v:+g}")
        c = force_cycle(law_absorber(0.0, v), 1.0, frequency=freq)
        a2.plot(c.stroke, -c.damper, color=col, label=f"\u03be_d = {v:+g}")
    a1.set_title("spring force, \u03be_d = 0", fontsize=9)
    a2.set_title("damper force, \u03be_k = 0", fontsize=9)
    for ax in (a1, a2):
        ax.set_xlabel("displacement \u03b4", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    a1.set_ylabel("restoring force", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


# -- transits (Tables 7-8, Figs. 16-21) ----------------------------------------------------------------
MAX_TOL = 0.30
"""Acceptance tolerance of issue 4 on the uncontrolled Max(|a|) against Table 8 (relative)."""

PAPER_SPEED = 0.025
"""The speed of the paper's Tables 7-8 and Figs. 16-21."""

TRANSIT_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("none", "uncontrolled", "without absorbers"),
    ("paper-linear-nonsym", "linear", "with the paper's Table 3 linear absorbers (nonsymmetric-load design)"),
    ("paper-nonlinear", "nonlinear", "with the paper's Table 6 nonlinear absorbers"),
)
"""(absorbers, paper column of Tables 7-8, description) of the transits."""

UNRELIABLE_CELLS: frozenset[tuple[str, str]] = frozenset(
    (col, pt) for col in ("linear", "nonlinear") for pt in ("B1", "B2"))
"""Paper cells of Table 8 flagged as unreliable (its controlled B1/B2 peaks repeat the A1/A2 values)."""

ACCEL_FIGURES: tuple[tuple[str, tuple[str, str]], ...] = (
    ("Fig. 16", ("P1", "P3")), ("Fig. 17", ("A2", "A3")), ("Fig. 18", ("B1", "C")))
"""The points of the paper's acceleration time histories."""

CYCLE_FIGURES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("Fig. 19", ("A1", "A2")), ("Fig. 20", ("A3", "A4")), ("Fig. 21", ("B1", "B2", "C")))
"""The absorbers of the paper's force-displacement cycles during the transit."""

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
    from .transit.simulate import simulate_transit

    key = params.model_dump_json()
    if key not in _TRANSITS:
        if len(_TRANSITS) >= 8:
            _TRANSITS.pop(next(iter(_TRANSITS)))
        _TRANSITS[key] = simulate_transit(params)
    return _TRANSITS[key]


def _solver_text() -> str:
    from .transit.simulate import Solver

    s = Solver()
    return (f"solver {s.method} (rtol {s.rtol:g}, atol {s.atol:g}), {s.sample_rate:g} samples per unit time; "
            "Mean(|a|) is the time average of |a| over the transit window [0, T] and Max(|a|) its largest sample")


def _at_paper_speed(ctx: Context) -> bool:
    return abs(ctx.params.transit.speed - PAPER_SPEED) < 1e-12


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
    from .model.system import POINTS
    from .reference import transit_table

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
                            note=f"Acceptance (issue 4): every point within \u00b1{100 * MAX_TOL:g} % of Table 8."))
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


def design_nonlinear(ctx: Context) -> StageResult:
    """Table 6 and Fig. 15: Differential-Evolution design of the seven nonlinear absorbers on the transit.

    A cold start (no paper design in the initial population) in the box around the paper's Table 3
    nonsymmetric design (:func:`rollerbattery.design.nonlinear.search_space`), at v_T = 0.025.

    Parameters
    ----------
    ctx : Context
        The run's context (``budget.de_popsize``, ``budget.nl_generations``, ``budget.seed``).

    Returns
    -------
    StageResult
    """
    from .design.nonlinear import DESIGN_FIELDS, design_nonlinear as run_design
    from .reference import tables

    b = ctx.budget
    ck = ctx.data_path("design_nonlinear_checkpoint.npz")
    ck.unlink(missing_ok=True)
    r = None
    blocks = _design_blocks(b.nl_generations)
    for k, gen in enumerate(blocks):
        r = run_design(ctx.params, 0.025, popsize=b.de_popsize, generations=gen, seed=b.seed,
                       workers=None if isinstance(ctx.workers, int) else ctx.workers,
                       threads=ctx.workers if isinstance(ctx.workers, int) else None,
                       checkpoint=ck, resume=ck if k else None)
        ctx.progress(gen, b.nl_generations)
    d = r.to_dict()
    budget_text = (f"{b.de_popsize} members x {b.nl_generations} generations (the paper: 25 x 500), seed {b.seed}, "
                   "cold start, mutation 0.9, crossover 0.9")
    toml_path = r.write_toml(ctx.data_path("design_nonlinear.toml"))
    res = StageResult(notes=[f"Budget {b.name!r}: {budget_text}. Objective \u0393 of Eq. 9 at v_T = 0.025; every "
                             "\u0393 below is re-evaluated with the default transit solver (20 samples per unit time)."],
                      files=[ctx.rel(toml_path), ctx.rel(ck)])
    res.data = {**d, "details": r.details(), "design_file": ctx.rel(toml_path), "budget": budget_text}
    g, g6, g3, gu = d["gamma"], d["gamma_paper_nonlinear"], d["gamma_paper_linear"], d["gamma_uncontrolled"]
    rows = [Row("\u0393 (Eq. 9): ours vs the Table 6 design in our model", g6, g, 0.0, "max_rel"),
            Row("\u0393: ours vs the Table 3 nonsym linear design in our model", g3, g, 0.0, "max_rel"),
            Row("\u0393 without absorbers", None, gu),
            Row("\u0393 ratio: ours / without absorbers", None, g / gu if gu else None)]
    t6 = tables()["table6_nonlinear_absorbers_optimal_v0025"]
    cols = t6["columns"]
    for row in t6["rows"]:
        a = row[0]
        for f in DESIGN_FIELDS:
            pv = row[cols.index("zeta_pct")] if f == "zeta" else row[cols.index(f)]
            ov = d["absorbers"][a][f] * (100 if f == "zeta" else 1)
            label = "\u03b6" if f == "zeta" else f
            rows.append(Row(f"{a}: {label}", pv, ov, unit="%" if f == "zeta" else ""))
    res.tables.append(Table(
        "Table 6: optimal nonlinear absorbers (v_T = 0.025)", rows, paper_ref="Table 6",
        note=("Acceptance (issue 5): our \u0393 is no larger than that of the Table 6 design and smaller than that of "
              "the best linear design, all evaluated in our model (the paper prints no \u0393). The tunings are shown "
              f"without a tolerance: the optimum need not be unique. Design file: {ctx.rel(toml_path)}.")))
    path = ctx.figure_path("fig15_de_history.png")
    r.plot("convergence", path=path)
    res.figures.append(Figure(ctx.rel(path), "Paper Fig. 15: best \u0393 per generation over the initial best of our "
                              f"nonlinear DE run ({budget_text}).", "Fig. 15"))
    return res


ROBUST_DESIGN = "examples/designs/robust_design_0015_0035.toml"
"""Our robust nonlinear design (issue 7), shipped with the repository, found relative to the working directory."""


def operating_speed(ctx: Context) -> StageResult:
    """Beyond the paper (issue 7): speed sweep, admissible speed, robustness and mistuning of the designs.

    Designs: uncontrolled, the paper's Table 3 nonsym and Table 6 designs, our linear (nonsym) and
    nonlinear designs when their stages ran, and our robust multi-speed design when its file exists.

    Parameters
    ----------
    ctx : Context
        The run's context (``budget.sweep_step``, ``budget.mistuning_samples``, ``budget.seed``).

    Returns
    -------
    StageResult
    """
    from pathlib import Path

    from .study.admissible import admissible_speed
    from .study.mistuning import mistuning_study
    from .study.sweep import speed_sweep

    b = ctx.budget
    designs = ["none", "paper-linear-nonsym", "paper-nonlinear"]
    ours = {}
    lin = ctx.results.get("design_linear")
    if lin is not None and lin.status == "ok" and lin.data.get("nonsym", {}).get("design_file"):
        ours["ours-linear"] = ctx.out / lin.data["nonsym"]["design_file"]
    nl = ctx.results.get("design_nonlinear")
    if nl is not None and nl.status == "ok" and nl.data.get("design_file"):
        ours["ours-nonlinear"] = ctx.out / nl.data["design_file"]
    robust = Path(ROBUST_DESIGN)
    if robust.is_file():
        ours["ours-robust"] = robust
    specs = designs + [(label, _load_design(path)) for label, path in ours.items()]
    speeds = np.round(np.arange(0.005, 0.040 + 1e-9, b.sweep_step), 6)
    threads = ctx.workers if isinstance(ctx.workers, int) else None
    sw = speed_sweep(specs, speeds, ctx.params, threads=threads,
                     progress=lambda i, n: ctx.progress(i, 2 * n))
    res = StageResult(notes=[
        f"Speeds {speeds[0]:g} to {speeds[-1]:g} in steps of {b.sweep_step:g} ({len(speeds)} speeds); designs: "
        + ", ".join(sw.designs) + ". The paper studies v_T = 0.025 only: nothing here has a paper value."])
    nc = ctx.data_path("speed_sweep.nc")
    sw.to_netcdf(nc)
    res.netcdf.append(ctx.rel(nc))
    for kind, cap in (("peak", "largest Max(|a|) over the 15 points against speed"),
                      ("gamma", "Gamma (Eq. 9) against speed"),
                      ("ratio", "controlled / uncontrolled peak against speed")):
        path = ctx.figure_path(f"speed_sweep_{kind}.png")
        sw.plot(kind, path=path)
        res.figures.append(Figure(ctx.rel(path), f"Beyond the paper: {cap}, one curve per design.", None))
    g = sw.dataset["Gamma"].values
    pk = sw.peak().values
    rows = []
    for k, name in enumerate(sw.designs):
        rows.append(Row(f"{name}: Gamma at v_T = 0.025", None, float(g[k, np.argmin(abs(speeds - 0.025))])))
        rows.append(Row(f"{name}: worst Gamma over 0.015-0.035", None,
                        float(np.nanmax(g[k, (speeds >= 0.015 - 1e-9) & (speeds <= 0.035 + 1e-9)]))))
        rows.append(Row(f"{name}: largest peak |a| over the sweep", None, float(np.nanmax(pk[k]))))
    note = ("Issue 7 (robust design): the robust design is tuned for the worst Gamma over 0.015-0.035; compare its "
            "'worst Gamma' row with that of ours-nonlinear (tuned at 0.025 alone).")
    res.tables.append(Table("Operating range: Gamma and peaks of each design", rows, note=note))
    limit = float(b.admissible_limit)
    adm = admissible_speed(specs, limit, sweep=sw, params=ctx.params, threads=threads, xtol=1e-4)
    ad = adm.to_dict()
    rows = []
    for name, e in ad["designs"].items():
        rows.append(Row(f"{name}: admissible speed (Max|a| <= {limit:g} at all points)", None, e["admissible_speed"]))
        rows.append(Row(f"{name}: gain over uncontrolled", None, e["gain_speed"]))
    res.tables.append(Table("Admissible speed", rows, note=(
        "Largest speed below which Max(|a|) stays under the limit, found by a bracketing root search between the "
        "sweep's speeds (rollerbattery admissible-speed). Max(|a|) is not monotone in speed; the report gives the "
        "first crossing from below; speeds to 1e-4.")))
    path = ctx.figure_path("admissible_speed.png")
    adm.plot(path=path)
    res.figures.append(Figure(ctx.rel(path), f"Beyond the paper: admissible speeds for Max(|a|) <= {limit:g}.", None))
    ctx.progress(1, 2)
    mist = {}
    for label, spec in [("paper-nonlinear", "paper-nonlinear")] + [(k, str(v)) for k, v in ours.items()
                                                                   if k == "ours-nonlinear"]:
        m = mistuning_study(spec, samples=b.mistuning_samples, spread=0.1, seed=b.seed, params=ctx.params,
                            threads=threads)
        t = m.table()["Gamma"]
        mist[label] = t
        path = ctx.figure_path(f"mistuning_{label}.png")
        m.plot(path=path)
        res.figures.append(Figure(ctx.rel(path), f"Beyond the paper: Gamma of {b.mistuning_samples} randomly mistuned "
                                  f"copies of {label} (k, d, m each +/-10 %, uniform, seed {b.seed}).", None))
        mn = ctx.data_path(f"mistuning_{label}.nc")
        m.to_netcdf(mn)
        res.netcdf.append(ctx.rel(mn))
    rows = []
    for label, t in mist.items():
        for key in ("nominal", "median", "p5", "p95", "max", "uncontrolled", "benefit_kept_median",
                    "benefit_kept_worst"):
            if t.get(key) is not None:
                rows.append(Row(f"{label}: Gamma {key}", None, float(t[key])))
    res.tables.append(Table("Mistuning: spread of Gamma (+/-10 % on k, d, m of every absorber)", rows))
    ctx.progress(2, 2)
    res.data = {"sweep": sw.to_dict(), "admissible": ad, "mistuning": mist}
    return res


def _load_design(path) -> dict:
    from .parameters import load_absorbers

    return load_absorbers(path)


def _mean_note(r, paper) -> str:
    """The caveat under a Table 7 comparison, with the range of our/paper ratios."""
    text = ("Shown without a tolerance (known to differ, issue 4). The paper does not state its averaging window "
            "precisely (\u201ct0 and tf are the vehicle's initial and final transit times across L_eq\u201d); a longer "
            "window (the battery ringing down after the vehicle has left) would lower every mean. The peaks "
            "(Table 8), which do not depend on the window, agree (docs/model.md).")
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
    from .parameters import TABLE2_MASSES, load_absorbers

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
    from .model.system import POINTS
    from .reference import tables, transit_table

    speed = ctx.params.transit.speed
    at_paper = _at_paper_speed(ctx)
    unc = transit(ctx.params.with_absorbers(None))
    runs: list[tuple[str, str, str, object, dict | None]] = []  # (name, paper column, text, result, paper table)
    configs = [(a, col, text, ctx.params.with_absorbers(a), a) for a, col, text in TRANSIT_COLUMNS[1:]]
    ours_lin = _our_design(ctx, "design_linear", "nonsym")
    if ours_lin is not None:
        configs.append(("ours-linear-nonsym", "linear", "with our DE linear design (nonsymmetric load)",
                        ctx.params.with_absorbers(ours_lin), "paper-linear-nonsym"))
    ours_nl = _our_design(ctx, "design_nonlinear")
    if ours_nl is not None:
        configs.append(("ours-nonlinear", "nonlinear", "with our DE nonlinear design",
                        ctx.params.with_absorbers(ours_nl), "paper-nonlinear"))
    for i, (name, col, text, p, paper_key) in enumerate(configs):
        ctx.progress(i, len(configs) + 2)
        r = transit(p)
        if not r.ok:
            raise RuntimeError(f"transit {text}: {r.message}")
        runs.append((name, col, text, r, transit_table(paper_key) if at_paper else None))
    t8_notes = tables()["table8_peak_abs_acceleration_v0025"].get("notes", "")
    res = StageResult(notes=[
        f"Vehicle speed v_T = {speed:g}; {_solver_text()}. The paper's linear column is its Table 3 "
        "nonsymmetric-load design, its nonlinear column its Table 6 design, both in our model here.",
        "The controlled columns are compared without a tolerance (no issue states one); the columns 'ours / "
        "uncontrolled' and 'paper / uncontrolled' compare the reductions, which do not depend on the "
        "uncontrolled differences. "
        + ("Marked cells \u2020: the paper's controlled B1/B2 peaks repeat its A1/A2 values (paper_tables.json: "
           f"\u201c{t8_notes}\u201d)." if at_paper else "")])
    if not at_paper:
        res.notes.append(f"The paper's Tables 7-8 are at v_T = {PAPER_SPEED}: no paper column at this speed.")
    pu = transit_table("none") if at_paper else None
    for name, col, text, r, paper in runs:
        for key, ref, what in (("max", "Table 8", "peak accelerations Max(|a|)"),
                               ("mean", "Table 7", "mean accelerations Mean(|a|)")):
            rows = []
            for k, pt in enumerate(POINTS):
                ours = getattr(r, key)[k]
                pv = None if paper is None else float(paper[key][k])
                bad = key == "max" and (col, pt) in UNRELIABLE_CELLS and paper is not None
                rows.append(Row(f"{pt}: {'Max' if key == 'max' else 'Mean'}(|a|)" + (" \u2020" if bad else ""), pv, ours,
                                extra={"ours / uncontrolled": f"{ours / getattr(unc, key)[k]:.2f}",
                                       "paper / uncontrolled": "" if pv is None else f"{pv / pu[key][k]:.2f}",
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
        g_rows.append(Row(f"\u0393 {text}", None, r.gamma, extra={"ratio to uncontrolled": f"{r.gamma / unc.gamma:.3f}"}))
    res.tables.append(Table("Objective \u0393 (Eq. 9) of each transit", g_rows, extra_columns=("ratio to uncontrolled",),
                            note="The paper prints no \u0393 (only the convergence of its normalized history, Fig. 15)."))
    ctx.progress(len(configs), len(configs) + 2)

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
    ctx.progress(len(configs) + 2, len(configs) + 2)
    res.data = {"speed": speed, "gamma_uncontrolled": unc.gamma,
                **{name: {"gamma": r.gamma, "points": r.table(), "paper_column": col, "description": text,
                          "counts": r.counts} for name, col, text, r, _ in runs}}
    if ours_nl is not None:
        res.data["ours-nonlinear"]["absorbers"] = {a: v.model_dump() for a, v in ours_nl.items()}
        res.tables.append(Table("Issue 5 acceptance: \u0393 of our nonlinear design", [
            Row("\u0393 ours vs the Table 6 design in our model", by["paper-nonlinear"].gamma, by["ours-nonlinear"].gamma,
                0.0, "max_rel"),
            Row("\u0393 ours vs the best linear design in our model",
                min(r.gamma for n, c, _, r, _ in runs if c == "linear"), by["ours-nonlinear"].gamma, 0.0, "max_rel")],
            note="Paper column: \u0393 of the paper's design evaluated by us (the paper prints no \u0393)."))
    return res


_RED, _BLACK, _BLUE = "#d62728", "k", "#1f77b4"


def _plot_accel_pair(unc, ctl, points, path, label: str) -> None:
    from .model.system import POINTS
    from .plotting import _figure

    plt = _figure()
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
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_transit_cycles(r, names, path) -> None:
    from .plotting import _figure

    plt = _figure()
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
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _plot_point_summary(unc, runs, paper_unc, path) -> None:
    from .model.system import POINTS
    from .plotting import _figure

    plt = _figure()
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
    fig.savefig(path, dpi=100)
    plt.close(fig)


# -- animation ------------------------------------------------------------------------------------------
def animation(ctx: Context) -> StageResult:
    """A GIF of the transit: battery, cable, beam and cabin, uncontrolled beside controlled (Table 6 design).

    Parameters
    ----------
    ctx : Context
        The run's context (the transits are those of the transit stages).

    Returns
    -------
    StageResult
    """
    from .report_animation import animate_transits

    p0 = ctx.params.with_absorbers(None)
    p1 = ctx.params.with_absorbers("paper-nonlinear")
    path = ctx.figure_path("transit_animation.gif")
    info = animate_transits([("without absorbers", transit(p0), p0),
                             ("with the paper's Table 6 nonlinear absorbers", transit(p1), p1)],
                            path, n_frames=ctx.budget.animation_frames)
    s = info["scale"]
    res = StageResult(notes=[
        f"{info['frames']} frames at {info['fps']} frames per second over the transit window "
        f"[{info['times'][0]:g}, {info['times'][1]:.1f}], {info['size_px'][0]} x {info['size_px'][1]} pixels, "
        f"{info['bytes'] / 1e6:.2f} MB. Every displacement is magnified x{s:g}, the absorber strokes (mass "
        f"relative to its site) x{info['stroke_scale']:g}, the same in both panels; the beam is drawn "
        "schematically above C (its deflection is vertical), the cable through the sheave centres (no sheave "
        "radius is given), the absorber masses above their sites, the cabin's hanger shortened (0.35 instead of "
        "1.2). The paper has no animation."])
    res.figures.append(Figure(ctx.rel(path), (
        f"Animation of the vehicle transit at v_T = {ctx.params.transit.speed:g}, displacements magnified x{s:g}: "
        "without absorbers (left) and with the paper's Table 6 nonlinear absorbers (right). The grip lifts each "
        "sheave off the cable as it passes; the cabin hangs below the grip."), None))
    res.data = info
    return res


__all__ = ["ACCEL_FIGURES", "CYCLE_FIGURES", "FRC_FIGURES", "LAW_AMPLITUDES", "LAW_FAMILY",
           "LAW_FIGURES", "LAW_SETTINGS", "LOADS", "MAX_TOL", "MODAL_CONFIGS", "MODE_FIGURES", "PAPER_SPEED",
           "TRANSIT_COLUMNS", "UNRELIABLE_CELLS", "absorber_laws", "animation", "design_linear", "design_linear_modal",
           "fmt_g", "frc", "inputs", "law_absorber", "modal", "transit", "transit_controlled", "transit_uncontrolled"]
