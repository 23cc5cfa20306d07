"""Work against precision of our integrator: what each tolerance costs and how accurate it is.

Usage: python benchmarks/work_precision.py [--runs N]
``benchmarks/run.py`` registers :func:`run` as ``work_precision``. The transit at v_T = 0.025 of the three
designs of the ``accuracy`` benchmark (uncontrolled, Table 3 nonsym, Table 6), integrated by the default
solver (``etd4``) at each relative tolerance of ``RTOLS`` (atol = 5e-4 rtol, the default's ratio:
rtol 4e-3, atol 2e-6), through the batch member kernel on one core (integration, 20 samples per unit time,
the 15 points' accelerations, Gamma, Mean, Max). Errors are against the tight reference of
``benchmarks/accuracy.py`` at the same sample times: ``peak_err`` the largest relative error of the 15
peaks Max(|a|), ``gamma_err`` the relative error of Gamma (Eq. 9). Each configuration is timed as the
median of ``runs`` runs, the tolerances interleaved (one run of each in turn).

Figures: ``work_precision_rows`` (one dict per design and tolerance: ``design``, ``rtol``, ``atol``,
``peak_err``, ``gamma_err``, ``nfev``, ``ms``, ``status``), ``work_precision_failed`` (rows whose transit
did not succeed: kept in the rows with NaN errors and counted here), ``work_precision_runs``.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import time

import numpy as np

RTOLS = (1e-3, 2e-3, 4e-3, 8e-3, 1.6e-2, 3.2e-2)
ATOL_RATIO = 5e-4  # the default solver's atol / rtol (2e-6 / 4e-3)


def run(runs: int = 5, designs: tuple[str, ...] | None = None, rtols: tuple[float, ...] = RTOLS) -> dict:
    """Measure the figures listed in the module docstring.

    Parameters
    ----------
    runs : int
        Timed runs per configuration (the median is reported).
    designs : tuple of str, optional
        Absorber presets (default: those of the ``accuracy`` benchmark).
    rtols : tuple of float
        Relative tolerances.

    Returns
    -------
    dict
    """
    import accuracy

    from rollerbattery.parameters import Parameters
    from rollerbattery.transit.batch import TransitBatch
    from rollerbattery.transit.solver import Solver
    from rollerbattery.transit.status import TransitStatus

    designs = tuple(designs or accuracy.DESIGNS)
    rows: list[dict] = []
    for d in designs:
        ref = accuracy.reference(d)
        p = Parameters().with_absorbers(d)
        X = np.zeros((1, 0))
        cases = []
        for rt in rtols:
            batch = TransitBatch(p, accuracy.SPEED, solver=Solver(rtol=rt, atol=rt * ATOL_RATIO))
            if p.absorbers:
                X = batch.design_row(p.absorbers)[None]
            r = batch.evaluate(X, threads=1)  # compiles on the first, and gives the errors
            ok = int(r.status[0]) == TransitStatus.SUCCESS
            pe, ge = accuracy._errors(r.max[0], float(r.gamma[0]), ref) if ok else (math.nan, math.nan)
            cases.append((rt, batch, X, {"design": d, "rtol": rt, "atol": rt * ATOL_RATIO, "peak_err": pe,
                                         "gamma_err": ge, "nfev": int(r.nfev[0]), "status": int(r.status[0])}))
        times: dict[float, list[float]] = {rt: [] for rt in rtols}
        for _ in range(runs):
            for rt, batch, X, _row in cases:
                t0 = time.perf_counter()
                batch.evaluate(X, threads=1)
                times[rt].append(time.perf_counter() - t0)
        for rt, _batch, _X, row in cases:
            row["ms"] = 1e3 * statistics.median(times[rt])
            rows.append(row)
    return {"work_precision_rows": rows, "work_precision_runs": runs,
            "work_precision_failed": sum(r["status"] != TransitStatus.SUCCESS for r in rows)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    print(json.dumps(run(a.runs), indent=1))


if __name__ == "__main__":
    main()
