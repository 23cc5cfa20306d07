"""Paper-sized linear absorber design (25 members x 350 generations) for both load cases.

Usage: python benchmarks/linear_design.py [--generations N] [--seed S]
Prints JSON: per load case the wall time, our Lambda, the paper's Table 3 design's Lambda in our
model and the uncontrolled Lambda. Bounds: MODEL_NOTES section 5 item 22, with the B range
widened to 0.33 so that Table 3's nonsymmetric B2 tuning is inside it.
"""

import argparse
import json
import time

from rollerbattery.design.evolution import evolve
from rollerbattery.design.objectives import LinearAbsorberProblem
from rollerbattery.parameters import ABSORBER_NAMES, Parameters, preset


def bounds():
    b = []
    for n in ABSORBER_NAMES:
        b += [(0.25, 0.33) if n == "C" else (0.05, 0.33 if n.startswith("B") else 0.19), (0.003, 0.07)]
    return b


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=350)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    out = {}
    for load, pre in (("skew", "paper-linear-skew"), ("nonsym", "paper-linear-nonsym")):
        prob = LinearAbsorberProblem(Parameters(), load)
        t = time.perf_counter()
        r = evolve(prob.evaluate_batch, bounds(), popsize=25, generations=a.generations, seed=a.seed)
        out[load] = {"linear_design_full_s": time.perf_counter() - t, "lambda_ours": r.fun,
                     "lambda_paper_table3": prob.evaluate(prob.x_from_absorbers(preset(pre))),
                     "lambda_uncontrolled": prob.uncontrolled_objective(), "x": r.x.tolist()}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
