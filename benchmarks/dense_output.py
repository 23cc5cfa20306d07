"""What the dense output costs in a transit: the batch member kernel at several sample rates.

Usage: python benchmarks/dense_output.py [--json]
``benchmarks/run.py`` registers :func:`run` as ``dense_output``. The uncontrolled transit at v_T = 0.025 of
``transit_ms`` (batch member kernel, one thread) with the default solver but for its sample rate, 20, 10, 1 and
0.2 samples per unit time. The integration is the same at every rate (the samples never shorten a step: same
evaluations, ``dense_output_nfev_<r>``), so the difference of two rows is what the samples cost: the modal
state and the accelerations at each sample (the dense output), the point kinematics, Γ, Mean and Max.

* ``dense_output_ms_<r>``: best of 30 in one process (the statistic of ``transit_ms``), r = 20, 10, 1, 0p2;
* ``dense_output_share_20``: (ms_20 - ms_0p2) / ms_20, the share of the samples at the default 20 per unit time;
* ``dense_output_per_sample_us``: (ms_20 - ms_0p2) / (samples at 20 - samples at 0.2);
* ``dense_output_gamma_<r>``: Γ at that rate (the sampling's own effect on Γ, Eq. 9, a trapezoid over the samples).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

RATES = (20.0, 10.0, 1.0, 0.2)


def _key(rate: float) -> str:
    return f"{rate:g}".replace(".", "p")


def run(repeats: int = 30) -> dict:
    """Measure the figures listed in the module docstring.

    Parameters
    ----------
    repeats : int
        Timed runs per sample rate (best of them is reported).

    Returns
    -------
    dict
    """
    from rollerbattery.parameters import Parameters
    from rollerbattery.transit.batch import TransitBatch
    from rollerbattery.transit.solver import Solver

    fig: dict = {}
    X0 = np.zeros((1, 0))
    samples = {}
    for rate in RATES:
        b = TransitBatch(Parameters().with_absorbers("none"), solver=Solver(sample_rate=rate))
        b.evaluate(X0, threads=1)
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = b.evaluate(X0, threads=1)
            ts.append(time.perf_counter() - t0)
        k = _key(rate)
        fig[f"dense_output_ms_{k}"] = 1e3 * min(ts)
        fig[f"dense_output_nfev_{k}"] = int(r.nfev[0])
        fig[f"dense_output_gamma_{k}"] = float(r.gamma[0])
        samples[rate] = int(b.prep.t_out.shape[0])
        fig[f"dense_output_samples_{k}"] = samples[rate]
    hi, lo = _key(RATES[0]), _key(RATES[-1])
    cost = fig[f"dense_output_ms_{hi}"] - fig[f"dense_output_ms_{lo}"]
    fig["dense_output_share_20"] = cost / fig[f"dense_output_ms_{hi}"]
    fig["dense_output_per_sample_us"] = 1e3 * cost / (samples[RATES[0]] - samples[RATES[-1]])
    return fig


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON (the default output, kept for symmetry)")
    ap.parse_args()
    print(json.dumps(run(), indent=1))
