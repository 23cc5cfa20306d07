"""The linear design stages: Differential Evolution of the seven linear absorbers (Table 3, Fig. 14) and
the modes of the battery with our designs beside Tables 4 and 5."""

from __future__ import annotations

import math

import numpy as np

from ...graphics import pyplot, save
from ...parameters import ABSORBER_NAMES, Absorber, absorbers_to_toml, preset
from ..runner import Context
from ..tables import Figure, Row, StageResult, Table
from .frc import LOAD_TEXT, LOADS, frequencies
from .modal import mode_table


def design_blocks(generations: int) -> list[int]:
    """Cumulative generation counts at which a design stage reports progress (about 20 blocks).

    Parameters
    ----------
    generations : int
        Generations of the whole design.

    Returns
    -------
    list of int
        Increasing counts ending at ``generations``; the design resumes from a checkpoint at each.
    """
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
    from ...design.evolution import evolve
    from ...design.linear import DE_DEFAULTS, battery_bounds, param_names
    from ...design.objectives import LinearAbsorberProblem
    from ...reference import tables

    b = ctx.budget
    freqs = frequencies(ctx)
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
        for k, gen in enumerate(design_blocks(b.de_generations)):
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
            note=("Acceptance: our \u039b is no larger than the Table 3 design's \u039b in our model (tolerance 0, one-sided: "
                  "the DE minimizes \u039b over a box that contains the Table 3 design, so a larger \u039b would mean the "
                  "search missed a design it could reach; "
                  "the paper prints no \u039b, so the paper column of that row is Table 3 evaluated by us). The tunings are "
                  f"compared without a tolerance: the optimum need not be unique. Design file: {ctx.rel(toml_path)}.")))
    path = ctx.figure_path("fig14_de_history.png")
    _plot_histories(histories, path)
    res.figures.append(Figure(ctx.rel(path), "Paper Fig. 14: normalized objective \u039b/\u039b\u2080 vs generation of our DE "
                              f"runs ({budget_text}), skew-symmetric (top) and nonsymmetric (bottom) load.", "Fig. 14"))
    return res


def _plot_histories(histories: dict[str, np.ndarray], path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(len(histories), 1, figsize=(6.0, 2.4 * len(histories)), sharex=True, squeeze=False)
    for ax, (load, h) in zip(axes[:, 0], histories.items()):
        ax.plot(np.arange(len(h)), h, color="k", lw=1.2)
        ax.set_ylabel("\u039b / \u039b\u2080", fontsize=9)
        ax.set_title(f"{LOAD_TEXT[load]} load", fontsize=9)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("generation", fontsize=9)
    fig.tight_layout()
    save(fig, path)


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
    from ...linear.modal import modal_analysis
    from ...model.system import System
    from ...reference import modal_table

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
        table, rows = mode_table(result, modal_table(pre), f"{ref} analog: modes with our {LOAD_TEXT[load]}-load design",
                                 ref, None, None, f"Paper column: {ref} (the paper's Table 3 design).")
        res.tables.append(table)
        res.data[load] = {"modes": rows}
    ctx.progress(len(LOADS), len(LOADS))
    return res


__all__ = ["design_blocks", "design_linear", "design_linear_modal"]
