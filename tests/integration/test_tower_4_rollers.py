"""The 4-roller illustrative tower (examples/towers/illustrative_tower_4_rollers.toml) run in SI units.

The tower is illustrative_tower.toml with the 4-roller, 2-stage battery illustrative_battery_4_rollers.toml
(C -> A1, A2 -> P1..P4, pitch 0.5 m): the same beam, hence the same scales. Each command runs once per
module (modal, static and transit with --tower --units si --json; modal also nondimensional).
"""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import ROOT
from rollerbattery.cli import app
from rollerbattery.tower import load_tower
from rollerbattery.transit.status import TransitStatus

TOWER = ROOT / "examples" / "towers" / "illustrative_tower_4_rollers.toml"
ROLLERS = ("P1", "P2", "P3", "P4")

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def tower():
    return load_tower(TOWER)


def run_json(command, *extra):
    r = invoke(command, "--tower", TOWER, *extra, "--json")
    return r, (json.loads(r.stdout) if r.exit_code == 0 else None)


def test_tower_loads_with_its_4_roller_battery(tower):
    assert len(tower.battery.rollers) == 4 and [b.name for b in tower.battery.balancers] == ["C", "A1", "A2"]
    tree = tower.to_parameters().tree
    assert tree.roller_names == ROLLERS
    assert set(tree.balancer_names) == {"A1", "A2", "C"}
    # the same beam as the 8-roller illustrative tower: the same scales
    assert tower.scales() == load_tower(ROOT / "examples" / "towers" / "illustrative_tower.toml").scales()


def test_modal_si_frequencies_are_the_nondimensional_ones_times_omega_c(tower):
    r0, nd = run_json("modal")
    r1, si = run_json("modal", "--units", "si")
    assert r0.exit_code == 0 and r1.exit_code == 0, r0.output + r1.output
    assert si["units"]["f"] == "Hz" and len(si["modes"]) == len(nd["modes"]) > 0
    w = tower.scales().omega_c  # f [Hz] = f_bar omega_c (rollerbattery.units; tests/physics/test_si_tower.py)
    for a, b in zip(nd["modes"], si["modes"]):
        assert b["f"] == pytest.approx(a["f"] * w, rel=1e-9, abs=0.0)
    assert si["modes"][0]["f"] > 0


def test_static_si_loads_balance_the_rope_and_are_equal(tower):
    r, d = run_json("static", "--units", "si")
    assert r.exit_code == 0, r.output
    si = d["si"]
    assert si["unit"] == "N" and tuple(si["loads"]) == ROLLERS
    T, alpha = tower.rope.tension, tower.battery.deviation
    rope = 2.0 * T * math.sin(alpha / 2.0)
    total = np.sum([si["load_vectors"][p] for p in ROLLERS], axis=0)
    # the vector sum is the rope resultant 2 T sin(alpha/2) along e2 (compression: towards +e2)
    assert np.linalg.norm(total) == pytest.approx(rope, rel=1e-9, abs=0.0)
    assert total[1] == pytest.approx(rope, rel=1e-9, abs=0.0) and abs(total[0]) <= 1e-9 * rope
    for p in ROLLERS:  # each load is the magnitude of its vector
        assert si["loads"][p] == pytest.approx(float(np.linalg.norm(si["load_vectors"][p])), rel=1e-9, abs=0.0)
    loads = [si["loads"][p] for p in ROLLERS]
    assert max(loads) == pytest.approx(min(loads), rel=1e-9, abs=0.0)  # the symmetric, equal-armed tree


def test_transit_si_succeeds_with_a_finite_positive_gamma():
    r, d = run_json("transit", "--units", "si")
    assert r.exit_code == 0, r.output
    assert d["status"] == TransitStatus.SUCCESS and d["units"]["system"] == "SI"
    assert d["gamma"] is not None and math.isfinite(d["gamma"]) and d["gamma"] > 0
    assert d["speed"] == pytest.approx(6.0, rel=1e-12)  # the tower's line speed, in m/s
    assert set(d["points"]) == {*ROLLERS, "A1", "A2", "C"}
