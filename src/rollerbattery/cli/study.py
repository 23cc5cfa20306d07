"""Commands of the operating-speed study: ``rollerbattery sweep | admissible-speed | mistuning``.

The library (:mod:`rollerbattery.study`) validates every value and names the parameter in its message
(``samples = 0: allowed range is [1, 100000]``); these commands print it with the flag instead
(``--samples 0: ...``) and exit 2. A failed transit exits 1 after the output.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Optional

import typer

from ..study.defaults import DEFAULT_DESIGNS, DEFAULT_GRID, DEFAULT_SPEEDS, MAX_SAMPLES
from .common import EXIT_FAILED, JsonOpt, ParamsOpt, dask_client, fail, load_params, one_blas_thread, refused

__all__ = ["sweep_cmd", "admissible_cmd", "mistuning_cmd", "UNITS"]

UNITS: tuple[str, ...] = ("nondim", "si")
"""Units of ``--limit``: nondimensional (L_b omega_c^2) or m/s^2 (with the three scales)."""

_STUDY_FLAGS = {name: "--" + name.replace("_", "-") for name in
                ("speeds", "points", "threads", "limit", "xtol", "probe_margin", "samples", "seed", "speed",
                 "distribution", "beam_length", "bending_stiffness", "mass_per_length")}
_STUDY_FLAGS.update({"designs": "--absorbers", "solver rtol": "--rtol"})
"""Library parameter -> flag of the study commands."""

_ThreadsOpt = Annotated[Optional[int], typer.Option("--threads", help="worker threads (>= 1; default: CPU count)")]
_RtolOpt = Annotated[float, typer.Option("--rtol", help="relative tolerance of the transit integrator, (0, 1)")]
_PointsOpt = Annotated[Optional[str], typer.Option(
    "--points", help="comma list of points for the peak (P1..P8, A1..A4, B1, B2, C; default all 15)")]


def _common(params: Optional[Path], rtol: float):
    """Parameters and solver of a study command (exits 2 on bad input)."""
    one_blas_thread()
    p = load_params(params)
    from ..transit.simulate import Solver

    with refused(_STUDY_FLAGS):
        solver = Solver(rtol=rtol)
    return p, solver


def _fmt(x) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.4g}"


def sweep_cmd(
    speeds: Annotated[str, typer.Option(
        "--speeds", help="START:STOP:STEP (STOP included) or a comma list, nondimensional v_T in (0, 1]")
    ] = DEFAULT_SPEEDS,
    absorbers: Annotated[str, typer.Option(
        "--absorbers", help="comma list: none, paper-linear-skew, paper-linear-nonsym, paper-nonlinear, FILE.toml")
    ] = DEFAULT_DESIGNS,
    out: Annotated[Optional[Path], typer.Option("--out", help="netCDF file for the sweep (xarray Dataset)")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="directory for the figures")] = None,
    points: _PointsOpt = None,
    as_json: JsonOpt = False,
    threads: _ThreadsOpt = None,
    rtol: _RtolOpt = 4e-3,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="dask.distributed scheduler address, e.g. tcp://HOST:8786 (instead of local threads)")] = None,
    params: ParamsOpt = None,
) -> None:
    """Transit of several absorber designs over a range of speeds: peak Max|a| and Gamma per design and speed."""
    p, solver = _common(params, rtol)
    from ..study.admissible import check_points
    from ..study.designs import check_threads, resolve_designs
    from ..study.sweep import parse_speeds, speed_sweep

    with refused(_STUDY_FLAGS):  # refuse everything before connecting to a scheduler
        v = parse_speeds(speeds)
        designs = resolve_designs(absorbers)
        pts = check_points(points)
        check_threads(threads)
    client = dask_client(scheduler)
    try:
        with refused(_STUDY_FLAGS):
            res = speed_sweep(designs, v, p, solver, threads, client=client)
    finally:
        if client is not None:
            client.close()
    if out is not None:
        res.to_netcdf(out)
    if plot is not None:
        plot.mkdir(parents=True, exist_ok=True)
        res.plot("summary", pts, path=plot / "sweep_summary.png")
        res.plot("peak", pts, path=plot / "sweep_peak.png")
        res.plot("gamma", pts, path=plot / "sweep_gamma.png")
        if "none" in res.designs and len(res.designs) > 1:
            res.plot("ratio", pts, path=plot / "sweep_ratio.png")
    if as_json:
        typer.echo(json.dumps(res.to_dict(), indent=1))
    else:
        from rich.console import Console
        from rich.table import Table

        where = "all points" if pts is None else ",".join(pts)
        tab = Table(title=f"Speed sweep: peak Max|a| ({where}) and Gamma (Eq. 9)")
        tab.add_column("v_T", justify="right")
        has_ref = "none" in res.designs
        for name in res.designs:
            tab.add_column(f"{name}\npeak", justify="right")
            tab.add_column("Gamma", justify="right")
            if has_ref and name != "none":
                tab.add_column("ratio\npeak/Gamma", justify="right")
        ratio = res.ratio(points=pts) if has_ref else None
        for j, row in enumerate(res.table(pts)):
            cells = [f"{row['speed']:g}"]
            for k, name in enumerate(res.designs):
                r = row[name]
                cells += [_fmt(r["peak"]) + ("" if r["status"] == 0 else " !"), _fmt(r["gamma"])]
                if ratio is not None and name != "none":
                    cells.append(f"{_fmt(float(ratio['peak_ratio'].values[k, j]))}/"
                                 f"{_fmt(float(ratio['gamma_ratio'].values[k, j]))}")
            tab.add_row(*cells)
        Console(width=200).print(tab)
        nf = int((res.dataset["status"].values != 0).sum())
        typer.echo(f"{len(res.designs)} designs x {len(v)} speeds in {res.dataset.attrs['wall_s']:.1f} s"
                   + (f"; {nf} failed transits (marked !)" if nf else ""))
        if out is not None:
            typer.echo(f"wrote {out}")
    if not res.ok:
        raise typer.Exit(EXIT_FAILED)


def admissible_cmd(
    limit: Annotated[float, typer.Option("--limit", help="acceleration limit on Max|a| (> 0; see --units)")],
    units: Annotated[str, typer.Option(
        "--units", help="nondim (units of L_b omega_c^2) | si (m/s^2; needs the three scales)")] = "nondim",
    beam_length: Annotated[Optional[float], typer.Option("--beam-length", help="L_b (m), for --units si")] = None,
    bending_stiffness: Annotated[Optional[float], typer.Option(
        "--bending-stiffness", help="E_b I_b (N m^2), for --units si")] = None,
    mass_per_length: Annotated[Optional[float], typer.Option(
        "--mass-per-length", help="rho A_b (kg/m), for --units si")] = None,
    points: _PointsOpt = None,
    absorbers: Annotated[str, typer.Option(
        "--absorbers", help="comma list of designs (none is added as the reference)")] = DEFAULT_DESIGNS,
    speeds: Annotated[str, typer.Option(
        "--speeds", help="coarse grid bracketing the crossings: START:STOP:STEP or a comma list (>= 2 speeds)")
    ] = DEFAULT_GRID,
    xtol: Annotated[float, typer.Option("--xtol", help="speed tolerance of the root search (> 0)")] = 1e-6,
    probe_margin: Annotated[float, typer.Option(
        "--probe-margin", help="probe grid maxima within this fraction under the limit for excursions "
                               "between grid speeds, [0, 1); 0: off")] = 0.1,
    out: Annotated[Optional[Path], typer.Option("--out", help="netCDF file (coarse sweep + admissible speeds)")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="directory for the figure")] = None,
    as_json: JsonOpt = False,
    threads: _ThreadsOpt = None,
    rtol: _RtolOpt = 4e-3,
    params: ParamsOpt = None,
) -> None:
    """Largest speed at which each design keeps Max|a| under a limit (root search), and its gain over none."""
    p, solver = _common(params, rtol)
    # --units chooses how the limit reaches the library (which takes it nondimensional): this command's choice
    if units not in UNITS:
        fail(f"--units {units!r}: allowed values are {', '.join(UNITS)}")
    scales = None
    given = {"--beam-length": beam_length, "--bending-stiffness": bending_stiffness,
             "--mass-per-length": mass_per_length}
    if units == "si" or any(x is not None for x in given.values()):
        missing = [k for k, x in given.items() if x is None]
        if missing:
            fail(f"{', '.join(missing)}: needed with --units si (or with the other scales); "
                 "allowed range: > 0, finite")
        from ..units import Scales

        with refused(_STUDY_FLAGS, errors=(TypeError, ValueError)):
            scales = Scales(beam_length, bending_stiffness, mass_per_length)
    limit_nd = float(scales.from_si(limit, "acceleration")) if units == "si" else float(limit)
    from ..study.admissible import admissible_speed

    with refused(_STUDY_FLAGS, given={"limit": f"{limit}"}):
        res = admissible_speed(absorbers, limit_nd, points, speeds, p, solver, threads, xtol, scales,
                               probe_margin=probe_margin)
    if out is not None:
        res.to_netcdf(out)
    if plot is not None:
        plot.mkdir(parents=True, exist_ok=True)
        res.plot(path=plot / "admissible_speed.png")
    d = res.to_dict()
    if as_json:
        typer.echo(json.dumps(d, indent=1))
    else:
        from rich.console import Console
        from rich.table import Table

        lim = f"{limit_nd:.4g}" + (f" ({limit:g} m/s^2)" if units == "si" else "")
        tab = Table(title=f"Admissible speed: Max|a| <= {lim} at {', '.join(d['points']) if points else 'all points'}")
        for c in ["design", "v_adm", "gain", "ratio"] + (["v_adm m/s"] if scales else []) + ["admissible intervals",
                                                                                              "status"]:
            tab.add_column(c, justify="left" if c in ("design", "status", "admissible intervals") else "right")
        for name, r in d["designs"].items():
            cells = [name, _fmt(r["admissible_speed"]) + ("" if r["bounded"] else " (>=)"), _fmt(r["gain_speed"]),
                     _fmt(r["gain_ratio"])]
            if scales:
                cells.append(_fmt(r["admissible_speed_si"]))
            cells += [" ".join(f"[{a:.5g}, {b:.5g}]" for a, b in r["intervals"]) or "-", r["status"]]
            tab.add_row(*cells)
        Console(width=200).print(tab)
        if out is not None:
            typer.echo(f"wrote {out}")
    if not res.sweep.ok:
        raise typer.Exit(EXIT_FAILED)


def mistuning_cmd(
    absorbers: Annotated[str, typer.Option(
        "--absorbers", help="design: paper-linear-skew | paper-linear-nonsym | paper-nonlinear | FILE.toml")
    ] = "paper-nonlinear",
    samples: Annotated[int, typer.Option("--samples", help=f"number of random samples N (1..{MAX_SAMPLES})")] = 64,
    spread: Annotated[float, typer.Option(
        "--spread", help="fractional error of k, d and m: half-width (uniform) or sd (normal), 0.1 = +/-10 %")] = 0.1,
    stiffness_spread: Annotated[Optional[float], typer.Option("--stiffness-spread", help="override for k")] = None,
    damping_spread: Annotated[Optional[float], typer.Option("--damping-spread", help="override for d")] = None,
    mass_spread: Annotated[Optional[float], typer.Option("--mass-spread", help="override for m")] = None,
    distribution: Annotated[str, typer.Option("--distribution", help="uniform | normal (draws clipped at 3 sd)")
                            ] = "uniform",
    seed: Annotated[int, typer.Option("--seed", help="random seed (>= 0; same seed, same samples and result)")] = 0,
    speed: Annotated[Optional[float], typer.Option("--speed", help="vehicle speed v_T, (0, 1] (default 0.025)")
                     ] = None,
    points: _PointsOpt = None,
    out: Annotated[Optional[Path], typer.Option("--out", help="netCDF file (samples and outcomes)")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="directory for the figure")] = None,
    as_json: JsonOpt = False,
    threads: _ThreadsOpt = None,
    rtol: _RtolOpt = 4e-3,
    params: ParamsOpt = None,
) -> None:
    """Spread of Gamma and of the peak accelerations when the absorbers' k, d and m deviate randomly."""
    p, solver = _common(params, rtol)
    sp = {"stiffness": spread, "damping": spread, "mass": spread}
    flags = {**_STUDY_FLAGS, "design": "--absorbers"}
    for q, val in (("stiffness", stiffness_spread), ("damping", damping_spread), ("mass", mass_spread)):
        flags[f"spread[{q!r}]"] = "--spread" if val is None else f"--{q}-spread"  # the option the user gave
        if val is not None:
            sp[q] = val
    from ..study.mistuning import mistuning_study

    with refused(flags):
        res = mistuning_study(absorbers, samples, sp, seed, speed, p, solver, threads, distribution, points)
    if out is not None:
        res.to_netcdf(out)
    if plot is not None:
        plot.mkdir(parents=True, exist_ok=True)
        res.plot(path=plot / "mistuning.png")
    d = res.to_dict()
    if as_json:
        typer.echo(json.dumps(d, indent=1))
    else:
        from rich.console import Console
        from rich.table import Table

        a = res.dataset.attrs
        tab = Table(title=f"Mistuning of {a['design']}: {samples} samples, {a['distribution']} {a['spread_text']}, "
                          f"seed {seed}, v_T = {a['speed']:g}")
        cols = ["quantity", "failed", "nominal", "mean", "std", "min", "p5", "median", "p95", "max", "uncontrolled",
                "P(worse than unc.)", "benefit kept (median/worst)"]
        for c in cols:
            tab.add_column(c, justify="left" if c == "quantity" else "right")
        for q, s in d["table"].items():
            kept = (f"{_fmt(s.get('benefit_kept_median'))}/{_fmt(s.get('benefit_kept_worst'))}"
                    if "benefit_kept_median" in s else "-")
            tab.add_row(q, f"{s['n_failed']}/{s['n']}",
                        *[_fmt(s[k]) if s[k] is not None or k in ("uncontrolled", "mean", "std") else "failed"
                          for k in ("nominal", "mean", "std", "min", "p5", "median", "p95", "max", "uncontrolled")],
                        _fmt(s.get("fraction_worse_than_uncontrolled")), kept)
        Console(width=200).print(tab)
        nf = int((res.dataset["status"].values != 0).sum())
        typer.echo(f"wall {a['wall_s']:.1f} s; {nf} of {samples} samples failed" +
                   (" (ranked worst: counted as worse than uncontrolled, p95/max 'failed' where they fall on one; "
                    "mean and std over the successful samples)" if nf else ""))
        if out is not None:
            typer.echo(f"wrote {out}")
    if int(res.dataset.attrs["nominal_status"]) != 0 or (res.dataset["status"].values != 0).any():
        raise typer.Exit(EXIT_FAILED)
