"""The shipped robust design (max over 0.015-0.035 of Gamma / Gamma_uncontrolled) beats no absorbers at
every design speed, and its worst ratio is below that of the design tuned at 0.025 alone (both shipped in
examples/designs/, both evaluated here in the current model)."""

import numpy as np

from conftest import ROOT
from rollerbattery.study.sweep import speed_sweep

SPEEDS = (0.015, 0.02, 0.025, 0.03, 0.035)


def test_robust_design_beats_no_absorbers_at_every_design_speed():
    single = ROOT / "examples" / "designs" / "nonlinear_design_v0025.toml"
    robust = ROOT / "examples" / "designs" / "robust_design_0015_0035.toml"
    sw = speed_sweep(["none", str(single), str(robust)], SPEEDS)
    assert (sw.dataset["status"].values == 0).all()
    ratio = sw.ratio()["gamma_ratio"].values  # (design, speed)
    assert np.all(ratio[2] < 1.0), ratio[2]
    # the single-speed design is worse than no absorbers at 0.035, and its worst ratio is the larger one
    assert ratio[1].max() > 1.0 > ratio[2].max(), (ratio[1], ratio[2])
    # it is the better one at its own speed: the robust one trades that away
    k = SPEEDS.index(0.025)
    g = sw.dataset["Gamma"].values
    assert g[1, k] < g[2, k]


def test_shipped_package_copies_equal_the_examples():
    from importlib import resources

    for name in ("robust_design_0015_0035.toml", "nonlinear_design_v0025.toml"):
        shipped = resources.files("rollerbattery.data").joinpath("designs", name).read_text(encoding="utf-8")
        assert shipped == (ROOT / "examples" / "designs" / name).read_text(encoding="utf-8"), (
            f"cp examples/designs/{name} src/rollerbattery/data/designs/{name}")
