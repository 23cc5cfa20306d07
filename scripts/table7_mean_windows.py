"""Does another averaging window explain the Table 7 (Mean |a|) mismatch?

Integrates the three configurations of the paper's Tables 7-8 at v_T = 0.025 (uncontrolled, Table 3
nonsym, Table 6) and recomputes Mean(|a|) at the 15 points over sub-windows [t0, t1] of the transit
(it lasts 2.823 / 0.025 = 112.9 time units). For each window it prints the smallest and largest
ratio ours / paper over the 45 cells and their quotient (the spread): a window that explained the
mismatch would bring every ratio near 1 at once, i.e. a spread near 1.

Usage::

    python scripts/table7_mean_windows.py [--json]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from rollerbattery.parameters import Parameters
from rollerbattery.reference import transit_table
from rollerbattery.transit.simulate import simulate_transit

CONFIGS = ("none", "paper-linear-nonsym", "paper-nonlinear")
STARTS = (0.0, 10.0, 20.0, 30.0, 40.0, 60.0)
ENDS = (40.0, 60.0, 80.0, 100.0, None)  # None: the end of the transit


def windows_table() -> list[dict]:
    """Ratio statistics of Mean(|a|) ours / paper for every window (see the module docstring)."""
    runs = {c: simulate_transit(Parameters(), 0.025, absorbers=c) for c in CONFIGS}
    rows = []
    for t0 in STARTS:
        for t1 in ENDS:
            ratios = []
            for c, r in runs.items():
                end = r.time[-1] if t1 is None else t1
                if end <= t0 + 10:
                    break
                sel = (r.time >= t0 - 1e-9) & (r.time <= end + 1e-9)
                t, a = r.time[sel], r.acceleration_magnitude[sel]
                mean = np.trapezoid(a, t, axis=0) / (t[-1] - t[0])
                ratios.append(mean / transit_table(c)["mean"])
            if len(ratios) != len(CONFIGS):
                continue
            q = np.concatenate(ratios)
            rows.append({"t0": t0, "t1": float(runs["none"].time[-1]) if t1 is None else t1,
                         "ratio_min": float(q.min()), "ratio_max": float(q.max()),
                         "spread": float(q.max() / q.min()),
                         "worst_factor": float(np.exp(np.abs(np.log(q)).max()))})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rows = windows_table()
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print("| window | smallest ratio | largest ratio | spread (largest / smallest) | worst cell off by a factor |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(f"| [{r['t0']:g}, {r['t1']:.1f}] | {r['ratio_min']:.2f} | {r['ratio_max']:.2f} | {r['spread']:.2f} | "
              f"{r['worst_factor']:.2f} |")
    best = min(rows, key=lambda r: r["worst_factor"])
    print(f"\nbest window by the worst cell: [{best['t0']:g}, {best['t1']:.1f}], every cell within a factor "
          f"{best['worst_factor']:.2f} of the paper; smallest spread {min(r['spread'] for r in rows):.2f}")


if __name__ == "__main__":
    main()
