"""The multi-speed aggregate max-ratio, the search box's edges and the --box option of design-nonlinear."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from rollerbattery.cli import app
from rollerbattery.design.nonlinear import (NonlinearObjective, SearchSpace, aggregate_gamma, default_aggregate,
                                            read_box, search_space)
from rollerbattery.parameters import Parameters, preset
from rollerbattery.transit.simulate import Solver, simulate_transit

runner = CliRunner()


def test_max_ratio_divides_each_speed_by_its_uncontrolled_gamma():
    G = np.array([[0.30, 0.20], [0.25, 0.40], [np.nan, 0.1]])
    g0 = np.array([0.29, 0.40])
    r = aggregate_gamma(G, "max-ratio", reference=g0)
    assert np.allclose(r[:2], [0.30 / 0.29, 1.0], rtol=1e-15) and np.isnan(r[2])
    # a plain max would rank the second design first, although it gains nothing at the second speed
    assert aggregate_gamma(G, "max")[1] > aggregate_gamma(G, "max")[0]
    assert np.allclose(aggregate_gamma(G, "max-ratio", (2.0, 1.0), g0)[:2], [0.60 / 0.29, 0.50 / 0.29])
    with pytest.raises(ValueError, match="reference"):
        aggregate_gamma(G, "max-ratio")
    with pytest.raises(ValueError, match="reference"):
        aggregate_gamma(G, "max-ratio", reference=[0.3, -1.0])


def test_default_aggregate_is_max_ratio_for_several_speeds():
    assert default_aggregate(1) == "mean" and default_aggregate(3) == "max-ratio"


def test_objective_max_ratio_uses_the_uncontrolled_transits_of_its_own_solver():
    base = Parameters().with_absorbers("paper-linear-nonsym")
    space = search_space()
    solver = Solver(sample_rate=10.0)
    obj = NonlinearObjective(base, space, (0.02, 0.03), "max-ratio", solver=solver)
    g0 = [simulate_transit(Parameters(), v, solver, absorbers="none").gamma for v in (0.02, 0.03)]
    assert obj.reference == pytest.approx(g0, rel=1e-12)
    z = space.from_rows(space.row(preset("paper-nonlinear")))[None]
    G, _ = obj.gammas(space.to_rows(z))
    assert obj(z)[0][0] == pytest.approx(max(G[0] / np.array(g0)), rel=1e-12)


def test_at_bounds_lists_the_parameters_on_an_edge():
    space = search_space()
    assert space.at_bounds(preset("paper-nonlinear")) == []
    lin = preset("paper-linear-nonsym")
    lo = space.physical_bounds()[1, 0]  # zeta_A1's lower edge
    edge = dict(preset("paper-nonlinear"))
    edge["A1"] = edge["A1"].model_copy(update={"zeta": lo})
    out = space.at_bounds(edge)
    assert len(out) == 1 and out[0].startswith("zeta_A1") and "lower edge" in out[0]
    assert lin["A1"].zeta > lo


def test_scaled_box_widens_the_log_ranges():
    space = search_space()
    wide = space.scaled(2.0)
    assert wide.f_factor == pytest.approx(2.2 ** 2) and wide.zeta_factor == pytest.approx(100.0)
    assert space.scaled(1.0) == space
    with pytest.raises(ValueError, match="box scale"):
        space.scaled(-1.0)


def test_box_file_is_read_and_validated(tmp_path):
    f = tmp_path / "box.toml"
    f.write_text("f_factor = 2.0\nzeta_range = [1e-4, 0.3]\n")
    opts = read_box(f)
    assert opts == {"f_factor": 2.0, "zeta_range": (1e-4, 0.3)}
    assert isinstance(search_space(None, **opts), SearchSpace)
    f.write_text("f_factr = 2.0\n")
    with pytest.raises(ValueError, match="unknown keys f_factr"):
        read_box(f)
    f.write_text("zeta_range = 0.3\n")
    with pytest.raises(ValueError, match=r"zeta_range = 0.3: expected \[low, high\]"):
        read_box(f)
    f.write_text("f_factor = 0.5\n")
    r = runner.invoke(app, ["design-nonlinear", "--box", str(f), "--generations", "0", "--popsize", "5"])
    assert r.exit_code == 2 and "--box: f_factor and zeta_factor must be > 1" in r.stderr, r.output


def test_cli_box_run_reports_box_and_edges(tmp_path):
    f = tmp_path / "box.toml"
    f.write_text("f_factor = 3.0\nzeta_factor = 20.0\nzeta_range = [1e-4, 0.3]\n")
    r = runner.invoke(app, ["design-nonlinear", "--box", str(f), "--generations", "1", "--popsize", "5",
                            "--seed", "2", "--json", "--no-progress"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert isinstance(d["at_bounds"], list)
