"""Failed mistuning samples are counted, ranked worst and never dropped from the statistics."""

from __future__ import annotations

import numpy as np
import pytest

from rollerbattery.study.mistuning import MistuningResult


def _stats(x, failed, nominal=1.0, unc=2.0):
    return MistuningResult._stats(np.asarray(x, float), np.asarray(failed, bool), nominal, unc)


def test_no_failure_gives_plain_order_statistics():
    x = np.arange(1.0, 21.0)  # 1..20
    s = _stats(x, np.zeros(20, bool), nominal=1.0, unc=10.5)
    assert s["n"] == 20 and s["n_failed"] == 0
    assert s["min"] == 1.0 and s["max"] == 20.0 and s["max_successful"] == 20.0
    assert s["median"] == 10.0  # inverted_cdf: the 10th of 20 ordered values
    assert s["fraction_worse_than_uncontrolled"] == pytest.approx(10 / 20)
    assert s["mean"] == pytest.approx(10.5)


def test_a_failed_sample_is_the_worst_and_counts_as_worse_than_uncontrolled():
    x = np.array([0.5, 0.6, 0.7, np.nan])  # the last one failed; NaN is what a failed transit reports
    failed = np.array([False, False, False, True])
    s = _stats(x, failed, nominal=0.55, unc=1.0)
    assert s["n_failed"] == 1
    assert s["max"] is None and s["max_successful"] == pytest.approx(0.7)
    assert s["benefit_kept_worst"] is None
    # none of the successful samples is worse than uncontrolled: the whole fraction is the failure
    assert s["fraction_worse_than_uncontrolled"] == pytest.approx(0.25)
    assert s["mean"] == pytest.approx(0.6)


def test_a_finite_value_with_a_failed_status_is_still_a_failure():
    s = _stats([0.5, 0.6], [False, True], nominal=0.5, unc=1.0)
    assert s["n_failed"] == 1 and s["max"] is None and s["fraction_worse_than_uncontrolled"] == 0.5


def test_mistuning_json_has_n_failed(tmp_path):
    from typer.testing import CliRunner

    from rollerbattery.cli import app

    r = CliRunner().invoke(app, ["mistuning", "--absorbers", "paper-nonlinear", "--samples", "3", "--seed", "0",
                                 "--json"])
    assert r.exit_code == 0, r.output
    import json

    d = json.loads(r.stdout)
    assert d["n_failed"] == 0 and d["failures"] == []
    assert d["table"]["Gamma"]["n"] == 3 and d["table"]["Gamma"]["n_failed"] == 0
