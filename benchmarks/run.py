"""Run the benchmarks and print their figures (``make bench`` runs ``python benchmarks/run.py --json``).

Usage::

    python benchmarks/run.py [--json] [--only NAME [--only NAME ...]] [--list]

Each benchmark is a function returning a dict of named figures (seconds end in ``_s``); they are
registered in :data:`BENCHMARKS` by name. To add one (e.g. vehicle transit), write a module in
``benchmarks/`` with a ``run() -> dict`` function and add an entry ``"name": "module:function"``.
The JSON output merges every benchmark's figures at the top level (so keys must be unique across
benchmarks, e.g. ``linear_design_full_s``) and also keeps them per benchmark under ``benchmarks``,
with the machine description under ``machine``.

BLAS threads: one per process unless ``OPENBLAS_NUM_THREADS`` / ``OMP_NUM_THREADS`` /
``MKL_NUM_THREADS`` are set, as in the ``rollerbattery`` commands (the design solves many small
eigenproblems, for which a multithreaded BLAS is slower).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

BENCHMARKS: dict[str, str] = {
    "linear_design": "linear_design:run",  # 25 x 350 DE design per load case -> linear_design_full_s
    "sweep": "sweep:run",  # 15 speeds x 4 designs -> sweep_s
    "transit": "transit:run",  # transit_ms, baseline_transit_ms, batch25_s, compile_s
    "compile_profile": "compile_profile:run",  # numba's compile events of compile_s's cold transit, per function
    "dense_output": "dense_output:run",  # the member kernel at 20, 10, 1, 0.2 samples per unit time
    "nonlinear_design": "nonlinear_design:run",  # 25 x 500 DE on the transit -> nonlinear_design_full_s, generation_s
    "accuracy": "accuracy:run",  # errors against a tight reference; solve_ivp baselines at matched accuracy
    "work_precision": "work_precision:run",  # ours at rtol 1e-3 .. 3.2e-2: errors against the reference, time
    "diffrax": "diffrax_baseline:run",  # optional (jax, diffrax installed): baseline (c), jit and vmap
    "scaling": "scaling:run",  # cold compile and warm transit against the roller count (4, 8, 16)
    "hb": "hb:run",
    "dask_scaling": "dask_scaling:run",  # sweep and DE throughput: threads vs LocalCluster of 1 and 2 workers
}
"""Benchmark name -> ``module:function`` (module in benchmarks/, function returning a dict)."""


def machine() -> dict:
    """Description of the machine the figures were measured on."""
    import numpy
    import scipy

    return {"python": platform.python_version(), "platform": platform.platform(), "cpus": os.cpu_count(),
            "numpy": numpy.__version__, "scipy": scipy.__version__,
            "blas_threads": {v: os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                             "MKL_NUM_THREADS")}}


def load(name: str):
    """The benchmark function registered under ``name``."""
    mod, func = BENCHMARKS[name].split(":")
    return getattr(importlib.import_module(mod), func)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON (default: one line per figure)")
    ap.add_argument("--only", action="append", metavar="NAME",
                    help=f"run only this benchmark (repeatable); one of: {', '.join(BENCHMARKS)}")
    ap.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    a = ap.parse_args(argv)
    if "numpy" not in sys.modules:  # the benchmarks import numpy lazily, in load()
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(var, "1")
    if a.list:
        print("\n".join(BENCHMARKS))
        return 0
    names = a.only or list(BENCHMARKS)
    bad = [n for n in names if n not in BENCHMARKS]
    if bad:
        print(f"unknown benchmark(s) {', '.join(bad)}; allowed: {', '.join(BENCHMARKS)}", file=sys.stderr)
        return 2
    doc: dict = {"machine": machine(), "benchmarks": {}}
    for name in names:
        t = time.perf_counter()
        figures = load(name)()
        figures.setdefault(f"{name}_total_s", time.perf_counter() - t)
        doc["benchmarks"][name] = figures
        clash = [k for k in figures if k in doc]
        if clash:
            raise RuntimeError(f"benchmark {name}: keys {clash} already used by another benchmark")
        doc.update(figures)
    if a.json:
        print(json.dumps(doc, indent=1))
    else:
        for name, figures in doc["benchmarks"].items():
            for k, v in figures.items():
                if isinstance(v, (int, float)):
                    print(f"{name}: {k} = {v:.6g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
