"""Which amplitude does Lambda (Eq. 8) integrate, and how much does the choice matter?

For the paper's Table 3 designs and the uncontrolled battery, under both roller loads, prints Lambda
with the code's amplitude sqrt(|A_e1|^2 + |A_e2|^2) of the complex acceleration vector A, with the
largest modulus over a cycle max_t |Re(A e^{i w t})| instead, and with |A_e2| alone.

Usage::

    python scripts/lambda_amplitude.py
"""

import json

import numpy as np

from rollerbattery.design.objectives import frc_objective, objective_from_amplitude
from rollerbattery.linear.frc import battery_frcs
from rollerbattery.parameters import Parameters


def main() -> None:
    out = {}
    for load, spec in (("skew", "paper-linear-skew"), ("nonsym", "paper-linear-nonsym")):
        ctrl, unc = battery_frcs(Parameters(), spec, load)
        for tag, r in (("table3", ctrl), ("uncontrolled", unc)):
            A = r.complex_response("acceleration")  # (15, 2, n_freqs)
            norm = np.sqrt((np.abs(A) ** 2).sum(axis=1))  # the code's amplitude
            # largest |a(t)| over a cycle: the major semi-axis of the ellipse traced by Re(A e^{iwt})
            peak = np.sqrt(0.5 * ((np.abs(A) ** 2).sum(axis=1) + np.abs((A ** 2).sum(axis=1))))
            e2 = np.abs(A[:, 1])
            lam = {k: objective_from_amplitude(a, r.freqs) for k, a in
                   (("code_norm", norm), ("ellipse_peak", peak), ("e2_only", e2))}
            assert lam["code_norm"] == frc_objective(r)
            out[f"{load}:{tag}"] = {**lam, "ellipse_peak/code": lam["ellipse_peak"] / lam["code_norm"],
                                    "e2_only/code": lam["e2_only"] / lam["code_norm"],
                                    "min_peak/norm": float((peak / norm).min())}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
