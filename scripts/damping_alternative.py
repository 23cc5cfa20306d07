"""Measured effect of taking the structural damping from the mass matrix *with* the absorbers.

The model's d_m = 2 c_g M_mm takes M_mm from the absorber-free mass matrix (docs/model.md item 11).
This script builds the alternative (M_mm of the mass matrix with the installed absorbers) inside the
script only, by replacing ``System._structural_damping``, and prints:

* ``tables``: for the paper's Table 3 skew / nonsym absorbers, the largest change of f and zeta of the
  16 modes (Tables 4-5), their distance to the paper, and Lambda (Eq. 8) at that fixed tuning;
* ``cross`` (with ``--design``): the DE (25 x 350, seed 1) rerun with the alternative damping, and
  Lambda of both nonsym designs (ours, ``examples/designs/linear_design_nonsym.toml``, and the rerun)
  in both models.

Usage::

    python scripts/damping_alternative.py [--design]     # --design adds about 2 min per load
"""

import argparse
import json

import numpy as np

from rollerbattery.design.linear import battery_problem, design_battery
from rollerbattery.design.objectives import frc_objective
from rollerbattery.linear.frc import frequency_response, roller_load
from rollerbattery.linear.modal import modal_analysis
from rollerbattery.model import system as S
from rollerbattery.parameters import Parameters, load_absorbers
from rollerbattery.reference import modal_table

MODEL_DAMPING = S.System._structural_damping


def damping_with_absorbers(self):
    """d_m = 2 c_g M_mm with M_mm from the mass matrix with the installed absorbers."""
    p = self.params
    M0u = self._gen.battery_linear(self.p_battery)[0]
    Mdiag = np.diag(self.A_battery.T @ M0u @ self.A_battery + self.M_lin)
    c = {"theta_A": p.damping.theta_A, "theta_B": p.damping.theta_B, "theta_C": p.damping.theta_C,
         "cable": p.damping.cable, "beam": p.damping.beam, "absorbers": 0.0}
    return np.array([2.0 * c.get(S.dof_group(n), 0.0) * Mdiag[i] for i, n in enumerate(self.dofs)])


def tables() -> dict:
    out = {}
    for load, spec in (("skew", "paper-linear-skew"), ("nonsym", "paper-linear-nonsym")):
        S.System._structural_damping = MODEL_DAMPING
        s0 = S.System(Parameters().with_absorbers(load_absorbers(spec)))
        S.System._structural_damping = damping_with_absorbers
        s1 = S.System(Parameters().with_absorbers(load_absorbers(spec)))
        S.System._structural_damping = MODEL_DAMPING
        lin0, lin1 = s0.linearize(), s1.linearize()
        groups = np.array([S.dof_group(n) for n in s0.dofs])
        rel_d = {g: float(np.max(np.abs(s1.D[groups == g] / s0.D[groups == g] - 1)))
                 for g in ("theta_A", "theta_B", "theta_C", "cable", "beam")}
        m0, m1 = modal_analysis(lin0, 16), modal_analysis(lin1, 16)
        paper = modal_table(spec)
        df, dz = np.abs(m1.f / m0.f - 1), np.abs(m1.zeta - m0.zeta) * 100
        lam = [frc_objective(frequency_response(lin, roller_load(lin, load))) for lin in (lin0, lin1)]
        row = {"max_rel_change_f": float(df.max()), "max_change_zeta_pp": float(dz.max()),
               "mode_zeta": int(dz.argmax()) + 1, "lambda_model": lam[0], "lambda_alt": lam[1],
               "lambda_rel_change": lam[1] / lam[0] - 1, "rel_change_of_d_per_group": rel_d}
        for tag, m in (("model", m0), ("alt", m1)):
            row[f"largest_abs_zeta_diff_to_paper_pp_{tag}"] = float(np.max(np.abs(m.zeta - paper["zeta"])) * 100)
            row[f"median_abs_zeta_diff_to_paper_pp_{tag}"] = float(np.median(np.abs(m.zeta - paper["zeta"])) * 100)
        out[spec] = row
    return out


def cross() -> dict:
    S.System._structural_damping = damping_with_absorbers
    alt = {load: design_battery(load).to_json_dict() for load in ("skew", "nonsym")}
    S.System._structural_damping = MODEL_DAMPING
    ours = load_absorbers("examples/designs/linear_design_nonsym.toml")
    x = {"ours": np.array([[ours[n].f, ours[n].zeta] for n in ours]).ravel(),
         "alt": np.array([[a["f"], a["zeta"]] for a in alt["nonsym"]["absorbers"].values()]).ravel()}
    out = {"alt_designs": {k: v["objective"] for k, v in alt.items()},
           "alt_absorbers": {k: v["absorbers"] for k, v in alt.items()},
           "in_model": {k: float(battery_problem("nonsym").evaluate(v)) for k, v in x.items()}}
    S.System._structural_damping = damping_with_absorbers
    prob = battery_problem("nonsym")
    out["in_alt"] = {k: float(prob.evaluate(v)) for k, v in x.items()}
    S.System._structural_damping = MODEL_DAMPING
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--design", action="store_true", help="also rerun the DE with the alternative damping")
    args = ap.parse_args()
    out = {"tables": tables()}
    if args.design:
        out["cross"] = cross()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
