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
    from .report import BUDGETS, run_reproduction

    if budget not in BUDGETS:
        _fail(f"--budget {budget!r}: allowed values are {', '.join(BUDGETS)}")
    if workers is not None and scheduler is not None:
        _fail("--workers and --scheduler are exclusive")
    if workers is not None and workers < 1 and workers != -1:
        _fail(f"--workers {workers}: give a positive number of processes or -1")
    _load(params, None)  # refuse a bad file before any work
    t0 = time.perf_counter()
    client = None
    if scheduler is not None:
        try:
            from dask.distributed import Client
        except ImportError:
            _fail("--scheduler needs dask.distributed: pip install 'rollerbattery[dask]'")
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError) as exc:
            _fail(f"--scheduler {scheduler}: cannot connect ({exc})")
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


def main() -> None:
    """Console entry point."""
    try:
        app()
    except _params.ParameterError as exc:  # pragma: no cover - commands catch their own
        typer.echo(str(exc), err=True)
        sys.exit(2)


if __name__ == "__main__":  # pragma: no cover
    main()
