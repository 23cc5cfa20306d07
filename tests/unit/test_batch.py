"""Batch API: many designs in parallel, same numbers as single runs, per-member statuses."""

import numpy as np
import pytest

from rollerbattery.transit.batch import DESIGN_FIELDS, TransitBatch
from rollerbattery.transit.simulate import Solver, simulate_transit
from rollerbattery.transit.status import TransitStatus


@pytest.fixture(scope="module")
def batch(params):
    return TransitBatch(params.with_absorbers("paper-nonlinear"))


@pytest.fixture(scope="module")
def designs(batch, params):
    row = batch.design_row(params.with_absorbers("paper-nonlinear").absorbers)
    rng = np.random.default_rng(3)
    X = np.repeat(row[None], 6, axis=0) * (1 + 0.05 * rng.uniform(-1, 1, (6, row.size)))
    X[0] = row
    return X


def test_rows_and_names(batch):
    assert batch.n_parameters == 35
    assert batch.parameter_names[:5] == [f"{f}_A1" for f in DESIGN_FIELDS]


def test_batch_equals_single_runs(batch, designs, params):
    r = batch.evaluate(designs)
    assert (r.status == TransitStatus.SUCCESS).all() and r.messages[0] == "success"
    for i in (0, 4):
        ab = batch.absorbers_from_row(designs[i])
        s = simulate_transit(params.with_absorbers(ab))
        # same integrator, same samples; only the exponential operators' reference differs for i > 0
        assert r.gamma[i] == pytest.approx(s.gamma, rel=2e-3)
        np.testing.assert_allclose(r.max[i], s.max, rtol=5e-3)
    s0 = simulate_transit(params.with_absorbers("paper-nonlinear"))
    assert r.gamma[0] == pytest.approx(s0.gamma, rel=1e-12)  # same operators and steps: rounding only
    assert r.nfev[0] == s0.counts["nfev"]


def test_threads_do_not_change_results(batch, designs):
    a = batch.evaluate(designs, threads=1)
    b = batch.evaluate(designs, threads=2)
    np.testing.assert_array_equal(a.gamma, b.gamma)
    np.testing.assert_array_equal(a.max, b.max)


def test_bad_members_are_reported_not_raised(batch, designs):
    X = designs.copy()
    X[1, 0] = -0.1          # f_A1 < 0
    X[2, 2] = 1.5           # xi_k_A1 > 1
    r = batch.evaluate(X)
    assert r.status[1] == TransitStatus.INVALID_PARAMETERS and "f_A1" in r.messages[1]
    assert r.status[2] == TransitStatus.INVALID_PARAMETERS and "xi_k_A1" in r.messages[2]
    assert np.isnan(r.gamma[1]) and r.status[0] == TransitStatus.SUCCESS and np.isfinite(r.gamma[0])
    vals, reasons = batch(X)  # the DE objective: inf with a reason
    assert np.isinf(vals[1]) and reasons[1].startswith("invalid") and reasons[0] is None


def test_diverging_member_gets_a_status(params):
    b = TransitBatch(params.with_absorbers("paper-nonlinear"), solver=Solver(divergence=1e-3))
    row = b.design_row(params.with_absorbers("paper-nonlinear").absorbers)
    r = b.evaluate(row[None])
    assert r.status[0] == TransitStatus.DIVERGED and "diverged" in r.messages[0] and np.isnan(r.gamma[0])


def test_wrong_row_length_is_refused(batch):
    with pytest.raises(ValueError, match="35"):
        batch.evaluate(np.zeros((2, 7)))
