"""The nonlinear design stage: Differential Evolution of the seven nonlinear absorbers on the transit
(Table 6, Fig. 15)."""

from __future__ import annotations

from ..runner import Context
from ..tables import Figure, Row, StageResult, Table
from .linear_design import design_blocks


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
    from ...design.nonlinear import DESIGN_FIELDS, design_nonlinear as run_design
    from ...reference import tables

    b = ctx.budget
    ck = ctx.data_path("design_nonlinear_checkpoint.npz")
    ck.unlink(missing_ok=True)
    r = None
    blocks = design_blocks(b.nl_generations)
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
        note=("Acceptance: our \u0393 is no larger than that of the Table 6 design and smaller than that of the best "
              "linear design, all evaluated in our model (tolerance 0, one-sided: a design found by minimizing \u0393 "
              "should not be worse than the paper's optimum, and the paper's point is that nonlinear absorbers beat "
              "the linear ones; the paper prints no \u0393). The tunings are shown "
              f"without a tolerance: the optimum need not be unique. Design file: {ctx.rel(toml_path)}.")))
    path = ctx.figure_path("fig15_de_history.png")
    r.plot("convergence", path=path)
    res.figures.append(Figure(ctx.rel(path), "Paper Fig. 15: best \u0393 per generation over the initial best of our "
                              f"nonlinear DE run ({budget_text}).", "Fig. 15"))
    return res


__all__ = ["design_nonlinear"]
