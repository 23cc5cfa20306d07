"""The operating-speed stage, beyond the paper: speed sweep, admissible speed and mistuning of the designs
(docs/model.md, "Operating speeds and the robust design")."""

from __future__ import annotations

import numpy as np

from ..runner import Context
from ..tables import Figure, Row, StageResult, Table

ROBUST_DESIGN = "robust_design_0015_0035.toml"
"""Our robust nonlinear design (max over 0.015-0.035 of Gamma / Gamma_uncontrolled), shipped as package data
(``rollerbattery/data/designs/``)."""


def operating_speed(ctx: Context) -> StageResult:
    """Beyond the paper: speed sweep, admissible speed, robustness and mistuning of the designs.

    The study of docs/model.md, "Operating speeds and the robust design".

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
    from ...study.admissible import admissible_speed
    from ...study.mistuning import mistuning_study
    from ...study.sweep import speed_sweep

    b = ctx.budget
    designs = ["none", "paper-linear-nonsym", "paper-nonlinear"]
    ours = {}
    lin = ctx.results.get("design_linear")
    if lin is not None and lin.status == "ok" and lin.data.get("nonsym", {}).get("design_file"):
        ours["ours-linear"] = ctx.out / lin.data["nonsym"]["design_file"]
    nl = ctx.results.get("design_nonlinear")
    if nl is not None and nl.status == "ok" and nl.data.get("design_file"):
        ours["ours-nonlinear"] = ctx.out / nl.data["design_file"]
    from importlib import resources

    robust = resources.files("rollerbattery.data").joinpath("designs", ROBUST_DESIGN)
    if robust.is_file():
        ours["ours-robust"] = str(robust)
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
    note = ("The robust design is tuned for the worst Gamma / Gamma_uncontrolled over 0.015-0.035; compare its "
            "'worst Gamma' row with that of ours-nonlinear (tuned at 0.025 alone).")
    res.tables.append(Table("Operating range: Gamma and peaks of each design", rows, note=note))
    # Gamma grows like 1/v_T (the transit lasts 2.823/v_T), so designs are compared at each speed with
    # doing nothing there: Gamma / Gamma_uncontrolled
    if "none" in sw.designs:
        ratio = sw.ratio()["gamma_ratio"].values
        band = np.flatnonzero((speeds >= 0.015 - 1e-9) & (speeds <= 0.035 + 1e-9))
        cols = tuple(f"v_T = {speeds[j]:g}" for j in band)
        rows, worse = [], []
        for k, name in enumerate(sw.designs):
            if name == "none":
                continue
            r = ratio[k, band]
            rows.append(Row(f"{name}: worst Gamma / Gamma_uncontrolled over 0.015-0.035", None, float(np.nanmax(r)),
                            extra={c: float(x) for c, x in zip(cols, r)}))
            bad = [f"{speeds[j]:g}" for j, x in zip(band, r) if not x < 1]
            if bad:
                worse.append(f"{name} at v_T = {', '.join(bad)}")
        note = ("Ratio < 1: better than no absorbers at that speed. " +
                ("Worse than no absorbers (ratio >= 1): " + "; ".join(worse) + "." if worse else
                 "Every design is better than no absorbers at every speed shown."))
        res.tables.append(Table("Operating range: Gamma / Gamma_uncontrolled at each speed", rows, note=note,
                                extra_columns=cols))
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
        rows.append(Row(f"{label}: failed samples (of {t['n']})", None, float(t["n_failed"])))
        rows.append(Row(f"{label}: fraction worse than uncontrolled (failures count as worse)", None,
                        float(t["fraction_worse_than_uncontrolled"])))
        for key in ("nominal", "median", "p5", "p95", "max", "uncontrolled", "benefit_kept_median",
                    "benefit_kept_worst"):
            if t.get(key) is not None:
                rows.append(Row(f"{label}: Gamma {key}", None, float(t[key])))
            elif key in ("p95", "max", "benefit_kept_worst"):
                rows.append(Row(f"{label}: Gamma {key} (falls on a failed sample)", None, None))
    res.tables.append(Table("Mistuning: spread of Gamma (+/-10 % on k, d, m of every absorber)", rows))
    ctx.progress(2, 2)
    res.data = {"sweep": sw.to_dict(), "admissible": ad, "mistuning": mist}
    return res


def _load_design(path) -> dict:
    from ...parameters import load_absorbers

    return load_absorbers(path)


__all__ = ["ROBUST_DESIGN", "operating_speed"]
