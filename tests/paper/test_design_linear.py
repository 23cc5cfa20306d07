"""Linear absorber design of the battery (paper Table 3) and the frc / design-linear commands."""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from conftest import checkpoint_generation, run_and_kill
from rollerbattery.design.linear import (DesignInputError, battery_bounds, battery_problem, design_battery,
                                         paper_table3)
from rollerbattery.design.objectives import frc_objective
from rollerbattery.linear.frc import battery_frcs
from rollerbattery.parameters import ABSORBER_NAMES, Parameters, load_absorbers

ROOT = Path(__file__).resolve().parents[2]
JSON_KEYS = {"absorbers", "objective", "objective_uncontrolled", "objective_paper", "generations", "wall_s"}
BATTERY_JSON_KEYS = JSON_KEYS | {"band", "n_freqs", "bounds"}  # the battery also records its grid and DE bounds
# the CI budget: 25 members x 60 generations (the paper's 350 take ~21 s per load); with seed 1 our
# design beats Table 3 from generation 35 (skew) and 29 (nonsym) on (measured), so 60 leaves a margin
BUDGET = dict(popsize=25, generations=60, seed=1)
# the kill/resume, dask and workers runs (small, but long enough to be killed mid-way)
GENS = 30
RUN = ("--load", "nonsym", "--generations", str(GENS), "--popsize", "12", "--seed", "7")


def cli(*args, check=True, timeout=300):
    p = subprocess.run([sys.executable, "-m", "rollerbattery.cli", *args], capture_output=True, text=True,
                       timeout=timeout)
    if check:
        assert p.returncode == 0, p.stderr
    return p


@pytest.fixture(scope="module")
def problems():
    return {load: battery_problem(load) for load in ("skew", "nonsym")}


@pytest.fixture(scope="module")
def reference_run():
    """The uninterrupted, in-process run of RUN: the design every other route must reproduce."""
    return design_battery("nonsym", popsize=12, generations=GENS, seed=7).to_json_dict()


@pytest.mark.parametrize("load", ["skew", "nonsym"])
def test_design_beats_paper_table3(problems, load):
    d = design_battery(load, problem=problems[load], **BUDGET)
    prob = problems[load]
    paper = prob.evaluate(prob.x_from_absorbers(load_absorbers(f"paper-linear-{load}")))
    assert d.objective_paper == paper
    assert d.objective <= paper < d.objective_uncontrolled
    x = np.array([d.absorbers[n][k] for n in ABSORBER_NAMES for k in ("f", "zeta")])
    np.testing.assert_array_equal(x, d.evolution.x)
    assert prob.evaluate(x) == d.objective
    h = d.evolution.normalized_history()
    assert h[0] == 1.0 and np.all(np.diff(h) <= 0) and len(h) == BUDGET["generations"] + 1
    lo, hi = np.array(battery_bounds()).T
    assert np.all(x >= lo) and np.all(x <= hi)
    print(f"{load}: Lambda ours {d.objective:.6e}, paper {paper:.6e}, uncontrolled {d.objective_uncontrolled:.6e}")


def test_battery_problem_is_a_design_problem(problems):
    from rollerbattery.design.problem import DesignProblem

    prob = problems["skew"]
    assert isinstance(prob, DesignProblem)
    assert prob.bounds == battery_bounds() and prob.names == [f"{k}_{a}" for a in ABSORBER_NAMES for k in ("f", "zeta")]
    X = np.mean(prob.bounds, axis=1)[None, :]
    values, reasons = prob.evaluate_with_reasons(X)
    assert reasons is None and values.tolist() == prob.evaluate_batch(X).tolist()
    assert set(prob.absorbers_from_x(X[0])) == set(ABSORBER_NAMES)


def test_same_seed_same_design(problems):
    kw = dict(popsize=10, generations=10, problem=problems["skew"])
    a, b = design_battery("skew", seed=4, **kw), design_battery("skew", seed=4, **kw)
    c = design_battery("skew", seed=5, **kw)
    assert a.to_json_dict()["absorbers"] == b.to_json_dict()["absorbers"] and a.objective == b.objective
    np.testing.assert_array_equal(a.evolution.history, b.evolution.history)
    assert c.objective != a.objective


def test_paper_table3_matches_reference_json():
    import rollerbattery.reference as ref

    rows = {r[0]: r for r in ref.tables()["table3_linear_absorbers_optimal"]["rows"]}
    for load, (fi, zi) in (("skew", (1, 2)), ("nonsym", (3, 4))):
        t = paper_table3(load)
        assert list(t) == list(ABSORBER_NAMES)
        for n, a in t.items():
            assert a["f"] == rows[n][fi] and a["zeta"] == pytest.approx(rows[n][zi] / 100)


# -- the design-linear command ---------------------------------------------------------------------
def test_cli_json_keys_out_file_and_tables(tmp_path, reference_run):
    out = tmp_path / "design.toml"
    p = cli("design-linear", *RUN, "--out", str(out), "--json")
    d = json.loads(p.stdout)
    assert set(d) == BATTERY_JSON_KEYS
    assert d["band"] == [0.02, 0.40] and d["n_freqs"] == 1001
    assert d["bounds"] == {a: {"f": list(f), "zeta": list(z)} for a, (f, z) in
                           zip(ABSORBER_NAMES, zip(battery_bounds()[0::2], battery_bounds()[1::2]))}
    assert set(d["absorbers"]) == set(ABSORBER_NAMES)
    assert all(set(a) == {"f", "zeta"} and 0 < a["zeta"] < 0.1 for a in d["absorbers"].values())  # a fraction
    assert d["generations"] == GENS and d["wall_s"] > 0
    assert d["objective"] <= d["objective_uncontrolled"] and d["objective_paper"] > 0
    # same seed, same design, in another process
    assert d["absorbers"] == reference_run["absorbers"] and d["objective"] == reference_run["objective"]
    # the tables (Table 3 comparison, modal table) go to stderr with --json
    assert "Table 3" in p.stderr and "Modes of the battery" in p.stderr and "table5" in p.stderr
    # --out is a design file that --absorbers accepts everywhere
    table = load_absorbers(out)
    assert set(table) == set(ABSORBER_NAMES) and table["C"].f == d["absorbers"]["C"]["f"]
    m = json.loads(cli("modal", "--absorbers", str(out), "--json").stdout)
    assert len(m["modes"]) == 16
    ctrl, unc = battery_frcs(Parameters(), str(out), "nonsym")  # what frc --absorbers FILE computes
    assert frc_objective(ctrl) == pytest.approx(d["objective"], rel=1e-9)
    assert frc_objective(unc) == pytest.approx(d["objective_uncontrolled"], rel=1e-9)


def test_cli_text_output_and_structure(tmp_path):
    p = cli("design-linear", "--load", "skew", "--generations", "3", "--popsize", "6")
    assert "f Table 3" in p.stdout and "Lambda (Eq. 8)" in p.stdout and "paper's Table 3 design" in p.stdout
    assert "Modes of the battery with the designed absorbers" in p.stdout and "table4" in p.stdout
    out = tmp_path / "s.toml"
    p = cli("design-linear", "--structure", str(ROOT / "examples" / "two_storey_frame.toml"), "--generations", "20",
            "--objective", "peak", "--out", str(out), "--json")
    d = json.loads(p.stdout)
    assert set(d) == JSON_KEYS and set(d["absorbers"]) == {"TMD_top", "TMD_first"} and d["objective_paper"] is None
    assert d["objective"] < d["objective_uncontrolled"]
    assert set(tomllib.loads(out.read_text())["absorbers"]) == {"TMD_top", "TMD_first"}


@pytest.mark.parametrize("args, needle", [
    (("--load", "bogus"), "--load 'bogus': allowed values are skew, nonsym"),
    ((), "give exactly one of --load (skew | nonsym) and --structure"),
    (("--load", "skew", "--structure", "x.toml"), "give exactly one of --load"),
    (("--load", "skew", "--objective", "rms"), "--objective 'rms': allowed values are area, peak, h2"),
    (("--load", "skew", "--generations", "-1"), "--generations -1: must be >= 0"),
    (("--load", "skew", "--popsize", "3"), "--popsize 3: must be >= 5"),
    (("--load", "skew", "--mutation", "3"), "--mutation 3.0: allowed range (0, 2]"),
    (("--load", "skew", "--recombination", "1.5"), "--recombination 1.5: allowed range [0, 1]"),
    (("--load", "skew", "--workers", "0"), "--workers 0: must be >= 1"),
    (("--load", "skew", "--workers", "2", "--scheduler", "tcp://x:1"), "at most one of --workers N and --scheduler"),
    (("--load", "skew", "--checkpoint", "c.txt"), "--checkpoint c.txt: the file must end in .npz or .json"),
    (("--load", "skew", "--resume", "missing.npz"), "--resume missing.npz: no such checkpoint file"),
    (("--structure", "missing.toml"), "--structure missing.toml: no such file"),
    (("--load", "skew", "--generations", "abc"), "--generations"),
    (("--load", "skew", "--band", "0.5,0.1"), "--band 0.5,0.1: need 0 < F0 < F1"),
    (("--load", "skew", "--band", "0,0.3"), "--band 0,0.3: need 0 < F0 < F1"),
    (("--load", "skew", "--band", "0.1"), "--band 0.1: expected F0,F1"),
    (("--load", "skew", "--bounds", "missing.toml"), "--bounds missing.toml: no such file"),
    (("--structure", str(ROOT / "examples" / "tmd_one_dof.toml"), "--band", "0.1,0.2"),
     "--band applies to the battery (--load)"),
    (("--structure", str(ROOT / "examples" / "tmd_one_dof.toml"), "--bounds", "b.toml"),
     "--bounds applies to the battery (--load)"),
])
def test_cli_refuses_bad_input(args, needle):
    p = cli("design-linear", *args, check=False)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert needle in p.stderr, p.stderr
    assert "Traceback" not in p.stderr + p.stdout


def test_cli_refuses_bad_structure_and_foreign_checkpoint(tmp_path, problems):
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "examples" / "tmd_one_dof.toml").read_text().replace('kind = "peak"', 'kind = "rms"'))
    p = cli("design-linear", "--structure", str(bad), check=False)
    assert p.returncode == 2 and "objective.kind = 'rms'" in p.stderr and "Traceback" not in p.stderr
    # a checkpoint of the skew problem cannot be resumed as nonsym (same bounds and settings)
    ck = tmp_path / "c.npz"
    design_battery("skew", popsize=6, generations=2, checkpoint=ck, problem=problems["skew"])
    p = cli("design-linear", "--load", "nonsym", "--generations", "4", "--popsize", "6", "--resume", str(ck),
            check=False)
    assert p.returncode == 2 and "written for another problem" in p.stderr and "Traceback" not in p.stderr
    with pytest.raises(DesignInputError, match=r"popsize \(checkpoint 6, requested 7\)"):
        design_battery("skew", popsize=7, generations=4, resume=ck, problem=problems["skew"])
    with pytest.raises(DesignInputError, match="not a readable checkpoint"):
        design_battery("skew", popsize=6, generations=4, resume=bad, problem=problems["skew"])


@pytest.mark.slow
def test_cli_killed_run_resumes_to_the_same_design(tmp_path, reference_run):
    ck = tmp_path / "run.npz"
    killed_at = run_and_kill([sys.executable, "-m", "rollerbattery.cli", "design-linear", *RUN, "--checkpoint", str(ck),
                              "--json"], ck, tmp_path / "log.txt", 8, timeout=120)
    assert 8 <= killed_at < GENS
    d = json.loads(cli("design-linear", *RUN, "--resume", str(ck), "--json").stdout)
    assert d["absorbers"] == reference_run["absorbers"]
    assert d["objective"] == reference_run["objective"] and d["generations"] == GENS
    assert checkpoint_generation(ck) == GENS  # checkpointing continued into the resumed file


@pytest.mark.slow
def test_cli_dask_scheduler_gives_the_local_design(reference_run):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        d = json.loads(cli("design-linear", *RUN, "--scheduler", cluster.scheduler_address, "--json").stdout)
    assert d["absorbers"] == reference_run["absorbers"] and d["objective"] == reference_run["objective"]


def test_cli_bad_scheduler_address():
    pytest.importorskip("distributed")
    p = cli("design-linear", "--load", "skew", "--scheduler", "bogus://host:1", check=False, timeout=120)
    assert p.returncode == 2 and "--scheduler bogus://host:1: cannot connect" in p.stderr
    assert "Traceback" not in p.stderr


def test_cli_workers_gives_the_local_design(reference_run):
    d = json.loads(cli("design-linear", *RUN, "--workers", "2", "--json").stdout)
    assert d["absorbers"] == reference_run["absorbers"] and d["objective"] == reference_run["objective"]


# -- the frc command -------------------------------------------------------------------------------
def test_frc_command(tmp_path):
    from rollerbattery.linear.frc import read_netcdf

    out = tmp_path / "frc.nc"
    d = json.loads(cli("frc", "--load", "skew", "--out", str(out), "--plot", str(tmp_path / "figs"),
                       "--json").stdout)
    assert d["absorbers"] == "paper-linear-skew" and d["n_freqs"] == 1001
    assert d["objective"]["area"] < d["objective_uncontrolled"]["area"]
    assert set(d["peaks"]) == set(d["peaks_uncontrolled"]) and len(d["peaks"]) == 15
    ctrl, unc = read_netcdf(out), read_netcdf(tmp_path / "frc_uncontrolled.nc")
    assert ctrl.outputs == unc.outputs and len(ctrl.dofs) == 37 and len(unc.dofs) == 30
    names = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert names == ["fig10_skew_P8_A4.png", "fig11_skew_B2_C.png", "frc_skew_all_points.png"]
    assert all((tmp_path / "figs" / n).stat().st_size > 5000 for n in names)
    text = cli("frc", "--load", "nonsym", "--absorbers", "none", "--n-freqs", "201").stdout
    assert "P4" in text and "Lambda of Eq. 8" in text and "201 frequencies" in text and "(ratio 1.0000)" in text


@pytest.mark.parametrize("args, needle", [
    (("--load", "bogus"), "--load 'bogus': allowed values are skew, nonsym"),
    (("--load", "skew", "--absorbers", "paper-bogus"), "paper-linear-skew"),
    (("--load", "skew", "--n-freqs", "1"), "--n-freqs 1: allowed range 3..200000"),
    ((), "--load"),
    (("--load", "skew", "--band", "0.5,0.1"), "--band 0.5,0.1: need 0 < F0 < F1"),
    (("--load", "skew", "--band", "-0.1,0.3"), "--band -0.1,0.3: need 0 < F0 < F1"),
    (("--load", "skew", "--band", "x"), "--band x: expected F0,F1"),
])
def test_frc_refuses_bad_input(args, needle):
    p = cli("frc", *args, check=False)
    assert p.returncode == 2 and needle in p.stderr and "Traceback" not in p.stderr + p.stdout, p.stderr


# -- band and bounds of the battery design ------------------------------------------------------------
def test_explicit_default_band_and_bounds_equal_the_defaults(problems):
    from rollerbattery.design.linear import default_bounds

    kw = dict(popsize=8, generations=6, seed=2)
    a = design_battery("skew", **kw)  # the default route, built here
    b = design_battery("skew", band=(0.02, 0.40), n_freqs=1001, bounds=default_bounds(), **kw)
    c = design_battery("skew", problem=problems["skew"], band=(0.02, 0.40), **kw)
    for d in (b, c):  # bit-identical
        assert d.to_json_dict()["absorbers"] == a.to_json_dict()["absorbers"]
        assert (d.objective, d.objective_paper, d.objective_uncontrolled) == \
            (a.objective, a.objective_paper, a.objective_uncontrolled)
    assert a.band == (0.02, 0.40, 1001) and a.bounds == default_bounds()
    assert battery_bounds(bounds=default_bounds()) == battery_bounds()


def test_non_default_band_is_used_by_the_design_and_its_references(problems):
    kw = dict(popsize=6, generations=3, seed=1)
    d = design_battery("nonsym", band=(0.05, 0.30), n_freqs=401, **kw)
    assert d.band == (0.05, 0.30, 401)
    ctrl, unc = battery_frcs(Parameters(), "paper-linear-nonsym", "nonsym", band=(0.05, 0.30), n_freqs=401)
    assert d.objective_paper == pytest.approx(frc_objective(ctrl), rel=1e-9)
    assert d.objective_uncontrolled == pytest.approx(frc_objective(unc), rel=1e-9)
    assert d.objective_uncontrolled < problems["nonsym"].uncontrolled_objective()
    # a prebuilt problem must have the band's grid
    with pytest.raises(DesignInputError, match=r"band = \(0.05, 0.3\), n_freqs = 1001: the given problem's grid is "
                                               r"\[0.02, 0.4\]"):
        design_battery("nonsym", problem=problems["nonsym"], band=(0.05, 0.30), **kw)
    with pytest.raises(DesignInputError, match=r"band = \(0.5, 0.1\): need 0 < F0 < F1"):
        design_battery("nonsym", band=(0.5, 0.1), **kw)
    with pytest.raises(DesignInputError, match=r"n_freqs = 1: need an integer"):
        battery_problem("nonsym", n_freqs=1)


def test_bounds_replace_the_defaults_per_absorber(problems):
    from rollerbattery.design.linear import default_bounds

    d = design_battery("skew", problem=problems["skew"], popsize=6, generations=3, seed=1,
                       bounds={"C": {"f": (0.20, 0.22)}, "A1": {"zeta": [0.01, 0.02]}})
    assert 0.20 <= d.absorbers["C"]["f"] <= 0.22 and 0.01 <= d.absorbers["A1"]["zeta"] <= 0.02
    expected = default_bounds()
    expected["C"]["f"], expected["A1"]["zeta"] = (0.20, 0.22), (0.01, 0.02)
    assert d.bounds == expected
    assert d.to_json_dict()["bounds"]["C"] == {"f": [0.20, 0.22], "zeta": [0.003, 0.07]}


@pytest.mark.parametrize("bounds, needle", [
    ({"A1": {"f": (0.3, 0.1)}}, "bounds['A1']['f'] = [0.3, 0.1]: need 0 < low < high < 100"),
    ({"A1": {"f": (0.0, 0.1)}}, "bounds['A1']['f'] = [0, 0.1]: need 0 < low < high < 100"),
    ({"B2": {"zeta": (-0.01, 0.1)}}, "bounds['B2']['zeta'] = [-0.01, 0.1]: need 0 <= low < high < 10"),
    ({"C": {"zeta": (0.1, 12.0)}}, "bounds['C']['zeta'] = [0.1, 12]: need 0 <= low < high < 10"),
    ({"C": {"f": 0.3}}, "bounds['C']['f'] = 0.3: need [low, high]"),
    ({"C": {"f": (0.1, float("nan"))}}, "bounds['C']['f'] = [0.1, nan]: need 0 < low < high < 100"),
    ({"D1": {"f": (0.1, 0.2)}}, "bounds['D1']: unknown absorber; allowed: A1, A2, A3, A4, B1, B2, C"),
    ({"A1": {"fmax": (0.1, 0.2)}}, "bounds['A1']['fmax']: unknown key; allowed: f, zeta"),
    ({"A1": (0.1, 0.2)}, "bounds['A1'] = (0.1, 0.2): need a table with keys f and/or zeta"),
])
def test_bad_bounds_are_refused_naming_the_entry(problems, bounds, needle):
    with pytest.raises(DesignInputError) as exc:
        design_battery("skew", problem=problems["skew"], popsize=6, generations=1, bounds=bounds)
    assert needle in str(exc.value)


def test_bounds_file(tmp_path):
    from rollerbattery.design.linear import default_bounds, read_bounds

    f = tmp_path / "b.toml"
    f.write_text("[A1]\nf = [0.06, 0.18]\n[C]\nzeta = [0.01, 0.08]\n")
    expected = default_bounds()
    expected["A1"]["f"], expected["C"]["zeta"] = (0.06, 0.18), (0.01, 0.08)
    assert read_bounds(f) == expected
    assert battery_bounds(bounds=f) == battery_bounds(bounds=expected)
    f.write_text("[A1]\nf = [0.2, 0.1]\n")
    with pytest.raises(DesignInputError, match=r"b.toml: \[A1\] f = \[0.2, 0.1\]: need 0 < low < high < 100"):
        read_bounds(f)
    f.write_text("[A1\n")
    with pytest.raises(DesignInputError, match="b.toml is not valid TOML"):
        read_bounds(f)


def test_cli_help_shows_band_and_bounds():
    text = cli("design-linear", "--help").stdout
    assert "--band" in text and "--bounds" in text and "F0,F1" in text and "0.02,0.40" in text
    text = cli("frc", "--help").stdout
    assert "--band" in text and "F0,F1" in text and "0.02,0.40" in text


def test_cli_band_and_bounds_file(tmp_path):
    b = tmp_path / "bounds.toml"
    b.write_text("[C]\nf = [0.20, 0.22]\n")
    out = tmp_path / "d.toml"
    d = json.loads(cli("design-linear", "--load", "skew", "--generations", "3", "--popsize", "6", "--band", "0.05,0.30",
                       "--bounds", str(b), "--out", str(out), "--json").stdout)
    assert set(d) == BATTERY_JSON_KEYS and d["band"] == [0.05, 0.30] and d["n_freqs"] == 1001
    assert d["bounds"]["C"]["f"] == [0.20, 0.22] and 0.20 <= d["absorbers"]["C"]["f"] <= 0.22
    # what `frc` prints on the same band is the design's objective (one band for the DE and its references)
    f = json.loads(cli("frc", "--load", "skew", "--absorbers", str(out), "--band", "0.05,0.30", "--json").stdout)
    assert f["band"] == [0.05, 0.30] and f["n_freqs"] == 1001
    assert f["objective"]["area"] == pytest.approx(d["objective"], rel=1e-9)
    assert f["objective_uncontrolled"]["area"] == pytest.approx(d["objective_uncontrolled"], rel=1e-9)
    b.write_text("[C]\nf = [0.22, 0.20]\n")
    p = cli("design-linear", "--load", "skew", "--bounds", str(b), check=False)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert f"--bounds {b}: [C] f = [0.22, 0.2]: need 0 < low < high < 100" in p.stderr, p.stderr


def test_cli_frc_default_band_is_unchanged():
    ctrl, unc = battery_frcs(Parameters(), "paper-linear-nonsym", "nonsym")  # computed in this session
    d = json.loads(cli("frc", "--load", "nonsym", "--json").stdout)
    e = json.loads(cli("frc", "--load", "nonsym", "--band", "0.02,0.40", "--json").stdout)
    assert d["band"] == e["band"] == [0.02, 0.40]
    for k in ("area", "peak", "h2"):
        assert d["objective"][k] == e["objective"][k] == frc_objective(ctrl, k)
        assert d["objective_uncontrolled"][k] == e["objective_uncontrolled"][k] == frc_objective(unc, k)
    g = json.loads(cli("frc", "--load", "nonsym", "--band", "0.1,0.2", "--n-freqs", "101", "--json").stdout)
    assert g["band"] == [0.1, 0.2] and g["n_freqs"] == 101 and g["objective"]["area"] < d["objective"]["area"]
