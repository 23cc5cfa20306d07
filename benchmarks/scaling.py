"""Cost against the roller count: cold compile and warm transit for the 4-, 8- and 16-roller batteries.

Usage: python benchmarks/scaling.py [--json]
``benchmarks/run.py`` registers :func:`run` as ``scaling``. For each shipped battery
(``examples/batteries/four_rollers_2_stages.toml``, ``paper_8_rollers.toml``, ``sixteen_rollers_4_stages.toml``):

* ``compile_<n>r_s``: a fresh process with an empty cache: the symbolic derivation of that tree (also for the
  paper's 8 rollers, whose derivation the package ships: ``compile_s`` of the ``transit`` benchmark), code
  generation, numba compilation of the element functions, kernels and integrator, and one transit;
* ``transit_<n>r_ms``: one warm uncontrolled transit at v_T = 0.025 through the batch member kernel (as
  ``transit_ms`` of the ``transit`` benchmark), median of 7 in one process;
* ``dofs_<n>r``: the number of DOFs with the vehicle.

All three are uncontrolled (no absorbers); the model, solver and tolerance are the defaults in every case, so
the rows differ only by the battery.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BATTERIES = {4: "four_rollers_2_stages.toml", 8: "paper_8_rollers.toml", 16: "sixteen_rollers_4_stages.toml"}

COLD = """
import sys, time
t0 = time.perf_counter()
from pathlib import Path
import rollerbattery.model.derive as derive
derive.SHIPPED_DIR = Path(sys.argv[2])  # empty: every row derives its tree, the paper's as the others
from rollerbattery.battery import load_tree
from rollerbattery.parameters import Parameters
from rollerbattery.transit.simulate import simulate_transit
r = simulate_transit(Parameters().with_battery(load_tree(sys.argv[1])), absorbers="none")
assert r.ok, r.message
print(time.perf_counter() - t0)
"""


def _cold(path: Path) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, ROLLERBATTERY_CACHE=tmp, NUMBA_CACHE_DIR=os.path.join(tmp, "numba"))
        out = subprocess.run([sys.executable, "-c", COLD, str(path), os.path.join(tmp, "no-shipped")], env=env,
                             capture_output=True, text=True,
                             check=True)
    return float(out.stdout.strip().splitlines()[-1])


def _warm_ms(path: Path, repeats: int = 7) -> tuple[float, int]:
    from rollerbattery.battery import load_tree
    from rollerbattery.parameters import Parameters
    from rollerbattery.transit.batch import TransitBatch

    p = Parameters().with_battery(load_tree(path)).with_absorbers(None)
    batch = TransitBatch(p, 0.025)
    X = np.zeros((1, 0))
    batch.evaluate(X, threads=1)  # compile / load
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        r = batch.evaluate(X, threads=1)
        times.append(time.perf_counter() - t)
        assert r.status[0] == 0, r.messages[0]
    return 1e3 * float(np.median(times)), batch.prep.system.n


def run() -> dict:
    fig: dict = {}
    for n, name in BATTERIES.items():
        path = ROOT / "examples" / "batteries" / name
        fig[f"compile_{n}r_s"] = _cold(path)
        fig[f"transit_{n}r_ms"], fig[f"dofs_{n}r"] = _warm_ms(path)
    return fig


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    fig = run()
    print(json.dumps(fig, indent=1) if a.json else "\n".join(f"{k}: {v:.4g}" for k, v in fig.items()))


if __name__ == "__main__":
    main()
