"""Nonlinear absorber design on the transit (paper Table 6, Eq. 9; several design speeds: docs/model.md, section
"Operating speeds and the robust design") and the compare command (Tables 7-8)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import checkpoint_generation, run_and_kill

from rollerbattery.cli import app
from rollerbattery.design.evolution import read_checkpoint
from rollerbattery.design.nonlinear import (DesignInputError, NonlinearObjective, SearchSpace, aggregate_gamma,
                                            design_nonlinear, search_space)
from rollerbattery.parameters import Absorber, Parameters, absorbers_to_toml, load_absorbers, preset

ROOT = Path(__file__).resolve().parents[2]
OUR_DESIGN = ROOT / "examples" / "designs" / "nonlinear_design_v0025.toml"
JSON_KEYS = {"absorbers", "gamma", "gamma_uncontrolled", "gamma_paper_nonlinear", "gamma_paper_linear",
              "generations", "wall_s", "at_bounds"}
# the kill/resume and dask runs: small, but long enough to be killed mid-way
KILL_RUN = dict(popsize=6, generations=24, seed=5)
KILL_ARGS = ("--popsize", "6", "--generations", "24", "--seed", "5", "--no-progress")
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def base():
    return Parameters().with_absorbers("paper-linear-nonsym")


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A short cold-start run with a user's linear design (the skew Table 3 set, as a TOML file)."""
    lin = tmp_path_factory.mktemp("lin") / "linear.toml"
    lin.write_text(absorbers_to_toml(preset("paper-linear-skew")))
    return lin, design_nonlinear(popsize=8, generations=6, seed=3, from_linear=lin,
                                 checkpoint=lin.with_name("ck.npz"))


# -- search space -------------------------------------------------------------------------------
def test_search_box_contains_table6():
    space = search_space()  # around the paper's Table 3 nonsymmetric design
    assert space.violations(preset("paper-nonlinear")) == []
    b = space.physical_bounds()
    assert b.shape == (35, 2) and np.all(b[:, 0] < b[:, 1])
    assert np.all(b[2::5] == [-0.99, 0.99]) and np.all(b[3::5] == [-0.99, 0.99])  # xi_k, xi_d in (-1, 1)
    assert np.all(b[4::5, 0] > 0)  # x positive
    # f and zeta ranges are around the linear optimum
    lin = preset("paper-linear-nonsym")
    for k, a in enumerate(lin):
        assert b[5 * k, 0] <= lin[a].f <= b[5 * k, 1] and b[5 * k + 1, 0] <= lin[a].zeta <= b[5 * k + 1, 1]
    # a narrower box misses Table 6 (A4's f is twice its linear value, C's zeta an eighth)
    narrow = SearchSpace(lin, f_factor=1.5, zeta_factor=3.0)
    bad = narrow.violations(preset("paper-nonlinear"))
    assert any(s.startswith("f_A4") for s in bad) and any(s.startswith("zeta_C") for s in bad)


def test_log_coordinates_round_trip():
    space = search_space()
    row = space.row(preset("paper-nonlinear"))
    z = space.from_rows(row)
    assert np.allclose(space.to_rows(z), row, rtol=1e-13)
    assert np.isclose(z[0], np.log10(0.123)) and z[2] == 0.87  # log10 f, xi_k as is
    lo, hi = space.bounds().T
    assert np.all((lo <= z) & (z <= hi))


# -- aggregation and the objective ----------------------------------------------------------------
def test_aggregate_gamma_tiny_case():
    G = np.array([[1.0, 3.0], [2.0, 2.0], [np.nan, 1.0]])
    mean = aggregate_gamma(G, "mean", (1.0, 3.0))
    assert np.allclose(mean[:2], [(1 + 9) / 4, (2 + 6) / 4]) and np.isnan(mean[2])
    assert np.allclose(aggregate_gamma(G, "max")[:2], [3.0, 2.0])
    assert np.allclose(aggregate_gamma(G, "max", (3.0, 1.0))[:2], [3.0, 6.0])
    with pytest.raises(ValueError, match="weights"):
        aggregate_gamma(G, "mean", (1.0, -1.0))
    with pytest.raises(ValueError, match="aggregate"):
        aggregate_gamma(G, "median")


def test_multi_speed_objective_aggregates_the_single_speed_ones(base):
    space = search_space()
    Z = space.from_rows(np.array([space.row(preset("paper-nonlinear")),
                                  space.row({a: ab.model_copy(update={"x": 0.01})
                                             for a, ab in preset("paper-linear-nonsym").items()})]))
    single = [NonlinearObjective(base, space, (v,))(Z)[0] for v in (0.02, 0.03)]
    assert np.all(np.isfinite(single)) and not np.allclose(single[0], single[1])
    for how, w in (("mean", None), ("mean", (1.0, 2.0)), ("max", (2.0, 1.0))):
        both = NonlinearObjective(base, space, (0.02, 0.03), how, w)(Z)[0]
        ww = np.ones(2) if w is None else np.array(w)
        G = np.column_stack(single) * ww
        expect = G.sum(axis=1) / ww.sum() if how == "mean" else G.max(axis=1)
        assert np.allclose(both, expect, rtol=1e-14)


def test_failed_members_are_penalized_with_their_reason(base):
    space = search_space()
    z = space.from_rows(space.row(preset("paper-nonlinear")))
    bad = z.copy()
    bad[2] = 1.5  # xi_k of A1 outside (-1, 1)
    values, reasons = NonlinearObjective(base, space, (0.025, 0.03))(np.array([z, bad]))
    assert np.isfinite(values[0]) and reasons[0] is None
    assert values[1] == np.inf and "xi_k_A1" in reasons[1] and "v_T = 0.025" in reasons[1]


def test_objective_is_a_design_problem(base):
    """The nonlinear objective, like the linear problems, is a DesignProblem; its design is that of the box."""
    from rollerbattery.design.problem import DesignProblem

    space = search_space()
    obj = NonlinearObjective(base, space, (0.025,))
    assert isinstance(obj, DesignProblem)
    assert obj.names == space.search_names and np.array_equal(obj.bounds, space.bounds())
    z = space.from_rows(space.row(preset("paper-nonlinear")))
    table = obj.absorbers_from_x(z)
    assert all(table[a].f == pytest.approx(preset("paper-nonlinear")[a].f, rel=1e-12) for a in table)
    assert {a: t.mass for a, t in table.items()} == {a: t.mass for a, t in base.absorbers.items()}
    values, reasons = obj.evaluate_with_reasons(z[None, :])
    assert values.shape == (1,) and np.isfinite(values[0]) and reasons == [None]


def test_objective_pickles_without_its_batches(base):
    import pickle

    obj = NonlinearObjective(base, search_space(), (0.025,))
    obj.batches()
    state = pickle.dumps(obj)
    assert len(state) < 100_000 and pickle.loads(state).speeds == (0.025,)


# -- runs -------------------------------------------------------------------------------------------
def test_same_seed_same_design_and_the_run_improves(small_run):
    lin, d = small_run
    again = design_nonlinear(popsize=8, generations=6, seed=3, from_linear=lin)
    assert np.array_equal(d.evolution.x, again.evolution.x) and d.gamma == again.gamma
    assert np.array_equal(d.history, again.history)
    other = design_nonlinear(popsize=8, generations=0, seed=4, from_linear=lin)
    assert other.history[0] != d.history[0]  # another seed, another initial population
    h = d.history
    assert np.all(np.diff(h) <= 0) and h[-1] < h[0]  # elitist, and 6 generations improved on the initial best


def test_result_json_toml_and_history(small_run, tmp_path):
    lin, d = small_run
    doc = d.to_dict()
    assert set(doc) == JSON_KEYS | {"gamma_linear_ours"}
    assert set(doc["absorbers"]) == {"A1", "A2", "A3", "A4", "B1", "B2", "C"}
    assert all(set(a) == {"f", "zeta", "xi_k", "xi_d", "x"} for a in doc["absorbers"].values())
    assert doc["gamma_linear_ours"] == pytest.approx(d.gamma_by_speed["linear_ours"][0])
    # our design inside its box; the TOML file reads back as the same absorbers, masses of Table 2
    assert d.space.violations(d.absorbers) == []
    back = load_absorbers(d.write_toml(tmp_path / "ours.toml"))
    assert back == d.absorbers and back["C"].mass == preset("paper-nonlinear")["C"].mass
    assert len(d.normalized_history()) == 7 and d.normalized_history()[0] == 1.0
    assert read_checkpoint(lin.with_name("ck.npz"))["meta"]["generation"] == 6
    fig = d.plot(path=tmp_path / "fig15.png")
    assert fig is not None and (tmp_path / "fig15.png").stat().st_size > 0


def test_reference_gammas_regression_snapshot(small_run):
    """Regression snapshot, not a check against the paper (which prints no Gamma): the reference Gammas
    at v_T = 0.025 as this code computed them at commit 35aaa38 (uncontrolled 0.610576, Table 6 0.414561,
    Table 3 nonsymmetric 0.503752).

    Any change of the model, the grip law or the integrator that moves one of them by more than 5e-4
    relative fails here. The step control alone moves them by less: the solver's rtol changed by 1e-9
    to 1e-2 relative (another step sequence, same accuracy) moved them by at most 1.8e-4 (Table 6).
    When such a change is intended, the values are re-measured and the commit above updated. What the
    paper does state, the ordering, is checked too.
    """
    _, d = small_run
    doc = d.to_dict()
    assert doc["gamma_uncontrolled"] == pytest.approx(0.610576, rel=5e-4)
    assert doc["gamma_paper_nonlinear"] == pytest.approx(0.414561, rel=5e-4)
    assert doc["gamma_paper_linear"] == pytest.approx(0.503752, rel=5e-4)
    assert doc["gamma_paper_nonlinear"] < doc["gamma_paper_linear"] < doc["gamma_uncontrolled"]


@pytest.mark.slow
def test_quick_cold_start_design_beats_table6_and_linear():
    """Acceptance at v_T = 0.025 with a CI budget: cold start (no paper design seeded), 25 x 20.

    Measured with seed 1: the DE's best passes Table 6's Gamma at generation 15 (0.379 vs 0.415)."""
    d = design_nonlinear(popsize=25, generations=20, seed=1)
    assert d.warm_start == ()
    assert d.gamma <= d.gamma_paper_nonlinear
    assert d.gamma < d.gamma_paper_linear and d.gamma < d.gamma_uncontrolled


def test_shipped_design_acceptance():
    """Our full design (examples/, from `design-nonlinear --budget full`, cold start) in the model today."""
    from rollerbattery.transit.simulate import simulate_transit

    p = Parameters()
    g = {k: simulate_transit(p, 0.025, absorbers=spec).gamma
         for k, spec in (("ours", str(OUR_DESIGN)), ("table6", "paper-nonlinear"), ("table3", "paper-linear-nonsym"))}
    assert g["ours"] <= g["table6"] and g["ours"] < g["table3"]
    assert search_space().violations(load_absorbers(OUR_DESIGN)) == []


def test_foreign_checkpoint_is_refused(small_run):
    lin, _ = small_run
    with pytest.raises(DesignInputError, match="cannot resume"):
        design_nonlinear(popsize=9, generations=7, seed=3, from_linear=lin, resume=lin.with_name("ck.npz"))
    with pytest.raises(DesignInputError, match="another problem|cannot resume"):  # other box (default linear)
        design_nonlinear(popsize=8, generations=7, seed=3, resume=lin.with_name("ck.npz"))


# -- kill / resume, dask ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def reference_run():
    return design_nonlinear(**KILL_RUN).to_dict()


@pytest.mark.slow
def test_cli_killed_run_resumes_to_the_same_design(tmp_path, reference_run):
    ck = tmp_path / "run.npz"
    # start-up may include a numba (re)compilation; the checkpoint is whole (atomic rename), never half-written
    killed_at = run_and_kill([sys.executable, "-m", "rollerbattery.cli", "design-nonlinear", *KILL_ARGS,
                              "--checkpoint", str(ck), "--json"], ck, tmp_path / "log.txt", 5)
    assert 5 <= killed_at < KILL_RUN["generations"]
    out = tmp_path / "ours.toml"
    p = subprocess.run([sys.executable, "-m", "rollerbattery.cli", "design-nonlinear", *KILL_ARGS, "--resume",
                        str(ck), "--json", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert set(d) == JSON_KEYS
    assert d["absorbers"] == reference_run["absorbers"] and d["gamma"] == reference_run["gamma"]
    assert d["generations"] == KILL_RUN["generations"] and checkpoint_generation(ck) == KILL_RUN["generations"]
    assert {n: {f: getattr(a, f) for f in ("f", "zeta", "xi_k", "xi_d", "x")}
            for n, a in load_absorbers(out).items()} == d["absorbers"]


@pytest.mark.slow
def test_dask_cluster_gives_the_local_design():
    distributed = pytest.importorskip("distributed")
    local = design_nonlinear(popsize=6, generations=3, seed=4)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        remote = design_nonlinear(popsize=6, generations=3, seed=4, workers=client)
    assert np.array_equal(remote.evolution.x, local.evolution.x) and remote.gamma == local.gamma
    assert np.array_equal(remote.history, local.history)


# -- CLI --------------------------------------------------------------------------------------------
def test_cli_multi_speed_reports_gamma_at_each_speed():
    r = invoke("design-nonlinear", "--speeds", "0.02,0.03", "--aggregate", "max", "--weights", "1,2",
               "--generations", "1", "--popsize", "5", "--seed", "2", "--json", "--no-progress")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d) == JSON_KEYS | {"speeds", "aggregate", "weights", "gamma_by_speed", "ratio_by_speed"}
    assert d["speeds"] == [0.02, 0.03] and d["aggregate"] == "max" and d["weights"] == [1.0, 2.0]
    for key, name in (("ours", "gamma"), ("uncontrolled", "gamma_uncontrolled"),
                      ("paper_nonlinear", "gamma_paper_nonlinear")):
        g = d["gamma_by_speed"][key]
        assert len(g) == 2 and d[name] == pytest.approx(max(g[0], 2 * g[1]), rel=1e-14)


@pytest.mark.parametrize("args, needle", [
    (("--speed", "2"), "--speed 2.0: allowed range is (0, 1]"),
    (("--speed", "0.02", "--speeds", "0.02,0.03"), "at most one of --speed"),
    (("--speeds", "0.02,abc"), "--speeds '0.02,abc': expected comma-separated numbers"),
    (("--speeds", "0.02,0"), "--speeds 0.0: allowed range is (0, 1]"),
    (("--aggregate", "median"), "--aggregate 'median': allowed values are mean, max, max-ratio"),
    (("--box", "0"), "--box: box scale = 0.0: allowed range (0, inf)"),
    (("--box", "nofile.toml"), "--box 'nofile.toml': neither a number (scale) nor a TOML file"),
    (("--speeds", "0.02,0.03", "--weights", "1"), "--weights 1: give 2 positive numbers"),
    (("--budget", "huge"), "--budget 'huge': allowed values are quick, full"),
    (("--popsize", "3"), "--popsize 3: must be >= 5"),
    (("--generations", "-1"), "--generations -1: must be >= 0"),
    (("--mutation", "3"), "--mutation 3.0: allowed range (0, 2]"),
    (("--workers", "0"), "--workers 0: must be >= 1"),
    (("--workers", "2", "--scheduler", "tcp://x:1"), "at most one of --workers"),
    (("--checkpoint", "ck.txt"), "--checkpoint ck.txt: the file must end in .npz or .json"),
    (("--resume", "missing.npz"), "--resume missing.npz: no such checkpoint file"),
    (("--from-linear", "missing.toml"), "--from-linear missing.toml: no such file"),
    (("--warm-start", "table9"), "--warm-start 'table9': allowed values are none, linear, paper-nonlinear"),
    (("--x-range", "0:1"), "--x-range 0:1: need 0 < LOW < HIGH < 100"),
    (("--sample-rate", "0"), "--sample-rate 0.0: allowed range (0, 1e4)"),
])
def test_cli_refuses_bad_input(args, needle):
    r = invoke("design-nonlinear", *args)
    assert r.exit_code == 2 and needle in r.stderr, r.output
    assert "Traceback" not in r.output


def test_cli_refuses_a_bad_linear_design(tmp_path):
    f = tmp_path / "lin.toml"
    f.write_text(absorbers_to_toml({"A1": Absorber(mass=0.00128, f=0.15, zeta=0.01)}))
    r = invoke("design-nonlinear", "--from-linear", str(f))
    assert r.exit_code == 2 and "--from-linear" in r.stderr and "lacks absorbers A2" in r.stderr


def test_compare_command(tmp_path, small_run):
    lin, d = small_run
    nl = d.write_toml(tmp_path / "ours_nl.toml")
    r = invoke("compare", "--designs", f"{lin},{nl}", "--json", "--plot", str(tmp_path / "figs"))
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["order"] == ["uncontrolled", "paper_linear", "linear", "paper_nonlinear", "ours_nl"]
    ds = doc["designs"]
    assert ds["linear"]["kind"] == "linear" and ds["ours_nl"]["kind"] == "nonlinear"
    assert [ds[k]["kind"] for k in ("uncontrolled", "paper_linear", "paper_nonlinear")] == ["none", "linear", "nonlinear"]
    assert ds["ours_nl"]["gamma"] == pytest.approx(d.gamma, rel=1e-12)
    assert ds["paper_nonlinear"]["gamma"] == pytest.approx(d.gamma_paper_nonlinear, rel=1e-12)
    assert ds["paper_nonlinear"]["paper_column"] == "nonlinear" and ds["ours_nl"]["paper_column"] is None
    assert len(ds["ours_nl"]["points"]) == 15 and set(doc["paper"]) == {"uncontrolled", "linear", "nonlinear"}
    assert doc["paper"]["nonlinear"]["A1"]["max"] > 0
    assert len(doc["figures"]) == 5 and all(Path(f).stat().st_size > 0 for f in doc["figures"])
    r = invoke("compare", "--speed", "0.03")
    assert r.exit_code == 0 and "Gamma (Eq. 9) at v_T = 0.03" in r.stdout and "paper uncontrolled" not in r.stdout


@pytest.mark.parametrize("args, needle", [(("--speed", "0"), "--speed 0.0: allowed range is (0, 1]"),
                                          (("--designs", "nope.toml"), "--designs nope.toml: neither a preset")])
def test_compare_refuses_bad_input(args, needle):
    r = invoke("compare", *args)
    assert r.exit_code == 2 and needle in r.stderr and "Traceback" not in r.output


def test_benchmark_registered_and_its_figures():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import run
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    assert "nonlinear_design" in run.BENCHMARKS
    out = run.load("nonlinear_design")(generations=1, popsize=5)
    assert out["nonlinear_design_full_s"] > 0 and out["generation_s"] == pytest.approx(out["nonlinear_design_full_s"] / 2)
    assert out["nonlinear_design_generations"] == 1 and len(out["nonlinear_design_sample_rate_rel_diff"]) == 2
    assert max(out["nonlinear_design_sample_rate_rel_diff"]) < 1e-3
