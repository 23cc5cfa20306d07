"""Modal analysis against the paper's Tables 1, 4, 5, and the pairing of damped roots with undamped modes."""

import json

import numpy as np
import pytest

from rollerbattery.linear.modal import mac_matrix, modal_analysis
from rollerbattery.model.system import LinearSystem, System
from rollerbattery.parameters import preset
from rollerbattery.reference import modal_table

from conftest import SHARED


def _modes(params, absorbers, n):
    return modal_analysis(System(params.with_absorbers(absorbers)).linearize(), n)


def test_packaged_tables_match_shared_copy():
    shared = SHARED / "reference" / "paper_tables.json"
    if not shared.exists():
        pytest.skip(f"{shared} not present: the paper's tables are compared with the shipped copy only")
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
    assert set(d["modes"][0]) >= {"index", "f", "zeta", "modal_mass", "modal_stiffness", "dominant", "shares",
                                  "overdamped", "mac", "roots"}
    assert 0.005 < d["modes"][0]["zeta"] < 0.02  # a fraction, not percent
    assert d["real_roots"] == [] and not any(m["overdamped"] for m in d["modes"])
    lam = d["modes"][0]["roots"]
    assert lam[0]["im"] > 0 and lam[1] == {"re": lam[0]["re"], "im": -lam[0]["im"]}
    r.to_netcdf(tmp_path / "m.nc")
    ds = xr.open_dataset(tmp_path / "m.nc")
    np.testing.assert_allclose(ds["f"].values, r.f)
    assert list(ds["dof"].values) == list(r.dofs)
    np.testing.assert_array_equal(ds["root_re"].values + 1j * ds["root_im"].values, r.roots)
    np.testing.assert_array_equal(ds["mac"].values, r.mac)
    assert ds["overdamped"].dtype == bool and ds.sizes["real_root"] == 0


def test_dof_names_follow_the_paper(params):
    s = System(params, vehicle=True)
    assert s.dofs[:9] == ("theta_A1", "theta_A2", "theta_A3", "theta_A4", "theta_B1", "theta_B2", "theta_C",
                          "u_cab", "w_cab")
    assert s.dofs[9] == "X_2" and s.dofs[27] == "X_20"
    assert s.dofs[28:32] == ("eta_1", "eta_2", "eta_3", "eta_4")
    assert s.dofs[32:] == tuple(f"delta_{n}" for n in ("A1", "A2", "A3", "A4", "B1", "B2", "C"))
    assert s.n == 39
    assert System(params.with_absorbers(None)).n == 30


# -- pairing of the damped roots with the undamped modes (docs/model.md item 14) ----------------------
def _with_b1_damping(params, zeta):
    """Table 3 skew absorbers with the B1 absorber's damping ratio set to ``zeta``."""
    ab = dict(preset("paper-linear-skew"))
    ab["B1"] = ab["B1"].model_copy(update={"zeta": zeta})
    return modal_analysis(System(params.with_absorbers(ab)).linearize(), 16)


@pytest.mark.parametrize("absorbers", [None, "paper-linear-skew", "paper-linear-nonsym"])
def test_paper_tables_pair_unambiguously(params, absorbers):
    """Tables 1, 4, 5: every kept mode is matched to one damped root whose eigenvector is >= 90 % that mode.

    An ambiguous pairing (two undamped modes sharing a damped eigenvector) shows as a MAC near 0.5; the
    smallest here is 0.93 (Table 4, mode 15). No mode is overdamped.
    """
    r = _modes(params, absorbers, 9 if absorbers is None else 16)
    assert r.mac.min() > 0.9
    assert not r.overdamped.any() and r.real_roots.size == 0


def test_mac_columns_sum_to_one(params):
    """With all n undamped modes, the MAC of a damped eigenvector over the modes is a partition of its M-norm."""
    lin = System(params.with_absorbers("paper-linear-nonsym")).linearize()
    import scipy.linalg as sla

    _, phi = sla.eigh(lin.K, lin.M)
    n = lin.n
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(lin.M, lin.K), -np.linalg.solve(lin.M, lin.C)]])
    _, V = sla.eig(A)
    mac = mac_matrix(lin.M, phi, V[:n])
    np.testing.assert_allclose(mac.sum(axis=0), 1.0, rtol=1e-10)
    assert mac.min() >= 0.0 and mac.max() <= 1.0 + 1e-12


def test_damper_coupled_pair_beside_an_undamped_mode():
    """Three oscillators (M = I, omega = 1, 1.02, 1.1), a damper on q1 + q3 (C = 0.15 b b^T, b = (1, 0, 1)).

    q2 is an exact eigenvector of the damped system: mode 2 has lambda = 1.02 i and zeta = 0. The damper
    draws the |lambda| of modes 1 and 3 together (1.046, 1.052), past 1.02, so pairing by |lambda| order
    would give mode 1 the undamped root (zeta 0) and mode 2 a damping of 0.125.
    """
    w = np.array([1.0, 1.02, 1.1])
    C = 0.15 * np.array([[1.0, 0.0, 1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
    lin = LinearSystem(M=np.eye(3), C=C, K=np.diag(w**2), dofs=("theta_A1", "theta_A2", "theta_A3"),
                       B_h=np.zeros((3, 8)), point_jacobians={})
    r = modal_analysis(lin)
    np.testing.assert_allclose(2 * np.pi * r.f, w, rtol=1e-14)
    assert abs(r.zeta[1]) < 1e-12 and r.roots[1, 0] == pytest.approx(1.02j, rel=1e-12) and r.mac[1] > 1 - 1e-12
    assert r.zeta[0] > 0.1 and r.zeta[2] > 0.01  # both damped by the damper
    # the case discriminates: the smallest |lambda| is the undamped root of mode 2, not a root of mode 1
    upper = r.roots[:, 0]
    assert np.argmin(np.abs(upper)) == 1


@pytest.mark.parametrize("zeta", [0.9, 1.5])
def test_heavily_damped_absorber(params, zeta):
    """The B1 absorber of Table 3 (skew) with zeta 0.9 and 1.5: mode 4 (f = 0.064, 69 % delta_B1).

    At 1.5 its roots are real (overdamped) and are reported: ``real_roots`` lists them, mode 4 is flagged
    and zeta = -(r1 + r2)/(2 sqrt(r1 r2)) >= 1. The modes in which B1 barely strokes keep the damping
    ratios they have with the nominal B1 absorber (measured within 0.3 %, checked to 1 %); pairing by
    |lambda| order drops the real roots and moves every later mode's zeta one mode down (mode 6 would
    get 0.022 for 0.030, a 25 % change).
    """
    nominal = _modes(params, "paper-linear-skew", 16)
    r = _with_b1_damping(params, zeta)
    np.testing.assert_array_equal(r.f, nominal.f)  # the undamped modes do not see the damping
    assert r.dominant()[3] == "delta_B1"
    # the absorber-dominated mode carries about the absorber's own damping ratio
    assert 0.9 * zeta < r.zeta[3] < 1.1 * zeta
    assert list(np.nonzero(r.overdamped)[0]) == ([3] if zeta > 1 else [])
    if zeta > 1:
        assert r.real_roots.size == 2 and np.all(r.real_roots < 0)
        np.testing.assert_array_equal(np.sort(r.roots[3].real), r.real_roots)
        assert np.all(r.roots[3].imag == 0) and r.zeta[3] >= 1
        d = r.to_dict()
        assert d["modes"][3]["overdamped"] and d["real_roots"] == r.real_roots.tolist()
    else:
        assert r.real_roots.size == 0 and r.roots[3, 0].imag > 0
    # modes in which the B1 absorber barely strokes (< 2 % of the largest coordinate): modes 6-13
    far = np.abs(r.shapes[r.dofs.index("delta_B1")]) < 0.02
    assert far.sum() == 8 and not far[:5].any()
    np.testing.assert_allclose(r.zeta[far], nominal.zeta[far], rtol=1e-2)


def test_overdamped_result_writes_netcdf(params, tmp_path):
    import xarray as xr

    r = _with_b1_damping(params, 1.5)
    r.to_netcdf(tmp_path / "od.nc")
    ds = xr.open_dataset(tmp_path / "od.nc")
    np.testing.assert_array_equal(ds["real_roots"].values, r.real_roots)
    np.testing.assert_array_equal(ds["overdamped"].values, r.overdamped)
    np.testing.assert_array_equal(ds["zeta"].values, r.zeta)
