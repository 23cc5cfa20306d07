"""Modal analysis against the paper's Tables 1, 4, 5 (issue 2 acceptance)."""

import json

import numpy as np
import pytest

from rollerbattery.linear.modal import modal_analysis
from rollerbattery.model.system import System
from rollerbattery.reference import modal_table

from conftest import SHARED


def _modes(params, absorbers, n):
    return modal_analysis(System(params.with_absorbers(absorbers)).linearize(), n)


def test_packaged_tables_match_shared_copy():
    shared = SHARED / "reference" / "paper_tables.json"
    if not shared.exists():
        pytest.skip("../shared not present")
    from rollerbattery.reference import tables

    assert tables() == json.loads(shared.read_text())


def test_table1_frequencies_and_damping(params):
    r = _modes(params, None, 9)
    paper = modal_table("none")
    np.testing.assert_array_less(np.abs(r.f / paper["f"] - 1), 0.02)
    np.testing.assert_array_less(np.abs(r.zeta - paper["zeta"]) * 100, 0.1)


def test_table1_regression_against_model_notes(params):
    """The reconstruction's own numbers (MODEL_NOTES 4.2), to four digits."""
    r = _modes(params, None, 9)
    notes = [0.0598, 0.0925, 0.1168, 0.1529, 0.1625, 0.1764, 0.1850, 0.2790, 0.3211]
    np.testing.assert_allclose(r.f, notes, atol=6e-5)


def test_table1_mode_character(params):
    r = _modes(params, None, 9)
    shares = r.group_shares()
    dom = r.dominant()
    assert dom[0] == "theta_C" and shares["theta_C"][0] > 0.7  # mode 1: skew-symmetric, theta_C
    assert shares["theta_B"][1] > 0.7 and shares["theta_B"][2] > 0.7  # modes 2-3: stage 2
    assert all(shares["theta_A"][k] > 0.8 for k in range(3, 7))  # modes 4-7: stage 3
    assert shares["beam"][7] > 0.75  # mode 8: hoisting beam
    # mode 2 symmetric: the two stage-2 balancers rotate equal and opposite
    phi = r.shapes[:, 1]
    iB1, iB2 = r.dofs.index("theta_B1"), r.dofs.index("theta_B2")
    assert phi[iB1] * phi[iB2] < 0 and 0.5 < abs(phi[iB1] / phi[iB2]) < 2  # L1 < L3: not exactly equal


@pytest.mark.parametrize("absorbers", ["paper-linear-skew", "paper-linear-nonsym"])
def test_tables_4_5_frequencies(params, absorbers):
    r = _modes(params, absorbers, 16)
    paper = modal_table(absorbers)
    assert len(paper["f"]) == 16
    np.testing.assert_array_less(np.abs(r.f / paper["f"] - 1), 0.01)


@pytest.mark.parametrize("absorbers", ["paper-linear-skew", "paper-linear-nonsym"])
def test_tables_4_5_damping_not_fitted(params, absorbers):
    """The damping fit used Table 1 only; Tables 4/5 are a prediction (MODEL_NOTES 2.8)."""
    r = _modes(params, absorbers, 16)
    paper = modal_table(absorbers)
    err_pp = np.abs(r.zeta - paper["zeta"]) * 100
    assert np.median(err_pp) < 0.1
    assert err_pp.max() < 0.35


def test_modal_mass_and_stiffness_consistent(params):
    r = _modes(params, "paper-linear-nonsym", 16)
    np.testing.assert_allclose(r.modal_stiffness, (2 * np.pi * r.f) ** 2 * r.modal_mass, rtol=1e-9)
    np.testing.assert_allclose(np.abs(r.shapes).max(axis=0), 1.0)
    np.testing.assert_allclose(r.energy_shares.sum(axis=0), 1.0, rtol=1e-9)


def test_result_serialization(params, tmp_path):
    import xarray as xr

    r = _modes(params, None, 9)
    d = r.to_dict()
    assert [m["index"] for m in d["modes"]] == list(range(1, 10))
    assert set(d["modes"][0]) >= {"index", "f", "zeta", "modal_mass", "modal_stiffness", "dominant", "shares"}
    assert 0.005 < d["modes"][0]["zeta"] < 0.02  # a fraction, not percent
    r.to_netcdf(tmp_path / "m.nc")
    ds = xr.open_dataset(tmp_path / "m.nc")
    np.testing.assert_allclose(ds["f"].values, r.f)
    assert list(ds["dof"].values) == list(r.dofs)


def test_dof_names_follow_the_paper(params):
    s = System(params, vehicle=True)
    assert s.dofs[:9] == ("theta_A1", "theta_A2", "theta_A3", "theta_A4", "theta_B1", "theta_B2", "theta_C",
                          "u_cab", "w_cab")
    assert s.dofs[9] == "X_2" and s.dofs[27] == "X_20"
    assert s.dofs[28:32] == ("eta_1", "eta_2", "eta_3", "eta_4")
    assert s.dofs[32:] == tuple(f"delta_{n}" for n in ("A1", "A2", "A3", "A4", "B1", "B2", "C"))
    assert s.n == 39
    assert System(params.with_absorbers(None)).n == 30
