"""Operating-speed study: speed sweep, admissible speed, mistuning, their commands."""

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from rollerbattery.cli import app
from rollerbattery.model.system import POINTS
from rollerbattery.parameters import Parameters
from rollerbattery.study import admissible_speed, mistuning_study, parse_speeds, speed_sweep
from rollerbattery.study.admissible import _intervals
from rollerbattery.study.designs import group_batch, resolve_designs
from rollerbattery.study.mistuning import MistunedBatch, draw_factors
from rollerbattery.study.sweep import SweepResult
from rollerbattery.transit.simulate import simulate_transit
from rollerbattery.units import Scales

runner = CliRunner()


def test_parse_speeds():
    v = parse_speeds("0.005:0.040:0.0025")
    assert v.size == 15 and v[0] == 0.005 and v[-1] == 0.04
    assert parse_speeds("0.03, 0.01,0.03").tolist() == [0.01, 0.03]
    assert parse_speeds([0.02]).tolist() == [0.02]
    for bad in ("0.04:0.01:0.001", "0.01:0.02:0", "0:0.02:0.01", "1.5", "a,b", "0.01:0.02", ""):
        with pytest.raises(ValueError, match="speeds = "):
            parse_speeds(bad)


@pytest.fixture(scope="module")
def sweep():
    return speed_sweep("none,paper-linear-nonsym,paper-nonlinear", "0.02,0.03")


def test_sweep_shapes_and_single_transits(sweep):
    ds = sweep.dataset
    assert ds["Max"].dims == ("design", "speed", "point") and ds["Max"].shape == (3, 2, 15)
    assert ds["Gamma"].dims == ("design", "speed") and ds["status"].shape == (3, 2)
    assert sweep.designs == ["none", "paper-linear-nonsym", "paper-nonlinear"]
    assert ds["point"].values.tolist() == list(POINTS) and sweep.speeds.tolist() == [0.02, 0.03]
    assert sweep.ok
    for k, name in enumerate(sweep.designs):
        for j, v in enumerate(sweep.speeds):
            r = simulate_transit(Parameters().with_absorbers(name), v)
            if name != "paper-nonlinear":
                # the first design of its batch: the same integration, rounding only
                tol_gamma = tol_max = tol_mean = 1e-12
            else:
                # shares the batch (and the exponential operators) of paper-linear-nonsym, so its steps
                # differ from its own transit's: agreement to the integrator's error, not to rounding.
                # Measured at v_T = 0.02, 0.03 (commit 35aaa38): Gamma 9.1e-5, Max 1.6e-3, Mean 9.6e-4
                # with the default solver; with its rtol moved by 1e-14 to 5e-2 relative (other step
                # sequences, same accuracy) up to Gamma 1.8e-4, Max 7.6e-3, Mean 1.8e-3. Caught: Table 6
                # with C's f x 1.01 (Max 5e-2), A1's xi_d = 0 (Gamma 8e-3); a 1 % change of A1's f
                # (Max 5e-3) is inside the integrator's error.
                tol_gamma, tol_max, tol_mean = 5e-4, 1e-2, 5e-3
            assert ds["Gamma"].values[k, j] == pytest.approx(r.gamma, rel=tol_gamma)
            np.testing.assert_allclose(ds["Max"].values[k, j], r.max, rtol=tol_max)
            np.testing.assert_allclose(ds["Mean"].values[k, j], r.mean, rtol=tol_mean)
    # the designs are stored with the result
    assert ds["absorber"].sel(design="paper-nonlinear", site="C", field="xi_k").item() == pytest.approx(
        resolve_designs("paper-nonlinear")[0].absorbers["C"].xi_k)
    assert np.isnan(ds["absorber"].sel(design="none").values).all()


def test_sweep_outputs(sweep, tmp_path):
    d = sweep.to_dict()
    json.dumps(d)
    assert d["speeds"] == [0.02, 0.03] and len(d["designs"]["none"]["max"][0]) == 15
    assert d["designs"]["none"]["ratio_to_none"]["peak"] == [1.0, 1.0]
    r = sweep.ratio()
    pk = sweep.peak()
    assert r["peak_ratio"].sel(design="paper-nonlinear").values == pytest.approx(
        pk.sel(design="paper-nonlinear").values / pk.sel(design="none").values)
    assert sweep.peak(["C"]).values == pytest.approx(sweep.dataset["Max"].sel(point="C").values)
    sweep.to_netcdf(tmp_path / "s.nc")
    back = SweepResult.from_netcdf(tmp_path / "s.nc")
    np.testing.assert_array_equal(back.dataset["Max"].values, sweep.dataset["Max"].values)
    assert back.designs == sweep.designs and str(back.dataset["spec"].values[2]) == "paper-nonlinear"
    fig = sweep.plot(path=tmp_path / "s.png")
    assert len(fig.axes) == 3 and (tmp_path / "s.png").stat().st_size > 10_000
    with pytest.raises(KeyError):
        sweep.ratio("paper-linear-skew")


def test_designs_group_by_sites_and_masses(tmp_path):
    from rollerbattery.parameters import absorbers_to_toml, load_absorbers
    from rollerbattery.study.designs import design_groups

    ab = load_absorbers("paper-nonlinear")
    heavy = {n: a.model_copy(update={"mass": a.mass * 1.1}) for n, a in ab.items()}
    f = tmp_path / "heavy.toml"
    f.write_text(absorbers_to_toml(heavy))
    ds = resolve_designs(f"none,paper-nonlinear,paper-linear-nonsym,{f},paper-nonlinear")
    assert [d.label for d in ds] == ["none", "paper-nonlinear", "paper-linear-nonsym", "heavy", "paper-nonlinear#2"]
    assert design_groups(ds) == [[0], [1, 2, 4], [3]]
    g = tmp_path / "none.toml"  # not the uncontrolled reference
    g.write_text(absorbers_to_toml(heavy))
    assert [d.label for d in resolve_designs(f"none,{g}")] == ["none", "none.toml"]


def test_intervals_from_crossings():
    v = np.array([0.01, 0.02, 0.03, 0.04, 0.05])
    below = np.array([True, False, True, True, False])
    cr = [{"direction": "up", "speed": 0.015}, {"direction": "down", "speed": 0.025},
          {"direction": "up", "speed": 0.045}]
    assert _intervals(v, below, cr) == [[0.01, 0.015], [0.025, 0.045]]
    assert _intervals(v, np.array([False] * 4 + [True]), [{"direction": "down", "speed": 0.047}]) == [[0.047, 0.05]]


def _dense_first_exceedance(design, limit, lo, hi, step):
    """The last speed under the limit and the first above it on a dense grid (same batch set-up as the study)."""
    p = Parameters()
    ds = resolve_designs([design])
    prev = None
    for v in np.arange(lo, hi + step / 2, step):
        b, X = group_batch(p, ds, [0], float(v))
        r = b.evaluate(X, threads=1)
        if r.max[0].max() > limit:
            return prev, float(v)
        prev = float(v)
    return prev, None


def test_admissible_speed_agrees_with_dense_sweep():
    limit = 5e-3
    res = admissible_speed("none", limit, speeds="0.022:0.025:0.0015")
    r = res.designs["none"]
    assert r["bounded"] and r["crossings"][0]["direction"] == "up" and r["crossings"][0]["resolved"]
    v_adm = res.speed("none")
    last_ok, first_bad = _dense_first_exceedance("none", limit, 0.022, 0.025, 1e-4)
    assert last_ok is not None and first_bad is not None
    assert last_ok - 1e-9 <= v_adm <= first_bad + 1e-9 and abs(v_adm - last_ok) <= 1e-4
    assert r["gain_speed"] == 0.0 and r["gain_ratio"] == 1.0
    json.dumps(res.to_dict())


def test_admissible_speed_probe_finds_excursion_between_grid_speeds(tmp_path):
    """Max|a| of the uncontrolled battery peaks between 0.019 and 0.0191 (about 6.04e-3) while the grid
    values at 0.018, 0.019, 0.020 stay under 6e-3: the probe finds the excursion and its two crossings."""
    limit = 6.0e-3
    res = admissible_speed("none", limit, speeds="0.018:0.020:0.001")
    r = res.designs["none"]
    assert all(x <= limit for x in r["peak_grid"])
    assert [c["direction"] for c in r["crossings"]] == ["up", "down"] and r["probes"][0]["exceeds"]
    up, down = (c["speed"] for c in r["crossings"])
    assert 0.018 < up < down < 0.020 and res.speed("none") == up
    assert r["intervals"] == [[0.018, up], [down, 0.020]] and "not monotone" in r["status"]
    p, ds = Parameters(), resolve_designs(["none"])
    for s, above in ((up - 1e-4, False), (up + 1e-4, True), (down + 1e-4, False)):
        b, X = group_batch(p, ds, [0], s)
        assert (b.evaluate(X, threads=1).max[0].max() > limit) == above
    res.to_netcdf(tmp_path / "a.nc")
    res.plot(path=tmp_path / "a.png")
    no_probe = admissible_speed("none", limit, sweep=res.sweep, probe_margin=0.0)
    assert no_probe.speed("none") == 0.020 and not no_probe.designs["none"]["bounded"]


def test_admissible_speed_cli_si_limit():
    sc = Scales(beam_length=3.0, bending_stiffness=2e8, mass_per_length=400.0)
    a_si = 90.0  # m/s^2 (5e-3 in units of L_b omega_c^2 = 18500 m/s^2)
    r = runner.invoke(app, ["admissible-speed", "--limit", str(a_si), "--units", "si", "--beam-length", "3",
                            "--bending-stiffness", "2e8", "--mass-per-length", "400", "--absorbers", "none",
                            "--speeds", "0.022,0.025", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["limit"] == pytest.approx(a_si / (3.0 * sc.omega_c ** 2)) and d["limit_si"] == pytest.approx(a_si)
    n = d["designs"]["none"]
    assert n["admissible_speed_si"] == pytest.approx(n["admissible_speed"] * 3.0 * sc.omega_c)


@pytest.mark.parametrize("args,word", [
    (["sweep", "--speeds", "0.04:0.01:0.001"], "--speeds"),
    (["sweep", "--speeds", "1.5"], "--speeds"),
    (["sweep", "--absorbers", "nope"], "nope"),
    (["sweep", "--points", "P9"], "--points"),
    (["sweep", "--threads", "0"], "--threads"),
    (["sweep", "--rtol", "2"], "--rtol"),
    (["admissible-speed", "--limit", "-1"], "--limit"),
    (["admissible-speed", "--limit", "1", "--units", "g"], "--units"),
    (["admissible-speed", "--limit", "1", "--units", "si", "--beam-length", "3"], "--bending-stiffness"),
    (["admissible-speed", "--limit", "1", "--units", "si", "--beam-length", "-3", "--bending-stiffness", "1",
      "--mass-per-length", "1"], "--beam-length"),
    (["admissible-speed", "--limit", "1", "--speeds", "0.02"], "at least 2"),
    (["admissible-speed", "--limit", "1", "--xtol", "0"], "--xtol"),
    (["admissible-speed", "--limit", "1", "--probe-margin", "1"], "--probe-margin"),
    (["mistuning", "--absorbers", "none"], "none"),
    (["mistuning", "--spread", "1.5"], "--spread"),
    (["mistuning", "--mass-spread", "-0.1"], "--mass-spread"),
    (["mistuning", "--distribution", "normal", "--spread", "0.5"], "--spread"),
    (["mistuning", "--distribution", "cauchy"], "--distribution"),
    (["mistuning", "--samples", "0"], "--samples"),
    (["mistuning", "--seed", "-1"], "--seed"),
    (["mistuning", "--speed", "0"], "--speed"),
])
def test_bad_input_exits_2(args, word):
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert word in r.output and "Traceback" not in r.output


def test_sweep_cli_json_out_plot(tmp_path):
    r = runner.invoke(app, ["sweep", "--speeds", "0.03", "--absorbers", "none,paper-nonlinear", "--json",
                            "--out", str(tmp_path / "s.nc"), "--plot", str(tmp_path / "fig")])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert list(d["designs"]) == ["none", "paper-nonlinear"] and d["speeds"] == [0.03]
    assert (tmp_path / "s.nc").exists() and (tmp_path / "fig" / "sweep_ratio.png").exists()
    r = runner.invoke(app, ["sweep", "--speeds", "0.03", "--absorbers", "none,paper-nonlinear"])
    assert r.exit_code == 0 and "Speed sweep" in r.stdout


def test_draw_factors_seeded_and_bounded():
    a = draw_factors(50, 7, 0.1, seed=5)
    assert a.shape == (50, 7, 3) and np.array_equal(a, draw_factors(50, 7, 0.1, seed=5))
    assert not np.array_equal(a, draw_factors(50, 7, 0.1, seed=6))
    assert a.min() >= 0.9 and a.max() <= 1.1 and a.min() < 0.92 and a.max() > 1.08
    b = draw_factors(50, 7, {"stiffness": 0.2, "damping": 0.0, "mass": 0.05}, seed=5)
    assert np.all(b[..., 1] == 1.0) and b[..., 0].max() > 1.1 and b[..., 2].max() <= 1.05
    n = draw_factors(2000, 1, 0.1, seed=1, distribution="normal")
    assert n.min() >= 0.7 and abs(n.std() - 0.1) < 0.01


@pytest.fixture(scope="module")
def mist():
    return mistuning_study("paper-nonlinear", samples=4, seed=3, speed=0.03)


def test_mistuning_reproducible_and_saved(mist, tmp_path):
    from rollerbattery.study.mistuning import MistuningResult

    again = mistuning_study("paper-nonlinear", samples=4, seed=3, speed=0.03, threads=1)
    for var in ("factor", "Gamma", "Max", "Mean", "mass", "f", "zeta"):
        np.testing.assert_array_equal(mist.dataset[var].values, again.dataset[var].values)
    other = mistuning_study("paper-nonlinear", samples=4, seed=4, speed=0.03, uncontrolled=False)
    assert not np.array_equal(other.dataset["factor"].values, mist.dataset["factor"].values)
    ds = mist.dataset
    assert ds["factor"].shape == (4, 7, 3) and (ds["status"].values == 0).all()
    # k, d, m consistent with f, zeta: k = (2 pi f)^2 m, d = 4 pi zeta f m
    np.testing.assert_allclose(ds["stiffness"].values, (2 * np.pi * ds["f"].values) ** 2 * ds["mass"].values)
    np.testing.assert_allclose(ds["damping"].values, 4 * np.pi * ds["zeta"].values * ds["f"].values * ds["mass"].values)
    np.testing.assert_allclose(ds["mass"].values / ds["nominal_absorber"].values[None, :, 2],
                               ds["factor"].values[..., 2])
    mist.to_netcdf(tmp_path / "m.nc")
    back = MistuningResult.from_netcdf(tmp_path / "m.nc")
    np.testing.assert_array_equal(back.dataset["factor"].values, ds["factor"].values)
    np.testing.assert_array_equal(back.dataset["Gamma"].values, ds["Gamma"].values)
    d = mist.to_dict()
    json.dumps(d)
    assert d["seed"] == 3 and len(d["sample_factors"]) == 4 and d["table"]["Gamma"]["nominal"] == ds.attrs["nominal_gamma"]
    t = mist.table()
    assert t["Gamma"]["min"] <= t["Gamma"]["median"] <= t["Gamma"]["max"] and "Max C" in t
    assert t["Gamma"]["uncontrolled"] > 0
    mist.plot(path=tmp_path / "m.png")


def test_mistuned_batch_is_exact(mist):
    """A sample integrated with its own masses in the shared batch equals a transit with that sample's absorbers."""
    from rollerbattery.parameters import Absorber

    ds = mist.dataset
    p = Parameters().with_absorbers("paper-nonlinear")
    i = 2
    ab = {s: Absorber(mass=float(ds["mass"].values[i, k]), f=float(ds["f"].values[i, k]),
                      zeta=float(ds["zeta"].values[i, k]), xi_k=p.absorbers[s].xi_k, xi_d=p.absorbers[s].xi_d,
                      x=p.absorbers[s].x) for k, s in enumerate(ds["site"].values)}
    batch = MistunedBatch(p, 0.03)
    r = simulate_transit(p.with_absorbers(ab), 0.03, operators=batch.prep.operators)
    assert ds["Gamma"].values[i] == pytest.approx(r.gamma, rel=1e-10)
    np.testing.assert_allclose(ds["Max"].values[i], r.max, rtol=1e-10)
    # the nominal row of the batch is the nominal design
    r0 = simulate_transit(p, 0.03)
    assert ds.attrs["nominal_gamma"] == pytest.approx(r0.gamma, rel=1e-12)
    # a sample with the masses of the parameters but not using row_masses differs (masses matter)
    X = np.array([batch.design_row(ab)])
    assert batch.evaluate(X, threads=1).gamma[0] != pytest.approx(r.gamma, rel=1e-10)


def test_mistuning_cli_json(tmp_path):
    r = runner.invoke(app, ["mistuning", "--samples", "2", "--seed", "1", "--speed", "0.035", "--json",
                            "--out", str(tmp_path / "m.nc"), "--plot", str(tmp_path / "fig")])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["samples"] == 2 and d["spread"] == {"stiffness": 0.1, "damping": 0.1, "mass": 0.1}
    assert (tmp_path / "m.nc").exists() and (tmp_path / "fig" / "mistuning.png").exists()
    assert math.isfinite(d["table"]["peak"]["nominal"])


def test_sweep_benchmark_figures():
    """benchmarks/sweep.py with one speed and two designs: the figures make bench reports."""
    import sys
    from pathlib import Path

    bench = Path(__file__).resolve().parents[2] / "benchmarks"
    sys.path.insert(0, str(bench))
    try:
        import run
    finally:
        sys.path.remove(str(bench))
    assert "sweep" in run.BENCHMARKS
    out = run.load("sweep")(speeds="0.025,0.03", designs="none,paper-nonlinear")
    assert out["sweep_transits"] == 4 and out["sweep_failed"] == 0 and out["sweep_s"] > 0
    assert out["sweep_gamma_0p025_paper_nonlinear"] < out["sweep_gamma_0p025_none"]
