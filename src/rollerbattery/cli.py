"""Command-line interface: ``rollerbattery <command> --help``."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated, Optional

import typer

from . import parameters as _params

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Dynamics of ropeway roller batteries and design of their vibration absorbers.")

ParamsOpt = Annotated[Optional[Path], typer.Option("--params", help="TOML file laid over the default parameters.")]
AbsorbersOpt = Annotated[str, typer.Option(
    "--absorbers", help="none | paper-linear-skew | paper-linear-nonsym | paper-nonlinear | FILE.toml")]


def _fail(msg: str, code: int = 2) -> None:
    typer.echo(msg, err=True)
    raise typer.Exit(code)


def _load(params: Path | None, absorbers: str | None):
    try:
        p = _params.load(params)
        if absorbers is not None:
            p = p.with_absorbers(absorbers)
        return p
    except _params.ParameterError as exc:
        _fail(str(exc))

def _dask_client(scheduler: str | None, timeout: float = 15.0):
    """A ``dask.distributed.Client`` for ``--scheduler ADDR`` (None without it); exit 2 when it cannot connect."""
    if scheduler is None:
        return None
    try:
        from dask.distributed import Client
    except ImportError:
        _fail("--scheduler needs dask.distributed (pip install 'rollerbattery[dask]')")
    try:
        return Client(scheduler, timeout=timeout)
    except Exception as exc:  # noqa: BLE001 - any connection failure
        _fail(f"--scheduler {scheduler}: cannot connect ({type(exc).__name__}: {exc})")


def _check_de_options(generations: int, popsize: int, mutation: float, recombination: float,
                      workers: int | None, scheduler: str | None, checkpoint: Path | None,
                      resume: Path | None) -> None:
    """Refuse out-of-range Differential-Evolution options (exit 2, naming the option and its range)."""
    if generations < 0:
        _fail(f"--generations {generations}: must be >= 0")
    if popsize < 5:
        _fail(f"--popsize {popsize}: must be >= 5")
    if not 0 < mutation <= 2:
        _fail(f"--mutation {mutation}: allowed range (0, 2]")
    if not 0 <= recombination <= 1:
        _fail(f"--recombination {recombination}: allowed range [0, 1]")
    if workers is not None and scheduler is not None:
        _fail("give at most one of --workers N and --scheduler ADDR")
    if workers is not None and workers < 1:
        _fail(f"--workers {workers}: must be >= 1")
    for opt, path in (("--checkpoint", checkpoint), ("--resume", resume)):
        if path is not None and path.suffix.lower() not in (".npz", ".json"):
            _fail(f"{opt} {path}: the file must end in .npz or .json")


@app.command("params")
def params_cmd(params: ParamsOpt = None) -> None:
    """Print the parameter set (defaults, or FILE laid over them) as TOML."""
    typer.echo(_load(params, None).to_toml(), nl=False)


@app.command()
def modal(
    absorbers: AbsorbersOpt = "none",
    modes: Annotated[Optional[int], typer.Option("--modes", help="number of modes (default 9, or 16 with absorbers)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="directory for mode-shape figures (Figs. 5-7)")] = None,
    out: Annotated[Optional[Path], typer.Option("--out", help="netCDF file for the modal result")] = None,
    params: ParamsOpt = None,
) -> None:
    """Natural frequencies, damping ratios and mode shapes beside the paper's Tables 1, 4, 5."""
    t0 = time.perf_counter()
    n = modes if modes is not None else (9 if absorbers == "none" else 16)
    from .report import modal_report

    try:
        result, system, rows, table = modal_report(absorbers, n, params)
    except _params.ParameterError as exc:
        _fail(str(exc))
    except ValueError as exc:  # accepted values the eigen-solver cannot handle (numpy's LinAlgError included)
        _fail(f"modal analysis failed: {exc}", code=1)
    if out is not None:
        result.to_netcdf(out)
    if plot is not None:
        plot.mkdir(parents=True, exist_ok=True)
        for m in (1, 2, 8):
            if m <= result.n_modes:
                result.plot(modes=(m,), system=system, path=plot / f"mode{m}.png")
    if as_json:
        d = result.to_dict()
        for mode in d["modes"]:
            mode.pop("shape")
        d["paper_table"] = table
        d["comparison"] = rows
        d["wall_s"] = time.perf_counter() - t0
        d = json.loads(json.dumps(d), parse_constant=lambda _: None)  # NaN (e.g. an overdamped mode's) as null
        typer.echo(json.dumps(d, indent=1))
        return
    from rich.console import Console
    from rich.table import Table

    dom = result.dominant()
    tab = Table(title=f"Modes, absorbers: {absorbers}" + (f" (paper: {table})" if table else ""))
    for c in ("mode", "f", "f paper", "diff", "zeta %", "zeta % paper", "diff pp", "modal mass", "dominant"):
        tab.add_column(c, justify="right")
    for k, row in enumerate(rows):
        fp = row.get("f_paper")
        tab.add_row(str(k + 1), f"{row['f']:.4f}", "" if fp is None else f"{fp:.3f}",
                    "" if fp is None else f"{100 * row['f_rel_diff']:+.1f} %", f"{100 * row['zeta']:.2f}",
                    "" if fp is None else f"{100 * row['zeta_paper']:.2f}",
                    "" if fp is None else f"{row['zeta_diff_pp']:+.2f}", f"{result.modal_mass[k]:.3g}", dom[k])
    Console(width=130).print(tab)
    typer.echo("modal mass: max-normalized shapes (the paper's normalization is unknown; not compared)")


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option("--out", help="output directory")] = Path("results"),
    budget: Annotated[str, typer.Option("--budget", help="quick (reduced DE budgets) | full (the paper's)")] = "quick",
    workers: Annotated[Optional[int], typer.Option("--workers", help="processes for the design populations (-1: one per CPU)")] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="dask.distributed scheduler address, e.g. tcp://host:8786")] = None,
    params: ParamsOpt = None,
) -> None:
    """Recompute the paper's study into OUT/index.html (the report), results.json, netCDF and figures."""
    # many small dense problems (74 x 74 eigen-decompositions per DE member): a multithreaded BLAS is
    # 2-3x slower on a loaded machine and oversubscribes the cores with --workers
    _one_blas_thread()
    from .report import BUDGETS, run_reproduction

    if budget not in BUDGETS:
        _fail(f"--budget {budget!r}: allowed values are {', '.join(BUDGETS)}")
    if workers is not None and scheduler is not None:
        _fail("--workers and --scheduler are exclusive")
    if workers is not None and workers < 1 and workers != -1:
        _fail(f"--workers {workers}: give a positive number of processes or -1")
    _load(params, None)  # refuse a bad file before any work
    t0 = time.perf_counter()
    client = _dask_client(scheduler, timeout=30)
    try:
        doc = run_reproduction(out, BUDGETS[budget], params=params, workers=client if client is not None else workers,
                               progress=True)
    finally:
        if client is not None:
            client.close()
    failed = [n for n, st in doc["stages"].items() if st["status"] == "failed"]
    pending = [n for n, st in doc["stages"].items() if st["status"] == "pending"]
    typer.echo(f"wrote {out}/index.html (open it in a browser), results.json, summary.md, data/, figures/ "
               f"in {time.perf_counter() - t0:.1f} s; pending stages: {', '.join(pending) or 'none'}")
    if failed:
        _fail(f"stages failed: {', '.join(failed)} (tracebacks in {out}/index.html and results.json)", code=1)


# -- issue 3: frequency-response curves and linear absorber design -----------------------------------
_LOADS = ("skew", "nonsym")
_OBJECTIVES = ("area", "peak", "h2")


def _one_blas_thread() -> None:
    """One BLAS thread per process unless the user set it (small eigenproblems; before numpy is imported)."""
    import os

    if "numpy" not in sys.modules:
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(var, "1")


@app.command()
def frc(
    load: Annotated[str, typer.Option("--load", help="roller-force distribution: skew | nonsym")],
    absorbers: Annotated[Optional[str], typer.Option(
        "--absorbers", help="none | paper-linear-skew | paper-linear-nonsym | paper-nonlinear | FILE.toml "
                            "(default: the paper's Table 3 design for --load)")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="netCDF file for the controlled FRCs (the uncontrolled go to <stem>_uncontrolled.nc)")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="directory for controlled-vs-uncontrolled figures (paper Figs. 10-13)")] = None,
    n_freqs: Annotated[int, typer.Option("--n-freqs", help="frequency grid points on the --band, 3..200000")] = 1001,
    band: Annotated[Optional[str], typer.Option(
        "--band", help="frequency band F0,F1 of the FRCs and of Lambda (Eq. 8), cycles per unit time, "
                       "0 < F0 < F1 (default 0.02,0.40)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
    params: ParamsOpt = None,
) -> None:
    """Acceleration FRCs of the 15 points under harmonic roller forces, controlled vs uncontrolled.

    The grid is --n-freqs uniform points on --band F0,F1 (default 1001 on 0.02,0.40); the objectives
    (area = Lambda of Eq. 8, peak, h2) are evaluated on it.
    """
    _one_blas_thread()
    t0 = time.perf_counter()
    if load not in _LOADS:
        _fail(f"--load {load!r}: allowed values are {', '.join(_LOADS)}")
    if not 3 <= n_freqs <= 200_000:
        _fail(f"--n-freqs {n_freqs}: allowed range 3..200000")
    from .design.console import print_frc_summary
    from .design.objectives import frc_objective
    from .figures import frc_figures
    from .linear.frc import DEFAULT_BAND, FrequencyBandError, battery_frcs, parse_band

    try:
        f_band = DEFAULT_BAND if band is None else parse_band(band)
    except FrequencyBandError as exc:
        _fail(f"--band {band}: {exc.requirement}")

    spec = absorbers if absorbers is not None else f"paper-linear-{load}"
    p = _load(params, None)
    try:
        ctrl, unc = battery_frcs(p, spec, load, band=f_band, n_freqs=n_freqs)
    except _params.ParameterError as exc:
        _fail(str(exc))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        ctrl.to_netcdf(out)
        unc.to_netcdf(out.with_name(f"{out.stem}_uncontrolled{out.suffix or '.nc'}"))
    figures = []
    if plot is not None:
        from .linear.plotting import plot_frc

        plot.mkdir(parents=True, exist_ok=True)
        for f in frc_figures(load):
            fig, pts = f.slug, f.items
            path = plot / f"{fig}_{load}_{'_'.join(pts)}.png"
            plot_frc(ctrl, points=pts, reference=unc, path=path, ncols=1)
            figures.append(str(path))
        path = plot / f"frc_{load}_all_points.png"
        plot_frc(ctrl, reference=unc, path=path)
        figures.append(str(path))
    peaks = {k: {n: {"f": f, "amplitude": a} for n, (f, a) in r.peaks("acceleration").items()}
             for k, r in (("c", ctrl), ("u", unc))}
    summary = {"load": load, "absorbers": spec, "n_freqs": n_freqs, "band": [float(v) for v in f_band],
               "objective": {k: frc_objective(ctrl, k) for k in _OBJECTIVES},
               "objective_uncontrolled": {k: frc_objective(unc, k) for k in _OBJECTIVES},
               "peaks": peaks["c"], "peaks_uncontrolled": peaks["u"], "figures": figures,
               "out": None if out is None else str(out), "wall_s": time.perf_counter() - t0}
    if as_json:
        typer.echo(json.dumps(summary, indent=1))
    else:
        print_frc_summary(summary)


@app.command("design-linear")
def design_linear(
    load: Annotated[Optional[str], typer.Option("--load", help="battery load case: skew | nonsym")] = None,
    structure: Annotated[Optional[Path], typer.Option(
        "--structure", help="linear structure TOML file (see examples/tmd_one_dof.toml) instead of the battery")] = None,
    objective: Annotated[Optional[str], typer.Option(
        "--objective", help="area (paper Eq. 8) | peak | h2 (default: area, or the structure file's)")] = None,
    generations: Annotated[int, typer.Option("--generations", help="DE generations")] = 350,
    popsize: Annotated[int, typer.Option("--popsize", help="DE population size (total members, >= 5)")] = 25,
    mutation: Annotated[float, typer.Option("--mutation", help="DE differential weight, (0, 2]")] = 0.9,
    recombination: Annotated[float, typer.Option("--recombination", help="DE crossover rate, [0, 1]")] = 0.9,
    seed: Annotated[int, typer.Option("--seed", help="random seed (same seed, same design)")] = 1,
    workers: Annotated[Optional[int], typer.Option("--workers", help="local worker processes (>= 1)")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="dask.distributed scheduler address, e.g. tcp://HOST:8786")] = None,
    checkpoint: Annotated[Optional[Path], typer.Option(
        "--checkpoint", help="checkpoint file (.npz or .json), rewritten every generation")] = None,
    resume: Annotated[Optional[Path], typer.Option(
        "--resume", help="continue a run from its checkpoint (and keep checkpointing into it)")] = None,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="design TOML file (accepted by --absorbers FILE.toml)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the result as JSON (tables go to stderr)")] = False,
    progress: Annotated[Optional[bool], typer.Option(
        "--progress/--no-progress", help="progress bar on stderr (default: when stderr is a terminal)")] = None,
    band: Annotated[Optional[str], typer.Option(
        "--band", help="battery: frequency band F0,F1 of the objective (Lambda, Eq. 8), cycles per unit time, "
                       "0 < F0 < F1, 1001 points (default 0.02,0.40)")] = None,
    bounds: Annotated[Optional[Path], typer.Option(
        "--bounds", help="battery: TOML file of DE bounds per absorber, e.g. [A1] f = [0.05, 0.19] "
                         "(0 < lo < hi < 100), zeta = [0.003, 0.07] (fraction, 0 <= lo < hi < 10); absorbers and "
                         "keys left out keep the defaults (f: A 0.05-0.19, B 0.05-0.33, C 0.25-0.33; "
                         "zeta 0.003-0.07)")] = None,
    params: ParamsOpt = None,
) -> None:
    """Tune the linear absorbers by Differential Evolution (paper Table 3), for the battery or any structure.

    Battery (--load): the objective is evaluated on 1001 points of --band F0,F1 (default 0.02,0.40), for the
    DE, the paper's Table 3 design and the uncontrolled battery alike; the DE bounds are MODEL_NOTES
    section 5 item 22 with the B range widened to 0.33, replaced per absorber by --bounds FILE.toml:

        [A1]
        f = [0.05, 0.19]
        zeta = [0.003, 0.07]

    A --structure file carries its own band table and absorber bounds.
    """
    _one_blas_thread()
    if (load is None) == (structure is None):
        _fail("give exactly one of --load (skew | nonsym) and --structure FILE.toml")
    if load is not None and load not in _LOADS:
        _fail(f"--load {load!r}: allowed values are {', '.join(_LOADS)}")
    if objective is not None and objective not in _OBJECTIVES:
        _fail(f"--objective {objective!r}: allowed values are {', '.join(_OBJECTIVES)}")
    _check_de_options(generations, popsize, mutation, recombination, workers, scheduler, checkpoint, resume)
    if resume is not None and not resume.is_file():
        _fail(f"--resume {resume}: no such checkpoint file")
    if structure is not None and params is not None:
        _fail("--params applies to the battery (--load), not to --structure")
    if structure is not None and not structure.is_file():
        _fail(f"--structure {structure}: no such file")
    if structure is not None and (band is not None or bounds is not None):
        _fail(f"{'--band' if band is not None else '--bounds'} applies to the battery (--load); "
              "a --structure file has its own band table and absorber bounds")
    from .linear.band import FrequencyBandError, parse_band

    try:
        f_band = None if band is None else parse_band(band)
    except FrequencyBandError as exc:
        _fail(f"--band {band}: {exc.requirement}")
    if bounds is not None and not bounds.is_file():
        _fail(f"--bounds {bounds}: no such file")

    from .design import linear as _lin
    from .design.console import print_design

    try:
        de_bounds = None if bounds is None else _lin.read_bounds(bounds)
    except _lin.DesignInputError as exc:
        _fail(f"--bounds {exc}")

    show = sys.stderr.isatty() if progress is None else progress
    client = _dask_client(scheduler)
    pool = workers if client is None else client
    settings = dict(popsize=popsize, mutation=mutation, recombination=recombination, generations=generations,
                    seed=seed, workers=pool, checkpoint=checkpoint, resume=resume, progress=show)
    try:
        if load is not None:
            p = _load(params, None)
            result = _lin.design_battery(load, objective or "area", p, band=f_band, bounds=de_bounds, **settings)
        else:
            from .design.structure import load_structure

            result = _lin.design_structure(load_structure(structure), objective, **settings)
    except _params.ParameterError as exc:
        _fail(str(exc))
    except _lin.DesignInputError as exc:  # incompatible checkpoint (or refused input)
        _fail(f"--resume {resume}: {exc}" if resume is not None and str(exc).startswith("cannot resume") else str(exc))
    finally:
        if client is not None:
            client.close()
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(result.to_toml(), encoding="utf-8")
    modes = None
    if load is not None:
        from .linear.modal import modal_analysis
        from .model.system import System
        from .parameters import Absorber

        table = {n: Absorber(mass=a["mass"], f=a["f"], zeta=a["zeta"]) for n, a in result.absorbers.items()}
        modes = modal_analysis(System(p.with_absorbers(table)).linearize(), 16)
    print_design(result, _lin.paper_table3(load) if load else None, modes, file=sys.stderr if as_json else None)
    if as_json:
        typer.echo(json.dumps(result.to_json_dict(), indent=1))
    elif out is not None:
        typer.echo(f"wrote {out}")


@app.command()
def transit(
    speed: Annotated[Optional[float], typer.Option("--speed", help="vehicle speed v_T (nondimensional, > 0)")] = None,
    absorbers: AbsorbersOpt = "none",
    out: Annotated[Optional[Path], typer.Option("--out", help="netCDF file for the time histories")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="directory for the figures (Figs. 16-21)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of a table")] = False,
    method: Annotated[str, typer.Option("--method", help="integrator: etd4 | bs3")] = "etd4",
    rtol: Annotated[float, typer.Option("--rtol", help="relative tolerance of the local error, (0, 1)")] = 4e-3,
    sample_rate: Annotated[float, typer.Option("--sample-rate", help="recorded samples per unit time")] = 20.0,
    params: ParamsOpt = None,
) -> None:
    """Simulate one vehicle transit; Mean and Max |a| at the 15 points beside the paper's Tables 7-8."""
    t0 = time.perf_counter()
    if speed is not None and not (speed > 0 and speed <= 1):
        _fail(f"--speed {speed}: allowed range is (0, 1]")
    p = _load(params, absorbers)
    from .reference import transit_table
    from .transit.simulate import Solver, simulate_transit

    try:
        solver = Solver(method=method, rtol=rtol, sample_rate=sample_rate)
    except ValueError as exc:
        _fail(str(exc).replace("solver method", "--method").replace("solver rtol", "--rtol")
              .replace("solver sample_rate", "--sample-rate"))
    try:
        res = simulate_transit(p, speed, solver)
    except ValueError as exc:  # refused settings, e.g. a transit window too long to record
        _fail(str(exc))
    wall = time.perf_counter() - t0
    v = res.speed
    paper = transit_table(absorbers) if (params is None and abs(v - 0.025) < 1e-12) else None
    if out is not None:
        res.to_netcdf(out)
    if plot is not None:
        plot.mkdir(parents=True, exist_ok=True)
        res.plot(path=plot / "transit_acceleration.png")
        from .model.grip import GripLaw
        from .transit.plotting import plot_grip

        plot_grip(GripLaw.from_params(p, v), path=plot / "grip_separations.png")
        if res.absorbers:
            res.plot(kind="cycles", path=plot / "transit_absorber_cycles.png")
    if as_json:
        dd = res.to_dict()  # NaN (a failed transit) as null
        d = {"points": dd["points"], "gamma": dd["gamma"], "status": res.status, "message": res.message,
             "wall_s": wall, "speed": v, "absorbers": absorbers, "counts": res.counts, "solver": res.solver}
        if paper is not None:
            d["paper"] = {"column": paper["column"],
                          "points": {pt: {"mean": float(paper["mean"][k]), "max": float(paper["max"][k])}
                                     for k, pt in enumerate(paper["points"])}}
        typer.echo(json.dumps(d, indent=1))
        raise typer.Exit(0 if res.ok else 1)
    from rich.console import Console
    from rich.table import Table

    title = f"Transit v_T = {v:g}, absorbers: {absorbers}" + (f" (paper: Tables 7-8, {paper['column']})" if paper else "")
    tab = Table(title=title)
    cols = ["point", "Mean|a|", "Max|a|"] + (["Mean paper", "ratio", "Max paper", "ratio"] if paper else [])
    for c in cols:
        tab.add_column(c, justify="right")
    for k, (pt, row) in enumerate(res.table().items()):
        cells = [pt, f"{row['mean']:.3e}", f"{row['max']:.3e}"]
        if paper:
            pm, px = paper["mean"][k], paper["max"][k]
            cells += [f"{pm:.3e}", f"{row['mean'] / pm:.2f}", f"{px:.3e}", f"{row['max'] / px:.2f}"]
        tab.add_row(*cells)
    con = Console(width=130)
    con.print(tab)
    typer.echo(f"Gamma (Eq. 9) = {res.gamma:.6g}; status: {res.message}; {res.counts['n_accepted']} steps, "
               f"{res.counts['nfev']} evaluations; wall {wall:.2f} s")
    if not res.ok:
        raise typer.Exit(1)


@app.command()
def cycle(
    k: Annotated[float, typer.Option("--k", help="large-stroke stiffness k (> 0)")],
    d: Annotated[float, typer.Option("--d", help="large-stroke damping coefficient d (>= 0)")],
    x: Annotated[float, typer.Option("--x", help="stroke scale x of the exponential laws (> 0)")] = 0.01,
    xi_k: Annotated[float, typer.Option("--xi-k", help="stiffness nonlinearity xi_k, (-1, 1)")] = 0.0,
    xi_d: Annotated[float, typer.Option("--xi-d", help="damping nonlinearity xi_d, (-1, 1)")] = 0.0,
    amplitude: Annotated[float, typer.Option("--amplitude", help="stroke amplitude A (> 0)")] = 0.02,
    frequency: Annotated[Optional[float], typer.Option(
        "--frequency", help="frequency of the prescribed sinusoid (default: sqrt(k)/(2 pi), unit mass)")] = None,
    plot: Annotated[Optional[Path], typer.Option("--plot", help="figure file (PNG/SVG)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON")] = False,
) -> None:
    """Force-stroke loop of an absorber (Eqs. 6-7) under a prescribed sinusoid, as the paper's Figs. 3-4."""
    import math as _m

    for name, val, ok, rng in (("--k", k, k > 0, "(0, inf)"), ("--d", d, d >= 0, "[0, inf)"),
                               ("--x", x, x > 0, "(0, 100)"), ("--xi-k", xi_k, -1 < xi_k < 1, "(-1, 1)"),
                               ("--xi-d", xi_d, -1 < xi_d < 1, "(-1, 1)"),
                               ("--amplitude", amplitude, amplitude > 0, "(0, inf)")):
        if not ok or not _m.isfinite(val):
            _fail(f"{name} {val}: allowed range is {rng}")
    if frequency is not None and not frequency > 0:
        _fail(f"--frequency {frequency}: allowed range is (0, inf)")
    from .model.absorber_law import force_cycle

    f = _m.sqrt(k) / (2 * _m.pi)  # unit mass: k = (2 pi f)^2, d = 4 pi zeta f
    try:
        ab = _params.Absorber(mass=1.0, f=f, zeta=d / (4 * _m.pi * f), xi_k=xi_k, xi_d=xi_d, x=x)
    except Exception as exc:  # pydantic ValidationError: out-of-range derived f or zeta
        _fail(f"absorber out of range: {exc}")
    res = force_cycle(ab, amplitude, frequency)
    if plot is not None:
        res.plot(path=plot)
    dd = res.to_dict()
    if as_json:
        typer.echo(json.dumps(dd, indent=1))
        return
    typer.echo(f"k = {k:g}, d = {d:g}, xi_k = {xi_k:g}, xi_d = {xi_d:g}, x = {x:g}, A = {amplitude:g}, "
               f"f = {res.frequency:.4g}")
    typer.echo(f"secant stiffness at A: {dd['secant_stiffness']:.5g} (small-stroke k(1 - xi_k) = {k * (1 - xi_k):.5g}, "
               f"large-stroke k = {k:.5g}); energy dissipated per cycle {dd['dissipated_per_cycle']:.5g}")


# -- issue 5 (and issue 7 item 3): nonlinear absorber design on the transit, comparison ----------------
def _speed_list(text: str, opt: str) -> list[float]:
    vals = []
    for tok in text.split(","):
        tok = tok.strip()
        try:
            v = float(tok)
        except ValueError:
            _fail(f"{opt} {text!r}: expected comma-separated numbers, e.g. 0.015,0.025,0.035")
        vals.append(v)
    return vals


@app.command("design-nonlinear")
def design_nonlinear_cmd(
    speed: Annotated[Optional[float], typer.Option("--speed", help="design speed v_T, (0, 1] (default 0.025)")] = None,
    speeds: Annotated[Optional[str], typer.Option(
        "--speeds", help="several design speeds v1,v2,... in (0, 1] (robust design, issue 7)")] = None,
    aggregate: Annotated[Optional[str], typer.Option(
        "--aggregate", help="with --speeds: max-ratio (default: the worst Gamma / Gamma_uncontrolled over the speeds) "
                            "| max | mean of the (weighted) Gammas")] = None,
    weights: Annotated[Optional[str], typer.Option("--weights", help="with --speeds: positive weight per speed, w1,w2,...")] = None,
    from_linear: Annotated[Optional[Path], typer.Option(
        "--from-linear", help="linear design TOML (design-linear --out) the search box is derived from "
                              "(default: the paper's Table 3 nonsymmetric design)")] = None,
    generations: Annotated[Optional[int], typer.Option("--generations", help="DE generations (default: from --budget)")] = None,
    popsize: Annotated[int, typer.Option("--popsize", help="DE population size (total members, >= 5)")] = 25,
    mutation: Annotated[float, typer.Option("--mutation", help="DE differential weight, (0, 2]")] = 0.9,
    recombination: Annotated[float, typer.Option("--recombination", help="DE crossover rate, [0, 1]")] = 0.9,
    seed: Annotated[int, typer.Option("--seed", help="random seed (same seed, same design)")] = 1,
    workers: Annotated[Optional[int], typer.Option(
        "--workers", help="parallel transit threads in this process (>= 1; default one per CPU)")] = None,
    scheduler: Annotated[Optional[str], typer.Option(
        "--scheduler", help="dask.distributed scheduler address, e.g. tcp://HOST:8786")] = None,
    checkpoint: Annotated[Optional[Path], typer.Option(
        "--checkpoint", help="checkpoint file (.npz or .json), rewritten every generation")] = None,
    resume: Annotated[Optional[Path], typer.Option(
        "--resume", help="continue a run from its checkpoint (and keep checkpointing into it)")] = None,
    budget: Annotated[str, typer.Option("--budget", help="quick (100 generations) | full (the paper's 500)")] = "full",
    warm_start: Annotated[str, typer.Option(
        "--warm-start", help="none (cold start) | linear | paper-nonlinear | linear,paper-nonlinear")] = "none",
    x_range: Annotated[Optional[str], typer.Option(
        "--x-range", help="search range of the stroke scale x, LOW:HIGH with 0 < LOW < HIGH (default 1e-4:0.1)")] = None,
    box: Annotated[Optional[str], typer.Option(
        "--box", help="search box: a scale S (f_factor**S, zeta_factor**S around the linear design; 1 = default) "
                      "or a TOML file with f_factor, zeta_factor, f_range, zeta_range, xi_range, x_range")] = None,
    sample_rate: Annotated[float, typer.Option(
        "--sample-rate", help="samples per unit time of the DE's transits, (0, 1e4); reported Gammas use 20")] = 10.0,
    out: Annotated[Optional[Path], typer.Option(
        "--out", help="design TOML file (accepted by --absorbers FILE.toml)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the result as JSON (tables go to stderr)")] = False,
    progress: Annotated[Optional[bool], typer.Option(
        "--progress/--no-progress", help="progress bar on stderr (default: when stderr is a terminal)")] = None,
    params: ParamsOpt = None,
) -> None:
    """Tune the seven nonlinear absorbers (f, zeta, xi_k, xi_d, x) by Differential Evolution on the transit (Table 6)."""
    import math as _m

    from .design import nonlinear as _nl

    if speed is not None and speeds is not None:
        _fail("give at most one of --speed V and --speeds v1,v2,...")
    vs = [0.025 if speed is None else speed] if speeds is None else _speed_list(speeds, "--speeds")
    for v in vs:
        if not (_m.isfinite(v) and 0 < v <= 1):
            _fail(f"{'--speeds' if speeds is not None else '--speed'} {v}: allowed range is (0, 1]")
    if len(set(vs)) != len(vs):
        _fail(f"--speeds {speeds}: speeds must be distinct")
    if aggregate is not None and aggregate not in _nl.AGGREGATES:
        _fail(f"--aggregate {aggregate!r}: allowed values are {', '.join(_nl.AGGREGATES)}")
    w = None
    if weights is not None:
        w = _speed_list(weights, "--weights")
        if len(w) != len(vs) or not all(_m.isfinite(x) and x > 0 for x in w):
            _fail(f"--weights {weights}: give {len(vs)} positive numbers, one per design speed")
    if budget not in _nl.BUDGETS:
        _fail(f"--budget {budget!r}: allowed values are {', '.join(_nl.BUDGETS)}")
    gens = _nl.BUDGETS[budget] if generations is None else generations
    _check_de_options(gens, popsize, mutation, recombination, workers, scheduler, checkpoint, resume)
    if not (0 < sample_rate < 1e4):
        _fail(f"--sample-rate {sample_rate}: allowed range (0, 1e4)")
    ws = [] if warm_start.strip() == "none" else [t.strip() for t in warm_start.split(",")]
    if any(t not in _nl.WARM_STARTS for t in ws) or len(set(ws)) != len(ws):
        _fail(f"--warm-start {warm_start!r}: allowed values are none, {', '.join(_nl.WARM_STARTS)} "
              "or both, comma-separated")
    space_opts = {}
    if x_range is not None:
        try:
            lo, hi = (float(t) for t in x_range.split(":"))
        except ValueError:
            _fail(f"--x-range {x_range!r}: expected LOW:HIGH, e.g. 1e-4:0.1")
        if not (0 < lo < hi < 100):
            _fail(f"--x-range {x_range}: need 0 < LOW < HIGH < 100")
        space_opts["x_range"] = (lo, hi)
    scale = None
    if box is not None:
        try:
            scale = float(box)
        except ValueError:
            if not Path(box).is_file():
                _fail(f"--box {box!r}: neither a number (scale) nor a TOML file")
            try:
                box_opts = _nl.read_box(box)
            except ValueError as exc:
                _fail(f"--box: {exc}")
            if "x_range" in box_opts and "x_range" in space_opts:
                _fail("give the x range once: --x-range or x_range in the --box file")
            space_opts.update(box_opts)
    if resume is not None and not resume.is_file():
        _fail(f"--resume {resume}: no such checkpoint file")
    if from_linear is not None and not from_linear.is_file():
        _fail(f"--from-linear {from_linear}: no such file")
    p = _load(params, None)
    try:
        space = _nl.search_space(from_linear, **space_opts)
        if scale is not None:
            space = space.scaled(scale)
    except _params.ParameterError as exc:
        _fail(f"--from-linear {from_linear}: {exc}")
    except ValueError as exc:
        where = "--box" if box is not None else ("--from-linear " + str(from_linear) if from_linear else "--x-range")
        _fail(f"{where}: {exc}")
    outside = space.violations(_params.preset("paper-nonlinear"))
    if outside:
        typer.echo("note: the paper's Table 6 design lies outside this search box: " + "; ".join(outside[:4])
                   + (" ..." if len(outside) > 4 else ""), err=True)

    show = sys.stderr.isatty() if progress is None else progress
    client = _dask_client(scheduler)
    try:
        result = _nl.design_nonlinear(p, vs, aggregate=aggregate, weights=w, from_linear=from_linear, space=space,
                                      warm_start=ws, popsize=popsize, mutation=mutation,
                                      recombination=recombination, generations=gens, seed=seed, workers=client,
                                      threads=workers, sample_rate=sample_rate, checkpoint=checkpoint,
                                      resume=resume, progress=show)
    except _nl.DesignInputError as exc:
        _fail(f"--resume {resume}: {exc}" if resume is not None and "resume" in str(exc) else str(exc))
    finally:
        if client is not None:
            client.close()
    if out is not None:
        result.write_toml(out)
    _nl.print_nonlinear_design(result, file=sys.stderr if as_json else None)
    if as_json:
        typer.echo(json.dumps(result.to_dict(), indent=1))
    elif out is not None:
        typer.echo(f"wrote {out}")


@app.command()
def compare(
    speed: Annotated[Optional[float], typer.Option("--speed", help="vehicle speed v_T, (0, 1] (default 0.025)")] = None,
    designs: Annotated[Optional[list[str]], typer.Option(
        "--designs", help="our designs: TOML files (design-linear/design-nonlinear --out), comma-separated or "
                          "repeated; compared with uncontrolled, paper Table 3 nonsym and paper Table 6")] = None,
    plot: Annotated[Optional[Path], typer.Option(
        "--plot", help="directory for our nonlinear design's figures (like Figs. 16-21)")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print JSON instead of tables")] = False,
    params: ParamsOpt = None,
) -> None:
    """Gamma and Mean/Max |a| at the 15 points of several designs on one transit, beside the paper's Tables 7-8."""
    import math as _m

    if speed is not None and not (_m.isfinite(speed) and 0 < speed <= 1):
        _fail(f"--speed {speed}: allowed range is (0, 1]")
    specs = [t.strip() for d in (designs or []) for t in d.split(",") if t.strip()]
    for s in specs:
        if s not in _params.PRESET_NAMES and not Path(s).is_file():
            _fail(f"--designs {s}: neither a preset ({', '.join(_params.PRESET_NAMES)}) nor a file")
    p = None if params is None else _load(params, None)
    from .design.compare import compare_designs, comparison_figures, print_comparison

    t0 = time.perf_counter()
    try:
        doc = compare_designs(specs, speed, p, keep_results=plot is not None)
    except _params.ParameterError as exc:
        _fail(f"--designs: {exc}")
    if plot is not None:
        doc["figures"] = comparison_figures(doc, plot)
        doc.pop("_results")
    doc["wall_s"] = time.perf_counter() - t0
    if as_json:
        typer.echo(json.dumps(doc, indent=1))
        return
    print_comparison(doc)
    for f in doc.get("figures", []):
        typer.echo(f"wrote {f}")


# -- issue 7: operating-speed study (sweep, admissible-speed, mistuning): rollerbattery.study.commands ----------
from .study.commands import register as _register_study  # noqa: E402

_register_study(app)


def main() -> None:
    """Console entry point."""
    try:
        app()
    except _params.ParameterError as exc:  # pragma: no cover - commands catch their own
        typer.echo(str(exc), err=True)
        sys.exit(2)


if __name__ == "__main__":  # pragma: no cover
    main()
