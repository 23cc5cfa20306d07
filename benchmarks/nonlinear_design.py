"""Paper-sized nonlinear absorber design (25 members x 500 generations) on the transit at v_T = 0.025.

Usage: python benchmarks/nonlinear_design.py [--generations N] [--seed S] [--warm-start]
Prints JSON. ``benchmarks/run.py`` registers :func:`run` as ``nonlinear_design``. The DE is
:func:`rollerbattery.design.nonlinear.design_nonlinear` with its defaults (search box around the
paper's Table 3 nonsymmetric design, cold start, DE transits at 10 samples per unit time, each
generation one threaded batch on all cores). The compiled transit and the DE's transit batch are
prepared outside the timed region (a 0-generation run first).
"""

import argparse
import json
import os
import time

import numpy as np


def run(generations: int = 500, seed: int = 1, popsize: int = 25, warm_start=()) -> dict:
    """Time one paper-sized nonlinear design.

    Parameters
    ----------
    generations : int
        DE generations (the paper's 500 by default).
    seed : int
        Random seed.
    popsize : int
        Population size (the paper's 25).
    warm_start : sequence of str
        ``design_nonlinear``'s warm start (default: cold start).

    Returns
    -------
    dict
        ``nonlinear_design_full_s`` (DE wall time, s), ``generation_s`` (DE wall time per
        population evaluation, s: full / (generations + 1)), and, prefixed ``nonlinear_design_``:
        the settings, ``total_s`` (including the default-solver Gammas of the compared designs),
        ``gamma_ours``, ``gamma_paper_table6``, ``gamma_paper_table3``, ``gamma_uncontrolled``,
        ``gamma_objective`` (the DE's), ``sample_rate_rel_diff`` (|Gamma(10/unit) - Gamma(20/unit)|
        / Gamma(20/unit) of our design and of Table 6 on the same batch), ``n_failures``,
        ``history`` (every 25th generation) and ``absorbers``.
    """
    from rollerbattery.design.nonlinear import design_nonlinear, search_space
    from rollerbattery.parameters import preset
    from rollerbattery.transit.batch import TransitBatch
    from rollerbattery.transit.simulate import Solver

    pre = "nonlinear_design_"
    design_nonlinear(generations=0, popsize=5, seed=seed)  # compile, prepare the cached batch
    t = time.perf_counter()
    d = design_nonlinear(generations=generations, popsize=popsize, seed=seed, warm_start=warm_start)
    total = time.perf_counter() - t
    ev = d.evolution
    out = {"nonlinear_design_full_s": ev.wall_s, "generation_s": ev.wall_s / (ev.generations + 1),
           pre + "generations": ev.generations, pre + "popsize": popsize, pre + "seed": seed,
           pre + "warm_start": list(warm_start), pre + "cpus": os.cpu_count(), pre + "total_s": total,
           pre + "gamma_ours": d.gamma, pre + "gamma_paper_table6": d.gamma_paper_nonlinear,
           pre + "gamma_paper_table3": d.gamma_paper_linear, pre + "gamma_uncontrolled": d.gamma_uncontrolled,
           pre + "gamma_objective": d.gamma_objective, pre + "n_failures": ev.n_failures,
           pre + "history": [float(v) for v in ev.history[::25]] + [float(ev.history[-1])],
           pre + "absorbers": d.to_dict()["absorbers"]}
    space = search_space()
    from rollerbattery.parameters import Parameters

    base = Parameters().with_absorbers("paper-linear-nonsym")
    rows = np.array([space.row(d.absorbers), space.row(preset("paper-nonlinear"))])
    g = {sr: TransitBatch(base, 0.025, Solver(sample_rate=sr)).evaluate(rows).gamma for sr in (10.0, 20.0)}
    out[pre + "sample_rate_rel_diff"] = (np.abs(g[10.0] - g[20.0]) / g[20.0]).tolist()
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--generations", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--warm-start", action="store_true", help="seed the linear and Table 6 designs")
    a = ap.parse_args()
    ws = ("linear", "paper-nonlinear") if a.warm_start else ()
    print(json.dumps(run(a.generations, a.seed, warm_start=ws), indent=1))


if __name__ == "__main__":
    main()
