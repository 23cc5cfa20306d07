"""Roller contact forces along a transit: the stretch of the contact springs and the static loads."""

import numpy as np
import pytest

from conftest import ROOT
from rollerbattery.battery import load_tree
from rollerbattery.model.statics import roller_loads
from rollerbattery.model.system import System
from rollerbattery.parameters import Parameters
from rollerbattery.transit.contact import contact_forces, contact_stretch
from rollerbattery.transit.simulate import simulate_transit


@pytest.fixture(scope="module")
def uncontrolled():
    p = Parameters().with_absorbers(None)
    return p, simulate_transit(p, 0.025)


def test_contact_spring_energy_is_half_k_e_squared(uncontrolled):
    """Without absorbers the battery element's potential is the contact springs' alone: V = 1/2 K sum e_i^2.

    V comes from the symbolic element (the generated ``battery_energy``), e_i from the roller positions of
    ``battery_points``: two outputs of the one definition that must agree at every sample.
    """
    p, r = uncontrolled
    s = System(p, vehicle=True)
    e = contact_stretch(s, r.q, r.h)
    gen = s._gen
    z = np.zeros(s.A_battery.shape[0])
    V = np.array([gen.battery_energy(s.A_battery @ q, z, h, 0 * h, 0 * h, s.p_battery)[4] for q, h in zip(r.q, r.h)])
    K = p.cable.contact_stiffness
    np.testing.assert_allclose(0.5 * K * (e**2).sum(axis=1), V, rtol=1e-9, atol=1e-14 * V.max())
    # the stretch is not trivially small: the grip loads the springs
    assert np.abs(e).max() > 1e-3


def test_contact_forces_start_at_the_static_loads(uncontrolled):
    """At rest (t = 0) every contact force is the static load; the paper's symmetric tree loads its rollers equally."""
    p, r = uncontrolled
    F0 = roller_loads(p)
    np.testing.assert_allclose(r.contact_force[0], F0, rtol=1e-12)
    # the transit's forces (sheave positions from its sampled point kinematics) are those of the element's
    # battery_points evaluated here
    ref = contact_forces(System(p, vehicle=True), r.q, r.h)
    np.testing.assert_allclose(r.contact_force, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(F0, F0.mean(), rtol=1e-12)
    assert r.contact_force.shape == r.h.shape
    tab = r.contact_table()
    assert list(tab) == list(r.rollers)
    for k, row in enumerate(tab.values()):
        assert row["static"] == F0[k]
        assert row["min"] <= F0[k] <= row["max"]
        assert row["margin"] == pytest.approx(row["min"] / F0[k]) and row["amplification"] >= 1.0


def _presses_harder_as_the_grip_arrives(r, p):
    """As the grip starts under P1 (the first third of its rise) it pushes the roller away from the rope faster
    than the battery follows, so the spring is compressed and P1 presses harder than its static load (2.27 times
    at the peak for the paper's battery); with the spring force's sign reversed it would press less."""
    tau1 = p.grip.ramp_lc1 / (2 * r.speed)
    t_on = r.time[np.argmax(r.h[:, 0] > 0)]
    early = (r.time >= t_on) & (r.time <= t_on + tau1 / 3)
    return early.any() and r.contact_force[early, 0].max() > 1.5 * r.static_load[0]


def test_contact_force_sign_follows_the_grip(uncontrolled):
    p, r = uncontrolled
    assert _presses_harder_as_the_grip_arrives(r, p)


def test_support_battery_presses_the_other_way():
    """A support battery's grip pushes its rollers down (-e2); its contact force must peak under the grip too."""
    p = Parameters().with_battery(load_tree(ROOT / "examples" / "batteries" / "support_4_rollers.toml"))
    r = simulate_transit(p, 0.025)
    assert r.ok and _presses_harder_as_the_grip_arrives(r, p)


def test_contact_in_the_json_and_the_dataset(uncontrolled):
    _, r = uncontrolled
    d = r.to_dict()
    assert set(d["contact"]["P1"]) == {"static", "min", "max", "amplification", "margin"}
    ds = r.to_dataset()
    assert ds["contact_force"].dims == ("time", "roller") and list(ds["roller"].values) == list(r.rollers)
