"""Transit at accepted but unusual parameters: overdamped modes, nearly defective operators, failures as statuses."""

import functools
import json
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

from rollerbattery.model.system import POINTS, System
from rollerbattery.model.transit_equations import TransitEquations
from rollerbattery.parameters import ParameterError, Parameters
from rollerbattery.transit import prepare as preparation
from rollerbattery.transit import simulate
from rollerbattery.transit.batch import TransitBatch
from rollerbattery.transit.operators import COND_MAX, OperatorError, element_operators
from rollerbattery.transit.prepare import prepare
from rollerbattery.transit.simulate import Solver, simulate_transit
from rollerbattery.transit.status import TransitStatus

BS3 = Solver(method="bs3", rtol=1e-5, atol=1e-9)
"""The explicit check of the exponential integrator (as in test_transit.py): its peaks are within 5e-4 of
bs3 at rtol 1e-8 for an overdamped suspension (zeta_b = 1.5), so it is the reference here."""

PEAK_TOL = 0.01
"""Largest relative difference of Max(|a|) between etd4 and bs3 for an overdamped or critically damped
suspension. With the default zeta_b = 0.07 the two agree to 0.5 % (test_transit.py). A strong hanger damper
acting on the light cable nodes is stiff, and the part of it that changes along a cable element (the grip
moves between the element's nodes) is in the remainder rather than in the operator: at the default
tolerance zeta_b = 0.7 comes out 0.7 % off bs3, zeta_b = 1.5 1.8 % (0.5 % with 8 operators per element,
1e-5 with rtol 1e-5). An error in the real eigenvalues or in the padding is far larger than 1 %."""


def _reconstruct(ops, k):
    """A_k = sum_j wgt_j Re(V_j lam_j W_j) of operator k, shape (2n, 2n)."""
    V = ops.VrT[k].T + 1j * ops.ViT[k].T
    W = ops.Wr[k] + 1j * ops.Wi[k]
    return ((V * (ops.wgt[k] * ops.lam[k])) @ W).real


def _state_matrix(J):
    n = J.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:] = J
    return A


@pytest.fixture(scope="module")
def overdamped():
    return Parameters().replace(cabin={"suspension_damping_ratio": 0.7}).with_absorbers(None)


def test_real_eigenvalues_and_padding_reproduce_the_operators(overdamped):
    """zeta_b = 0.7: real eigenvalues on most elements, none where the grip hangs next to a support."""
    ops = prepare(overdamped).operators
    n_real = (ops.wgt == 1).sum(axis=1)
    padded = (ops.wgt == 0).sum(axis=1)
    assert n_real.max() > n_real.min() and padded.max() > 0  # the case that could not be stacked
    for k in range(ops.lam.shape[0]):
        A = _state_matrix(ops.J[k])
        np.testing.assert_allclose(_reconstruct(ops, k), A, atol=1e-9 * np.abs(A).max())
        pad = ops.wgt[k] == 0
        assert np.all(ops.lam[k, pad] == -1.0)
        for arr in (ops.VrT, ops.ViT, ops.Wr, ops.Wi):
            assert not arr[k, pad].any()
        assert np.all(ops.lam[k, ops.wgt[k] == 1].imag == 0)


@pytest.mark.parametrize("zeta,solver", [(0.7, Solver()), (1.5, Solver(subdivisions=8))], ids=["0.7", "1.5"])
def test_overdamped_suspension_agrees_with_bs3(zeta, solver):
    p = Parameters().replace(cabin={"suspension_damping_ratio": zeta}).with_absorbers(None)
    a = simulate_transit(p, solver=solver)
    b = simulate_transit(p, solver=BS3)
    assert a.ok and b.ok, (a.message, b.message)
    assert np.abs(a.max / b.max - 1).max() < PEAK_TOL
    assert abs(a.gamma / b.gamma - 1) < 0.1 * PEAK_TOL


def _critical_suspension_damping(lo=0.1, hi=0.15):
    """zeta_b at which one operator's eigenvalue pair turns real (a double real eigenvalue), by bisection.

    Returns (zeta_b, cond) with cond the condition number of that operator's eigenvectors there.
    """
    base = Parameters().with_absorbers(None)

    def operator_matrix(z, e=None, t=None):
        eq = TransitEquations(System(base.replace(cabin={"suspension_damping_ratio": z}), vehicle=True))
        n, nt = eq.system.n, eq.node_times
        items = [(e, t)] if e is not None else [
            (k, nt[k] + (j + 0.5) * (nt[k + 1] - nt[k]) / 2) for k in range(len(nt) - 1) for j in range(2)]
        out = []
        for k, tk in items:
            J = np.zeros((n, 2 * n))
            eq.kernels.transit_jacobian(tk, k, 1e-7, eq.data, eq.work(), J)
            out.append((k, tk, _state_matrix(J)))
        return out

    def n_real(A):
        return int(np.sum(np.linalg.eigvals(A).imag == 0))

    # an operator whose number of real eigenvalues differs between lo and hi
    e, t = next((k, tk) for (k, tk, A), (_, _, B) in zip(operator_matrix(lo), operator_matrix(hi))
                if n_real(A) != n_real(B))
    c_lo = n_real(operator_matrix(lo, e, t)[0][2])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if n_real(operator_matrix(mid, e, t)[0][2]) == c_lo:
            lo = mid
        else:
            hi = mid
    A = operator_matrix(hi, e, t)[0][2]
    return hi, float(np.linalg.cond(np.linalg.eig(A)[1]))


def test_critically_damped_operator_is_accurate():
    """At the critical suspension damping of one operator its eigenvectors are ill-conditioned, still accurate."""
    z, cond = _critical_suspension_damping()
    assert cond > 1e5  # a nearly double real eigenvalue (a regular operator has cond ~ 200)
    p = Parameters().replace(cabin={"suspension_damping_ratio": z}).with_absorbers(None)
    a = simulate_transit(p)
    b = simulate_transit(p, solver=BS3)
    assert a.ok and b.ok, (a.message, b.message)
    assert np.abs(a.max / b.max - 1).max() < PEAK_TOL


def _fake_equations(J):
    """The minimum of TransitEquations that element_operators uses, with a fixed Jacobian (n, 2n)."""
    n = J.shape[0]

    def jacobian(t, e, eps, data, work, out):
        out[:] = J

    return SimpleNamespace(system=SimpleNamespace(n=n), node_times=np.array([0.0, 1.0, 2.0]),
                           kernels=SimpleNamespace(transit_jacobian=jacobian), data=(), work=lambda: (),
                           grip_influence=lambda: np.zeros((n, 8)))


@pytest.mark.parametrize("J", [
    np.array([[-1.0, -2.0]]),  # critically damped oscillator: lambda = -1 twice, one eigenvector
    np.array([[-1.0, 1.0, -2.0, 0.0], [0.0, -1.0, 0.0, -2.0]]),  # two coupled ones: a 4 x 4 Jordan block
], ids=["double", "quadruple"])
def test_defective_operator_is_replaced_by_a_consistent_nearby_one(J):
    ops = element_operators(_fake_equations(J), 2)
    assert np.all(ops.cond <= COND_MAX)
    assert not np.array_equal(ops.J[0], J) and np.abs(ops.J[0] - J).max() < 1e-5  # damping columns only
    assert np.array_equal(ops.J[0][:, :1], J[:, :1])
    for k in range(ops.lam.shape[0]):  # the remainder uses the same operator as the exponential
        A = _state_matrix(ops.J[k])
        np.testing.assert_allclose(_reconstruct(ops, k), A, atol=1e-6)


def test_operators_that_cannot_be_built_are_errors_not_crashes():
    with pytest.raises(OperatorError, match="not finite"):
        element_operators(_fake_equations(np.array([[np.nan, -1.0]])), 1)
    with pytest.raises(OperatorError, match="zero eigenvalue"):
        element_operators(_fake_equations(np.array([[0.0, -1.0]])), 1)  # no stiffness: lambda = 0


def _no_operators(*args, **kwargs):
    raise OperatorError("cable element 0: test")


def test_missing_operators_are_a_status(params, monkeypatch):
    monkeypatch.setattr(preparation, "cached_operators", _no_operators)
    r = simulate_transit(params, absorbers="none")
    assert r.status == TransitStatus.NO_OPERATORS and not r.ok and "bs3" in r.message
    assert np.isnan(r.gamma) and np.isnan(r.mean).all() and np.isnan(r.max).all()
    assert r.counts["nfev"] == 0 and r.solver["method"] == "etd4"


@pytest.mark.parametrize("field,value", [("mass", 1e-3), ("mass", 1e-6)])
def test_light_cabin_is_at_rest(params, field, value):
    """The cabin's weight and the suspension's preload cancel to rounding; divided by a light cabin's mass."""
    p = params.replace(cabin={field: value}).with_absorbers(None)
    TransitEquations(System(p, vehicle=True)).grip_influence()
    r = simulate_transit(p, solver=Solver(max_steps=20))  # the operators are built, the rest is not the point
    assert r.status in (TransitStatus.SUCCESS, TransitStatus.TOO_MANY_STEPS)


def test_failed_transit_has_no_statistics(params):
    """Mean, Max and Gamma are statistics of the whole window: NaN when it was not all integrated."""
    r = simulate_transit(params, solver=Solver(max_steps=10), absorbers="none")
    assert r.status == TransitStatus.TOO_MANY_STEPS
    assert np.isnan(r.mean).all() and np.isnan(r.max).all() and np.isnan(r.gamma)
    assert np.isfinite(r.acceleration[0]).all() and np.isnan(r.acceleration[-1]).all()  # the histories stay
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["gamma"] is None and d["status"] == TransitStatus.TOO_MANY_STEPS
    assert all(v["mean"] is None and v["max"] is None for v in d["points"].values())


def test_failed_transit_on_the_cli(monkeypatch):
    from rollerbattery.cli import app

    monkeypatch.setattr(simulate, "Solver", functools.partial(Solver, max_steps=10))
    runner = CliRunner()
    r = runner.invoke(app, ["transit", "--json"])
    assert r.exit_code == 1, r.output
    d = json.loads(r.stdout)  # valid JSON: no NaN tokens
    assert "NaN" not in r.stdout and d["gamma"] is None and d["status"] == TransitStatus.TOO_MANY_STEPS
    assert all(v["mean"] is None and v["max"] is None for v in d["points"].values())
    r = runner.invoke(app, ["transit"])
    assert r.exit_code == 1
    assert "too many steps" in r.stdout and "Gamma (Eq. 9) = nan" in r.stdout
    assert r.stdout.count("nan") >= 2 * len(POINTS) + 1


def test_failed_batch_members_have_no_statistics(params):
    p = params.with_absorbers("paper-nonlinear")
    batch = TransitBatch(p, solver=Solver(max_steps=10))
    r = batch.evaluate([p.absorbers], threads=1)
    assert r.status[0] == TransitStatus.TOO_MANY_STEPS and np.isnan(r.gamma[0])
    assert np.isnan(r.mean[0]).all() and np.isnan(r.max[0]).all()
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["gamma"] == [None] and all(x is None for x in d["mean"][0] + d["max"][0])


def test_too_long_window_is_refused(params):
    with pytest.raises(ValueError, match="transit.speed"):
        simulate_transit(params.replace(transit={"speed": 1e-7}), absorbers="none")


@pytest.mark.parametrize("section,field,value,word", [
    ("cabin", "arm_length", 1e300, "allowed range (0, 1000.0]"),
    ("masses", "sheave", 1e-300, "allowed range [1e-09, 1000000.0]"),
    ("geometry", "left_span", 1e-100, "allowed range [1e-06, 1000.0]"),
    ("grip", "lc1", 1e-300, "allowed range [1e-06, inf)"),
])
def test_values_the_model_cannot_evaluate_are_refused(params, section, field, value, word):
    with pytest.raises(ParameterError) as exc:
        params.replace(**{section: {field: value}})
    assert f"{section}.{field}" in str(exc.value) and word in str(exc.value)
