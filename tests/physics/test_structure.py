"""The generic linear-structure designer: schema, batched problem, closed-form TMD optima."""

import math
from pathlib import Path

import numpy as np
import pytest

from rollerbattery.design.evolution import evolve
from rollerbattery.design.linear import design_structure
from rollerbattery.design.structure import (StructureError, StructureProblem, den_hartog, design_to_toml, hinf_exact,
                                            load_design, load_structure, one_dof_structure, refined_peak,
                                            structure_from_dict, warburton_h2)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MUS = (0.01, 0.03, 0.1)


def base_dict(**over):
    d = {"dofs": ["x"], "M": [[1.0]], "K": [[39.48]], "load": {"x": 1.0},
         "response": {"dofs": ["x"]}, "band": {"f_min": 0.5, "f_max": 1.5, "n": 101},
         "absorbers": [{"name": "T", "dof": "x", "mass": 0.05, "f": [0.8, 1.1], "zeta": [0.0, 0.3]}]}
    d.update(over)
    return d


def x_primary(mu, f, z, w):
    """Closed-form displacement of a unit-mass, unit-stiffness primary with a TMD (omega_p = 1)."""
    za = mu * f**2 + 1j * w * 2 * z * f * mu
    return (za - mu * w**2) / ((1 - w**2 + za) * (za - mu * w**2) - za**2)


# -- schema ----------------------------------------------------------------------------------------
def test_examples_load_and_design():
    for path in sorted(EXAMPLES.glob("*.toml")):
        spec = load_structure(path)
        prob = StructureProblem(spec)
        assert np.isfinite(prob.evaluate(np.mean(prob.bounds, axis=1)))
    assert {p.name for p in EXAMPLES.glob("*.toml")} >= {"tmd_one_dof.toml", "two_storey_frame.toml"}


@pytest.mark.parametrize("over, needle", [
    ({"M": [[1.0, 0.0]]}, "M must be 1 x 1"),
    ({"M": [[-1.0]]}, "M must be positive definite"),
    ({"K": [[1.0], [2.0]]}, "K must be 1 x 1"),
    ({"load": {"y": 1.0}}, "load: unknown DOF(s) ['y']"),
    ({"load": [1.0, 2.0]}, "load must have 1 entries"),
    ({"response": {"dofs": ["z"]}}, "response.dofs: unknown ['z']; allowed: x, T"),
    ({"response": {"dofs": ["x"], "quantity": "jerk"}}, "response.quantity = 'jerk'"),
    ({"band": {"f_min": 2.0, "f_max": 1.0}}, "f_max = 1.0 must exceed f_min = 2.0"),
    ({"band": {"f_min": 0.1, "f_max": 1.0, "n": 2}}, "band.n = 2"),
    ({"objective": {"kind": "rms"}}, "objective.kind = 'rms'"),
    ({"dofs": ["x", "x"], "M": [[1, 0], [0, 1]], "K": [[1, 0], [0, 1]]}, "duplicate names ['x']"),
    ({"absorbers": [{"name": "T", "dof": "q", "mass": 0.05, "f": [0.8, 1.1], "zeta": [0.0, 0.3]}]},
     "absorbers[0] (T).dof = 'q': unknown DOF"),
    ({"absorbers": [{"name": "T", "dof": "x", "mass": 0.05, "f": [1.1, 0.8], "zeta": [0.0, 0.3]}]},
     "absorbers.0.f"),
    ({"absorbers": [{"name": "T", "dof": "x", "mass": -1, "f": [0.8, 1.1], "zeta": [0.0, 0.3]}]},
     "absorbers.0.mass = -1"),
    ({"absorbers": []}, "absorbers"),
    ({"stiffness": 3}, "stiffness: unknown key"),
])
def test_schema_errors_name_the_key(over, needle):
    with pytest.raises(StructureError) as e:
        structure_from_dict(base_dict(**over), source="s.toml")
    msg = str(e.value)
    assert msg.startswith("invalid structure in s.toml") and needle in msg, msg


def test_missing_keys_and_bad_file(tmp_path):
    with pytest.raises(StructureError, match="K: missing required value"):
        structure_from_dict({k: v for k, v in base_dict().items() if k != "K"})
    bad = tmp_path / "bad.toml"
    bad.write_text("dofs = [\n")
    with pytest.raises(StructureError, match="bad.toml is not valid TOML"):
        load_structure(bad)
    with pytest.raises(StructureError, match="cannot read structure file"):
        load_structure(tmp_path / "missing.toml")


# -- the problem -----------------------------------------------------------------------------------
def test_modal_matches_direct_and_closed_form():
    spec = load_structure(EXAMPLES / "two_storey_frame.toml")
    rng = np.random.default_rng(0)
    lo, hi = np.array(StructureProblem(spec).bounds).T
    X = lo + rng.random((6, len(lo))) * (hi - lo)
    modal = StructureProblem(spec).complex_response(X)
    direct = StructureProblem(spec, method="direct").complex_response(X)
    assert np.max(np.abs(modal - direct)) <= 1e-9 * np.max(np.abs(direct))

    mu, f, z = 0.05, 0.93, 0.12
    prob = StructureProblem(one_dof_structure(mu, "peak", f_p=1 / (2 * np.pi)))  # omega_p = 1
    X1 = prob.complex_response([f / (2 * np.pi), z])[0, 0]
    np.testing.assert_allclose(X1, x_primary(mu, f, z, prob.omega), rtol=1e-10)


def test_batch_equals_single_and_penalties():
    prob = StructureProblem(load_structure(EXAMPLES / "two_storey_frame.toml"))
    rng = np.random.default_rng(1)
    lo, hi = np.array(prob.bounds).T
    X = lo + rng.random((7, len(lo))) * (hi - lo)
    batch = prob.evaluate_batch(X)
    np.testing.assert_allclose(batch, [prob.evaluate(x) for x in X], rtol=1e-12)
    X[2, 0] = -1.0
    X[4, 1] = np.nan
    out = prob.evaluate_batch(X)
    assert np.isinf(out[2]) and np.isinf(out[4]) and np.all(np.isfinite(out[[0, 1, 3, 5, 6]]))
    with pytest.raises(ValueError, match="shape"):
        prob.evaluate([1.0])


def test_objective_kinds_and_uncontrolled():
    spec = load_structure(EXAMPLES / "two_storey_frame.toml")
    x = np.array([0.76, 0.1, 1.8, 0.06])
    area, peak, h2 = (StructureProblem(spec, kind=k) for k in ("area", "peak", "h2"))
    amp = area.amplitudes(x)[0]
    f = area.freqs
    assert area.evaluate(x) == pytest.approx(sum(np.trapezoid(a, f) for a in amp), rel=1e-12)
    assert h2.evaluate(x) == pytest.approx(sum(np.trapezoid(a**2, f) for a in amp), rel=1e-12)
    assert amp.max() <= peak.evaluate(x) <= amp.max() * 1.001
    assert area.uncontrolled_objective() > area.evaluate(x) > 0
    res = area.response(x)
    assert res.outputs == ("x1", "x2") and res.amplitude("acceleration").shape == (2, len(f))
    with pytest.raises(ValueError, match="allowed: area, peak, h2"):
        StructureProblem(spec, kind="rms")


def test_refined_peak_is_exact_for_a_parabola_and_sharp_for_a_resonance():
    x = np.linspace(-1, 1, 11) + 0.037
    y = 2.0 - 3.0 * (x - 0.0123) ** 2
    assert refined_peak(y) == pytest.approx(2.0, rel=1e-13)
    w = np.linspace(0.5013, 1.5, 401)  # peak (0.9975) between grid points
    a = 1 / np.abs(1 - w**2 + 2j * 0.05 * w)
    exact = 1 / (2 * 0.05 * np.sqrt(1 - 0.05**2))
    assert abs(refined_peak(a) / exact - 1) < 1e-6 < 1e-5 < abs(a.max() / exact - 1)
    assert refined_peak(np.array([3.0, 2.0, 1.0])) == 3.0  # monotone: the end point


def test_design_file_round_trip(tmp_path):
    prob = StructureProblem(load_structure(EXAMPLES / "two_storey_frame.toml"))
    x = np.array([0.76, 0.1, 1.8, 0.06])
    path = tmp_path / "d.toml"
    path.write_text(design_to_toml(prob.absorbers_from_x(x)))
    d = load_design(path, prob)
    np.testing.assert_array_equal(prob.x_from_absorbers(d), x)
    path.write_text("[absorbers.other]\nf = 1.0\nzeta = 0.1\n")
    with pytest.raises(StructureError, match="do not match"):
        load_design(path, prob)


# -- closed-form optima ----------------------------------------------------------------------------
def _peak_numeric(mu, f, z):
    from scipy.optimize import minimize_scalar

    w = np.linspace(0.5, 1.5, 2001)
    a = np.abs(x_primary(mu, f, z, w))
    best = 0.0
    for i in np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] >= a[2:])) + 1:
        r = minimize_scalar(lambda t: -abs(x_primary(mu, f, z, t)), bounds=(w[i - 1], w[i + 1]), method="bounded",
                            options={"xatol": 1e-12})
        best = max(best, -r.fun)
    return best


@pytest.mark.parametrize("mu", MUS)
def test_hinf_exact_is_the_minimax(mu):
    """Independent check of the Nishihara-Asami closed form: every nearby tuning has a higher peak."""
    f, z = hinf_exact(mu)
    p0 = _peak_numeric(mu, f, z)
    for df, dz in ((1e-3, 0), (-1e-3, 0), (0, 1e-2), (0, -1e-2), (1e-3, 1e-2), (-1e-3, -1e-2)):
        assert _peak_numeric(mu, f * (1 + df), z * (1 + dz)) > p0
    # Den Hartog's equal-peak formulas are an approximation of it (0.45 % in zeta at mu = 0.1)
    fd, zd = den_hartog(mu)
    assert abs(fd / f - 1) < 5e-5 and 0 < 1 - zd / z < 5e-3


@pytest.mark.parametrize("mu", MUS)
def test_warburton_is_the_h2_minimum(mu):
    from scipy.integrate import quad

    def h2(f, z):
        return quad(lambda w: abs(x_primary(mu, f, z, w)) ** 2, 0, np.inf, limit=400, epsrel=1e-12)[0]
    f, z = warburton_h2(mu)
    h0 = h2(f, z)
    for df, dz in ((1e-3, 0), (-1e-3, 0), (0, 1e-2), (0, -1e-2)):
        assert h2(f * (1 + df), z * (1 + dz)) > h0


@pytest.mark.parametrize("mu", MUS)
def test_designer_recovers_den_hartog_peak_optimum(mu):
    prob = StructureProblem(one_dof_structure(mu, "peak", f_p=2.0))  # f_p = 2: checks the scaling too
    r = evolve(prob.evaluate_batch, prob.bounds, popsize=25, generations=60, seed=0)
    f, z = r.x[0] / 2.0, r.x[1]
    fe, ze = hinf_exact(mu)
    assert abs(f / fe - 1) < 1e-4 and abs(z / ze - 1) < 2e-3  # the exact H-infinity optimum
    fd, zd = den_hartog(mu)
    assert abs(f / fd - 1) < 0.01 and abs(z / zd - 1) < 0.01  # Den Hartog's formulas, to 1 %


@pytest.mark.parametrize("mu", MUS)
def test_designer_recovers_warburton_h2_optimum(mu):
    prob = StructureProblem(one_dof_structure(mu, "h2", band=(0.0, 10.0, 6001)))
    r = evolve(prob.evaluate_batch, prob.bounds, popsize=25, generations=40, seed=0)
    fw, zw = warburton_h2(mu)
    assert abs(r.x[0] / fw - 1) < 1e-3 and abs(r.x[1] / zw - 1) < 5e-3
    assert abs(r.x[0] / fw - 1) < 0.01 and abs(r.x[1] / zw - 1) < 0.01


def test_design_structure_result(tmp_path):
    d = design_structure(EXAMPLES / "tmd_one_dof.toml", generations=40, seed=2)
    j = d.to_json_dict()
    assert set(j) == {"absorbers", "objective", "objective_uncontrolled", "objective_paper", "generations", "wall_s"}
    assert set(j["absorbers"]) == {"TMD"} and j["objective_paper"] is None and j["generations"] == 40
    assert j["objective_uncontrolled"] is None  # undamped primary, resonance on the grid: infinite
    fe, ze = hinf_exact(0.05)
    assert abs(j["absorbers"]["TMD"]["f"] / fe - 1) < 1e-3 and abs(j["absorbers"]["TMD"]["zeta"] / ze - 1) < 0.01
    again = design_structure(EXAMPLES / "tmd_one_dof.toml", generations=40, seed=2)
    assert again.to_json_dict()["absorbers"] == j["absorbers"] and again.objective == d.objective
    assert math.isfinite(d.objective)


def test_problems_implement_the_design_protocol():
    """The structure problem, like the battery's and the nonlinear objective, is a DesignProblem."""
    from rollerbattery.design.problem import DesignProblem

    prob = StructureProblem(load_structure(EXAMPLES / "two_storey_frame.toml"))
    assert isinstance(prob, DesignProblem)
    assert prob.absorbers == ("TMD_top", "TMD_first")
    assert prob.names == ["f_TMD_top", "zeta_TMD_top", "f_TMD_first", "zeta_TMD_first"]
    X = np.mean(prob.bounds, axis=1)[None, :]
    values, reasons = prob.evaluate_with_reasons(X)
    np.testing.assert_array_equal(values, prob.evaluate_batch(X))
    assert reasons is None and set(prob.absorbers_from_x(X[0])) == set(prob.absorbers)
