"""Tests of rollerbattery.units: scales, SI conversion, input validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollerbattery.units import QUANTITIES, SI_UNITS, Scales

L, EI, RHOA = 3.0, 2e8, 400.0
OMEGA = math.sqrt(EI / (RHOA * L**4))


@pytest.fixture
def scales() -> Scales:
    return Scales(beam_length=L, bending_stiffness=EI, mass_per_length=RHOA)


def test_quantity_names_cover_the_brief():
    assert set(QUANTITIES) == {
        "length", "time", "frequency", "angular_frequency", "mass", "mass_per_length",
        "force", "tension", "stiffness", "damping", "speed", "acceleration", "angle",
    }
    assert set(SI_UNITS) == set(QUANTITIES)


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_round_trip_float(scales, quantity):
    for x in (0.0, 1.0, -2.5e-3, 0.059, 123.456):
        y = scales.to_si(x, quantity)
        assert isinstance(y, float)
        back = scales.from_si(y, quantity)
        assert isinstance(back, float)
        assert back == pytest.approx(x, rel=1e-14, abs=0.0)


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_round_trip_array(scales, quantity):
    x = np.array([[0.0, 1e-3, -0.5], [2.0, 0.321, 7.0]])
    y = scales.to_si(x, quantity)
    assert isinstance(y, np.ndarray) and y.shape == x.shape
    np.testing.assert_allclose(scales.from_si(y, quantity), x, rtol=1e-14, atol=0.0)
    # SI -> nondimensional -> SI as well
    np.testing.assert_allclose(scales.to_si(scales.from_si(x, quantity), quantity), x, rtol=1e-14, atol=0.0)


@pytest.mark.parametrize("quantity", [q for q in QUANTITIES if q != "angle"])
def test_conversion_is_not_identity(scales, quantity):
    # with these scales no unit is 1, so a broken mapping to "angle" would be caught
    assert scales.to_si(1.0, quantity) != pytest.approx(1.0)


def test_closed_form_scales(scales):
    assert scales.omega_c == pytest.approx(math.sqrt(2e8 / (400 * 81)), rel=1e-15)
    assert scales.time == pytest.approx(1 / OMEGA, rel=1e-15)
    assert scales.length == L
    assert scales.mass == pytest.approx(RHOA * L, rel=1e-15)
    assert scales.force == pytest.approx(EI / L**2, rel=1e-15)
    assert scales.stiffness == pytest.approx(EI / L**3, rel=1e-15)
    assert scales.speed == pytest.approx(L * OMEGA, rel=1e-15)
    assert scales.acceleration == pytest.approx(L * OMEGA**2, rel=1e-15)
    assert scales.damping == pytest.approx(RHOA * L * OMEGA, rel=1e-15)


def test_closed_form_conversions(scales):
    assert scales.to_si(1e-3, "acceleration") == pytest.approx(1e-3 * 3 * OMEGA**2, rel=1e-14)
    assert scales.to_si(0.059, "frequency") == pytest.approx(0.059 * OMEGA, rel=1e-14)  # Hz, no 1/(2 pi)
    assert scales.to_si(2 * math.pi * 0.059, "angular_frequency") == pytest.approx(2 * math.pi * 0.059 * OMEGA)
    assert scales.to_si(0.009, "tension") == pytest.approx(0.009 * EI / L**2, rel=1e-14)
    assert scales.to_si(0.009, "force") == scales.to_si(0.009, "tension")
    assert scales.to_si(0.031, "mass_per_length") == pytest.approx(0.031 * RHOA, rel=1e-14)
    assert scales.to_si(0.107, "stiffness") == pytest.approx(0.107 * EI / L**3, rel=1e-14)
    assert scales.to_si(1.05, "mass") == pytest.approx(1.05 * RHOA * L, rel=1e-14)
    assert scales.to_si(10.0, "time") == pytest.approx(10.0 / OMEGA, rel=1e-14)
    assert scales.to_si(0.025, "speed") == pytest.approx(0.025 * L * OMEGA, rel=1e-14)
    assert scales.to_si(0.3, "angle") == 0.3
    assert scales.from_si(3.0, "length") == pytest.approx(1.0)
    assert scales.from_si(0.059 * OMEGA, "frequency") == pytest.approx(0.059, rel=1e-14)


def test_units_are_consistent(scales):
    assert scales.force == pytest.approx(scales.mass * scales.acceleration, rel=1e-14)
    assert scales.damping == pytest.approx(scales.stiffness * scales.time, rel=1e-14)
    assert scales.stiffness == pytest.approx(scales.mass * scales.omega_c**2, rel=1e-14)
    assert scales.speed == pytest.approx(scales.length / scales.time, rel=1e-14)


def test_absorber_stiffness_in_si(scales):
    # k = (2 pi f)^2 m holds in both unit systems when f is converted to Hz and m to kg
    f_bar, m_bar = 0.321, 0.003193
    k_bar = (2 * math.pi * f_bar) ** 2 * m_bar
    k_si = (2 * math.pi * scales.to_si(f_bar, "frequency")) ** 2 * scales.to_si(m_bar, "mass")
    assert scales.to_si(k_bar, "stiffness") == pytest.approx(k_si, rel=1e-13)


def test_list_input_gives_array(scales):
    out = scales.to_si([1.0, 2.0], "length")
    assert isinstance(out, np.ndarray)
    np.testing.assert_allclose(out, [3.0, 6.0])


def test_scales_are_frozen_and_stored_as_float(scales):
    with pytest.raises(AttributeError):
        scales.beam_length = 4.0  # type: ignore[misc]
    s = Scales(beam_length=np.float64(3), bending_stiffness=200_000_000, mass_per_length=400)
    assert type(s.bending_stiffness) is float and s == scales


FIELDS = ("beam_length", "bending_stiffness", "mass_per_length")


@pytest.mark.parametrize("field", FIELDS)
@pytest.mark.parametrize("bad", [-1.0, 0.0, float("nan"), float("inf"), -float("inf")])
def test_refused_values_name_the_field(field, bad):
    kwargs = {"beam_length": L, "bending_stiffness": EI, "mass_per_length": RHOA, field: bad}
    with pytest.raises(ValueError) as info:
        Scales(**kwargs)
    msg = str(info.value)
    assert field in msg
    assert repr(bad) in msg
    assert "> 0, finite" in msg


@pytest.mark.parametrize("bad", ["3.0", True, None])
def test_non_numbers_are_refused(bad):
    with pytest.raises(TypeError, match="beam_length"):
        Scales(beam_length=bad, bending_stiffness=EI, mass_per_length=RHOA)


@pytest.mark.parametrize("method", ["to_si", "from_si", "scale"])
def test_unknown_quantity(scales, method):
    args = (1.0, "velocity") if method != "scale" else ("velocity",)
    with pytest.raises(ValueError) as info:
        getattr(scales, method)(*args)
    msg = str(info.value)
    assert "'velocity'" in msg
    for name in QUANTITIES:
        assert name in msg
