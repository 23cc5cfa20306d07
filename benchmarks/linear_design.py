"""Paper-sized linear absorber design (25 members x 350 generations) for both load cases.

Usage: python benchmarks/linear_design.py [--generations N] [--seed S]
Prints JSON: per load case the wall time, our Lambda, the paper's Table 3 design's Lambda in our
model and the uncontrolled Lambda. Bounds: :func:`rollerbattery.design.linear.battery_bounds`
(MODEL_NOTES section 5 item 22, with the B range widened to 0.33 so that Table 3's nonsymmetric B2
tuning is inside it). ``benchmarks/run.py`` registers :func:`run` as ``linear_design``.
"""

import argparse
import json
import time

from rollerbattery.design.linear import battery_problem, design_battery


def run(generations: int = 350, seed: int = 1, loads=("skew", "nonsym")) -> dict:
    """Time one paper-sized design per load case.

    Parameters
    ----------
    generations : int
        DE generations (the paper's 350 by default), population 25.
    seed : int
        Random seed.
    loads : sequence of {"skew", "nonsym"}
        Load cases to design for.

    Returns
    -------
    dict
        ``linear_design_full_s`` (wall time of the DE run of the first load case, s), and, all
        prefixed ``linear_design_``, the settings and per load case ``{load}_s``,
        ``{load}_lambda_ours``, ``{load}_lambda_paper_table3``, ``{load}_lambda_uncontrolled``,
        ``{load}_x``.
    """
    pre = "linear_design_"
    out: dict = {pre + "generations": generations, pre + "popsize": 25, pre + "seed": seed}
    for load in loads:
        prob = battery_problem(load)  # built outside the timed region (model linearization)
        t = time.perf_counter()
        d = design_battery(load, problem=prob, popsize=25, generations=generations, seed=seed)
        wall = time.perf_counter() - t
        out.setdefault("linear_design_full_s", wall)
        out[f"{pre}{load}_s"] = wall
        out[f"{pre}{load}_lambda_ours"] = d.objective
        out[f"{pre}{load}_lambda_paper_table3"] = d.objective_paper
        out[f"{pre}{load}_lambda_uncontrolled"] = d.objective_uncontrolled
        out[f"{pre}{load}_x"] = d.evolution.x.tolist()
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=350)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    print(json.dumps(run(a.generations, a.seed), indent=1))


if __name__ == "__main__":
    main()
