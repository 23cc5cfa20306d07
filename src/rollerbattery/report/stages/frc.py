"""The FRC stage: acceleration frequency-response curves with the paper's Table 3 absorbers (Figs. 10-13).

It also holds the two harmonic load cases and the frequency grid, shared with the linear design stages.
"""

from __future__ import annotations

import numpy as np

from ...figures import frc_figures
from ...linear.band import DEFAULT_BAND
from ..runner import Context
from ..tables import Figure, Row, StageResult, Table

LOADS: tuple[tuple[str, str], ...] = (("skew", "paper-linear-skew"), ("nonsym", "paper-linear-nonsym"))
"""The two harmonic load cases and the paper's Table 3 design for each."""

LOAD_TEXT = {"skew": "skew-symmetric", "nonsym": "nonsymmetric"}
"""The load cases in words."""

FRC_FIGURES: dict[str, tuple[tuple[str, tuple[str, ...]], ...]] = {
    load: tuple((f.label, f.items) for f in frc_figures(load)) for load, _ in LOADS}
"""The points of the paper's FRC figures per load case (Figs. 10-13, :data:`rollerbattery.figures.FIGURES`)."""

FREQ_BAND: tuple[float, float] = DEFAULT_BAND
"""Frequency band of the FRCs and of the linear design objective, cycles per unit time (that of the
``frc`` and ``design-linear`` commands, :data:`rollerbattery.linear.band.DEFAULT_BAND`)."""


def frequencies(ctx: Context) -> np.ndarray:
    """The frequency grid of the FRCs and of the linear design objective: ``budget.frc_points`` on :data:`FREQ_BAND`.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    ndarray
    """
    return np.linspace(FREQ_BAND[0], FREQ_BAND[1], int(ctx.budget.frc_points))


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
    from ...design.objectives import frc_objective
    from ...linear.frc import DEFAULT_FORCE, frequency_response, roller_load
    from ...model.system import System

    freqs = frequencies(ctx)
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


__all__ = ["FREQ_BAND", "FRC_FIGURES", "LOADS", "LOAD_TEXT", "frc", "frequencies"]
