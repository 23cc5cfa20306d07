"""Regression checks of the commands on the shipped batteries: pinned modal tables and the FRCs of ``frc``.

The modal tables below are regression snapshots taken from the current code, not independent reference
values: they were printed by

    rollerbattery modal --battery examples/batteries/<name>.toml --json

(the ``f`` and ``zeta`` of the first six entries of ``modes``, rounded to 12 significant digits), with the
default parameters and no absorbers. They catch an unintended change of the model, the linearization or the
eigen-solution; a deliberate change re-takes them with the same command.
"""

import json

import pytest
from typer.testing import CliRunner

from conftest import ROOT
from rollerbattery.cli import app

BATTERIES = ROOT / "examples" / "batteries"
FOUR_ROLLERS = BATTERIES / "four_rollers_2_stages.toml"
FOUR_ROLLER_POINTS = ["P1", "P2", "P3", "P4", "A1", "A2", "C"]
TOWER = ROOT / "examples" / "towers" / "illustrative_tower.toml"

# Regression snapshot (see the module docstring): the first six natural frequencies f (cycles per unit time)
# and damping ratios zeta of each shipped battery, default parameters, no absorbers.
MODAL_SNAPSHOT = {
    "four_rollers_2_stages": {
        "f": [9.96952765621e-02, 1.52111167545e-01, 1.74415656235e-01, 3.10956764993e-01, 3.75297019891e-01,
              6.07322226547e-01],
        "zeta": [6.33935882445e-03, 1.62393894925e-02, 1.45152401944e-02, 4.52998439284e-03, 5.09128044100e-03,
                 2.06035165784e-03],
    },
    "six_rollers_unequal": {
        "f": [7.66242535597e-02, 1.11503735775e-01, 1.52188727894e-01, 1.66513091066e-01, 1.82567267813e-01,
              3.01697972341e-01],
        "zeta": [8.09783336994e-03, 1.10337972418e-02, 1.64080997649e-02, 1.47673843459e-02, 1.39955184317e-02,
                 5.25014218785e-03],
    },
    "sixteen_rollers_4_stages": {
        "f": [3.30095739220e-02, 5.00336143057e-02, 6.80293725740e-02, 8.74915379944e-02, 1.01791862395e-01,
              1.14922795612e-01],
        "zeta": [1.83778076082e-02, 2.26230027471e-02, 1.75327156192e-02, 1.41757767028e-02, 1.21021070527e-02,
                 1.09750829140e-02],
    },
    "support_4_rollers": {
        "f": [9.96654916218e-02, 1.52112588328e-01, 1.74337039169e-01, 3.11521084158e-01, 3.74984678637e-01,
              6.07155999275e-01],
        "zeta": [6.34027029824e-03, 1.62396114863e-02, 1.44994958570e-02, 4.54531655711e-03, 5.08710596935e-03,
                 2.06068726976e-03],
    },
}
N_PINNED = 6
F_RTOL = 1e-9
ZETA_RTOL = 1e-6

runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


def modal_json(battery):
    """The JSON of ``rollerbattery modal --battery FILE --json``, after checking that the command succeeded."""
    r = invoke("modal", "--battery", battery, "--json")
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def assert_matches_snapshot(name, f, zeta):
    """The first six frequencies and damping ratios equal the pinned ones (rtol 1e-9 on f, 1e-6 on zeta)."""
    pinned = MODAL_SNAPSHOT[name]
    assert len(f) >= N_PINNED and len(zeta) >= N_PINNED
    assert list(f[:N_PINNED]) == pytest.approx(pinned["f"], rel=F_RTOL, abs=0.0)
    assert list(zeta[:N_PINNED]) == pytest.approx(pinned["zeta"], rel=ZETA_RTOL, abs=0.0)


@pytest.mark.parametrize("name", [
    "four_rollers_2_stages",
    "six_rollers_unequal",
    "sixteen_rollers_4_stages",
    "support_4_rollers",
])
def test_modal_table_of_a_shipped_battery_is_pinned(name):
    """``modal --battery FILE --json``: the first six f and zeta equal the regression snapshot.

    The modes are the battery's without absorbers, numbered in increasing frequency; none of the first six
    is overdamped.
    """
    modes = modal_json(BATTERIES / f"{name}.toml")["modes"]
    assert [m["index"] for m in modes[:N_PINNED]] == list(range(1, N_PINNED + 1))
    assert not any(m["overdamped"] for m in modes[:N_PINNED])
    assert_matches_snapshot(name, [m["f"] for m in modes], [m["zeta"] for m in modes])


def test_kinetic_energy_shares_of_a_four_stage_battery():
    """The 16-roller battery's stage-D rotations are grouped by its tree: every mode's shares add up to one.

    (Its JSON once failed there: the rotations were grouped by the paper's stage names, which have no stage D.)
    """
    modes = modal_json(BATTERIES / "sixteen_rollers_4_stages.toml")["modes"]
    for m in modes:
        assert set(m["shares"]) <= {"theta_A", "theta_B", "theta_C", "vehicle", "cable", "beam", "absorbers"}
        assert sum(m["shares"].values()) == pytest.approx(1.0, abs=1e-9)


def test_frc_of_a_battery_file_resonates_at_its_modes():
    """``frc --battery F --absorbers none --json`` on the 4-roller battery: its points, peaks at its modes.

    The response is reported for the battery's own points (rollers P1..P4, hinges A1, A2, C), not the
    paper's (no P8). Without absorbers the structure is lightly damped (zeta below 2 % in its first modes),
    so the largest acceleration response peaks at a resonance: its frequency lies within 2 % of one of the
    natural frequencies that ``modal --battery F --json`` gives (the peak of a mode with damping ratio
    zeta sits within about zeta^2 of its frequency, and the default grid spacing is 0.38e-3). The same
    holds for the peak of every point's FRC.
    """
    r = invoke("frc", "--battery", FOUR_ROLLERS, "--absorbers", "none", "--load", "skew", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert list(d["peaks"]) == FOUR_ROLLER_POINTS and "P8" not in d["peaks"]
    assert d["absorbers"] == "none" and d["peaks_uncontrolled"] == d["peaks"]
    assert all(pk["amplitude"] > 0 for pk in d["peaks"].values())

    natural = [m["f"] for m in modal_json(FOUR_ROLLERS)["modes"]]

    def nearest_rel_gap(f):
        return min(abs(f - fn) / fn for fn in natural)

    largest = max(d["peaks"].values(), key=lambda pk: pk["amplitude"])
    assert largest["amplitude"] == pytest.approx(d["objective"]["peak"], rel=1e-12)
    assert nearest_rel_gap(largest["f"]) < 0.02, (largest, natural)
    for point, pk in d["peaks"].items():
        assert nearest_rel_gap(pk["f"]) < 0.02, (point, pk, natural)


def test_frc_of_a_tower_in_hz():
    """``frc --tower F --units si --absorbers none --json``: the frequencies in Hz, f_bar * omega_c.

    The peak frequencies are the model-units ones (``frc --tower F`` without ``--units``) times the
    tower's frequency scale omega_c, the scale by which ``modal --units si`` converts (no 2 pi: f_bar
    counts cycles per unit time).
    """
    from rollerbattery.tower import load_tower

    omega_c = load_tower(TOWER).scales().omega_c
    args = ("frc", "--tower", TOWER, "--absorbers", "none", "--load", "skew", "--json")
    r_si = invoke(*args, "--units", "si")
    assert r_si.exit_code == 0, r_si.output
    r_nd = invoke(*args)
    assert r_nd.exit_code == 0, r_nd.output
    si, nd = json.loads(r_si.stdout), json.loads(r_nd.stdout)
    assert si["units"]["f"] == "Hz" and si["units"]["band"] == "Hz"
    assert si["scales"]["omega_c"] == pytest.approx(omega_c, rel=1e-12)
    assert list(si["peaks"]) == list(nd["peaks"])
    first_si, first_nd = next(iter(si["peaks"].values())), next(iter(nd["peaks"].values()))
    assert first_si["f"] == pytest.approx(first_nd["f"] * omega_c, rel=1e-9, abs=0.0)
    for point in nd["peaks"]:
        assert si["peaks"][point]["f"] == pytest.approx(nd["peaks"][point]["f"] * omega_c, rel=1e-9, abs=0.0)
    assert si["band"] == pytest.approx([x * omega_c for x in nd["band"]], rel=1e-9, abs=0.0)
