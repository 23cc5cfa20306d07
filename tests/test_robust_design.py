"""Issue 7 acceptance: on 0.015-0.035 the robust design's worst Gamma is no larger than that of the design
tuned at 0.025 alone (both shipped in examples/designs/, both evaluated here in the current model)."""

import numpy as np

from conftest import ROOT
from rollerbattery.study.sweep import speed_sweep

SPEEDS = (0.015, 0.02, 0.025, 0.03, 0.035)


def test_robust_design_has_the_smaller_worst_gamma():
    single = ROOT / "examples" / "designs" / "nonlinear_design_v0025.toml"
    robust = ROOT / "examples" / "designs" / "robust_design_0015_0035.toml"
    sw = speed_sweep([str(single), str(robust)], SPEEDS)
    g = sw.dataset["Gamma"].values
    assert (sw.dataset["status"].values == 0).all()
    worst_single, worst_robust = np.max(g[0]), np.max(g[1])
    assert worst_robust <= worst_single, (worst_robust, worst_single)
    # the single-speed design is the better one at its own speed: the robust one trades it away
    k = SPEEDS.index(0.025)
    assert g[0, k] < g[1, k]
