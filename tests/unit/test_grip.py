"""Grip law of Eqs. 1-2: Hermite end conditions, timing, derivatives."""

import math

import numpy as np
import pytest

from rollerbattery.model.grip import GripLaw


@pytest.fixture(scope="module")
def law():
    from rollerbattery.parameters import Parameters

    return GripLaw.from_params(Parameters())


def test_timing_matches_model_notes(law):
    assert law.tau1 == pytest.approx(7.08) and law.tau3 == pytest.approx(10.16) and law.tauf == pytest.approx(17.24)
    np.testing.assert_allclose(law.arrival, [7.08, 17.16, 27.24, 37.32, 47.48, 57.56, 67.64, 77.72], atol=1e-9)
    assert law.duration == pytest.approx(112.92)
    assert law.s0 == pytest.approx(0.025 * math.tan(math.radians(5.0)))


def test_hermite_end_conditions(law):
    a = law.arrival[0]
    eps = 1e-9
    h, hd, _ = law(a + eps)
    assert h[0] == pytest.approx(law.hc_min, abs=1e-9) and hd[0] == pytest.approx(law.s0, rel=1e-6)
    h, hd, _ = law(a + law.tau1 - eps)
    assert h[0] == pytest.approx(law.hc_max, rel=1e-7) and abs(hd[0]) < 1e-8
    h, hd, _ = law(a + law.tau3 + eps)
    assert h[0] == pytest.approx(law.hc_max, rel=1e-7) and abs(hd[0]) < 1e-8
    h, hd, _ = law(a + law.tauf - eps)
    assert h[0] == pytest.approx(law.hc_min, abs=1e-9) and hd[0] == pytest.approx(-law.s0, rel=1e-6)
    assert law(a - 1.0)[0][0] == 0.0 and law(a + law.tauf + 1e-6)[0][0] == 0.0


def test_derivatives_by_finite_differences(law):
    for t in np.linspace(0, 30, 301)[1:]:
        e = 1e-5
        h0, hd, hdd = law(t)
        hp, hdp, _ = law(t + e)
        hm, hdm, _ = law(t - e)
        inside = np.array([all(abs(t - (a + s)) > 2e-5 for s in (0, law.tau1, law.tau3, law.tauf)) for a in law.arrival])
        np.testing.assert_allclose(((hp - hm) / (2 * e))[inside], hd[inside], atol=1e-9)
        np.testing.assert_allclose(((hdp - hdm) / (2 * e))[inside], hdd[inside], atol=1e-8)


def test_monotonic_ramps_and_bounds(law):
    t = np.linspace(law.arrival[0], law.arrival[0] + law.tauf, 2001)
    h = law(t)[0][:, 0]
    assert h.min() >= -1e-12 and h.max() <= law.hc_max + 1e-12
    rise = h[t < law.arrival[0] + law.tau1]
    assert np.all(np.diff(rise) >= -1e-15)


def test_bad_speed():
    from rollerbattery.parameters import Parameters

    with pytest.raises(ValueError, match="speed"):
        GripLaw.from_params(Parameters(), speed=-1.0)
