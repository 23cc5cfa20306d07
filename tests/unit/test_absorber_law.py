"""Absorber laws (Eqs. 6-7) from the generated element forces."""

import numpy as np
import pytest

from rollerbattery.model.absorber_law import absorber_forces, force_cycle
from rollerbattery.parameters import Absorber


def _ab(**kw):
    return Absorber(mass=0.5, f=0.2, zeta=0.05, **kw)


def test_small_and_large_stroke_stiffness():
    a = _ab(xi_k=0.6, x=0.01)
    s, _ = absorber_forces(a, np.array([1e-6, 1.0]), np.zeros(2))
    k = a.stiffness
    assert -s[0] / 1e-6 == pytest.approx(k * (1 - 0.6), rel=1e-7)
    assert -s[1] / 1.0 == pytest.approx(k, rel=1e-12)


def test_damping_law():
    a = _ab(xi_d=-0.4, x=0.02)
    for d in (0.0, 0.01, 0.05):
        _, f = absorber_forces(a, np.array([d]), np.array([0.3]))
        g = np.exp(-d**2 / 0.02**2)
        assert f[0] == pytest.approx(-a.damping * (1 + 0.4 * g) * 0.3, rel=1e-12)


def test_zero_xi_is_the_linear_absorber_exactly():
    a = _ab()
    d = np.linspace(-0.1, 0.1, 11)
    v = np.linspace(0.2, -0.2, 11)
    s, f = absorber_forces(a, d, v)
    np.testing.assert_array_equal(s, -a.stiffness * d)
    np.testing.assert_array_equal(f, -a.damping * v)


def test_cycle_dissipation_of_a_linear_damper():
    a = _ab()
    c = force_cycle(a, amplitude=0.01, n=2000)
    w = 2 * np.pi * a.f
    assert c.dissipated == pytest.approx(np.pi * a.damping * w * 0.01**2, rel=1e-5)
    d = c.to_dict()
    assert d["secant_stiffness"] == pytest.approx(a.stiffness, rel=1e-9)


def test_cycle_refuses_bad_input():
    with pytest.raises(ValueError, match="amplitude"):
        force_cycle(_ab(), amplitude=0.0)
    with pytest.raises(ValueError, match="frequency"):
        force_cycle(_ab(), amplitude=0.1, frequency=-1.0)
