"""Accuracy of the exponential integrator when the cabin's suspension is overdamped.

For suspension damping ratios 0.7 and 1.5 (real eigenvalues in the operators), integrates the
uncontrolled transit at v_T = 0.025 with the default ``etd4`` solver, with 8 operators per cable
element, and with the explicit ``bs3`` at rtol 1e-5, atol 1e-9 (the reference), and prints the largest
relative error of the 15 peaks Max(|a|) and the relative error of Gamma (Eq. 9).

Usage::

    python scripts/overdamped_accuracy.py
"""

import json

import numpy as np

from rollerbattery.parameters import Parameters
from rollerbattery.transit.simulate import Solver, simulate_transit


def main() -> None:
    out = {}
    for zb in (0.7, 1.5):
        p = Parameters().replace(cabin={"suspension_damping_ratio": zb}).with_absorbers(None)
        ref = simulate_transit(p, 0.025, Solver(method="bs3", rtol=1e-5, atol=1e-9))
        row = {}
        for label, solver in (("etd4 default", Solver()), ("etd4, 8 operators per element", Solver(subdivisions=8))):
            r = simulate_transit(p, 0.025, solver)
            row[label] = {"status": r.status, "worst_peak_rel_err": float(np.max(np.abs(r.max / ref.max - 1))),
                          "worst_point": str(np.array(["P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "A1", "A2", "A3",
                                                       "A4", "B1", "B2", "C"])[np.argmax(np.abs(r.max / ref.max - 1))]),
                          "gamma_rel_err": float(abs(r.gamma / ref.gamma - 1)), "steps": r.counts["n_accepted"]}
        out[f"suspension_damping_ratio = {zb}"] = row
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
