"""Tests of the Differential-Evolution driver (rollerbattery.design.evolution)."""

import concurrent.futures
import json
import os
import re
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from conftest import run_and_kill
from rollerbattery.design.evolution import EvolutionResult, evolve, read_checkpoint

SRC = Path(__file__).resolve().parents[2] / "src"
SHIFT = np.array([0.3, -1.2, 2.0])
SPHERE_BOUNDS = [(-5.0, 5.0)] * 3
ROSEN_BOUNDS = [(-2.0, 2.0), (-1.0, 3.0)]


# module level, so that process pools and dask can pickle them
def sphere(X):
    return np.sum((X - SHIFT) ** 2, axis=1)


def rosenbrock(X):
    return 100.0 * (X[:, 1] - X[:, 0] ** 2) ** 2 + (1.0 - X[:, 0]) ** 2


def flaky(X):
    """Rosenbrock that fails (nan or inf, with reasons) in part of the domain."""
    f = rosenbrock(X)
    reasons = [None] * len(X)
    for i, x in enumerate(X):
        if x[0] < -1.0:
            f[i] = np.nan
            reasons[i] = "unstable simulation"
        elif x[1] > 2.5:
            f[i] = np.inf
    return f, reasons


def assert_same(a: EvolutionResult, b: EvolutionResult):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.population, b.population)
    np.testing.assert_array_equal(a.population_energies, b.population_energies)
    assert a.nfev == b.nfev and a.generations == b.generations


@pytest.fixture(scope="module")
def rosen_ref():
    return evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=3)


def test_shifted_sphere_minimum():
    r = evolve(sphere, SPHERE_BOUNDS, popsize=25, generations=150, seed=1, names=["a", "b", "c"])
    np.testing.assert_allclose(r.x, SHIFT, atol=1e-6)
    assert r.fun < 1e-10
    assert r.nfev == 25 * (150 + 1)
    assert r.generations == 150 and r.history.shape == (151,)
    assert np.all(np.diff(r.history) <= 0)  # elitist: best never gets worse
    nh = r.normalized_history()
    assert nh[0] == 1.0 and nh[-1] < 1e-9
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["x_by_name"]["b"] == pytest.approx(-1.2, abs=1e-6)
    assert r.population.shape == (25, 3) and r.population_energies[0] == r.fun


def test_rosenbrock_minimum():
    r = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=250, seed=0)
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=1e-5)
    assert r.fun < 1e-9
    assert r.nfev == 25 * 251


def test_popsize_is_total_members():
    sizes = []

    def obj(X):
        sizes.append(X.shape)
        return sphere(X)

    r = evolve(obj, SPHERE_BOUNDS, popsize=7, generations=4, seed=0)
    assert sizes == [(7, 3)] * 5
    assert r.population.shape == (7, 3) and r.nfev == 35


def test_seed_determinism(rosen_ref):
    again = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=3)
    assert_same(rosen_ref, again)
    other = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=4)
    assert not np.array_equal(other.population, rosen_ref.population)
    first = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=0, seed=3)
    first4 = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=0, seed=4)
    assert not np.array_equal(np.sort(first.population, 0), np.sort(first4.population, 0))


def test_workers_process_pool(rosen_ref):
    assert_same(rosen_ref, evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=3, workers=2))


def test_workers_builtin_map_and_executor(rosen_ref):
    assert_same(rosen_ref, evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=3, workers=map))
    with concurrent.futures.ThreadPoolExecutor(3) as ex:
        assert_same(rosen_ref, evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=3, workers=ex))


def test_workers_dask_client(rosen_ref):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        r = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=20, seed=3, workers=client)
    assert_same(rosen_ref, r)


def test_penalized_failures():
    r = evolve(flaky, ROSEN_BOUNDS, popsize=25, generations=60, seed=2)
    assert np.isfinite(r.fun)
    np.testing.assert_allclose(r.x, [1.0, 1.0], atol=0.05)
    assert r.nfev == 25 * 61 and r.failures
    reasons = {f["reason"] for f in r.failures}
    assert "unstable simulation" in reasons
    assert "objective returned inf" in reasons
    for f in r.failures:
        assert 0 <= f["generation"] <= 60 and 0 <= f["member"] < 25
        x = np.array(f["x"])
        assert x[0] < -1.0 or x[1] > 2.5
    assert any(f["generation"] == 0 for f in r.failures)
    json.dumps(r.to_dict(), allow_nan=False)
    # all penalized values are inf, never nan
    assert not np.any(np.isnan(r.population_energies))
    same = evolve(flaky, ROSEN_BOUNDS, popsize=25, generations=60, seed=2, workers=map)
    assert_same(r, same)
    assert same.failures == r.failures


def test_tol_and_polish():
    r = evolve(sphere, SPHERE_BOUNDS, popsize=15, generations=500, seed=0, tol=1e-3)
    assert r.generations < 500 and r.history.shape == (r.generations + 1,)
    assert r.nfev == 15 * (r.generations + 1)
    p = evolve(rosenbrock, ROSEN_BOUNDS, popsize=10, generations=10, seed=0, polish=True)
    q = evolve(rosenbrock, ROSEN_BOUNDS, popsize=10, generations=10, seed=0)
    assert p.fun <= q.fun and p.nfev > q.nfev
    np.testing.assert_array_equal(p.history, q.history)


def test_all_initial_failures_raise():
    with pytest.raises(RuntimeError, match="initial population failed"):
        evolve(lambda X: np.full(len(X), np.nan), SPHERE_BOUNDS, popsize=6, generations=3)


def test_progress_bar(capsys):
    r = evolve(sphere, SPHERE_BOUNDS, popsize=10, generations=5, progress=True)
    assert r.generations == 5
    assert "5/5" in capsys.readouterr().err


SCRIPT = """
import sys, time
import numpy as np
from rollerbattery.design.evolution import evolve

def slow_rosenbrock(X):
    time.sleep(0.1)
    return 100.0 * (X[:, 1] - X[:, 0] ** 2) ** 2 + (1.0 - X[:, 0]) ** 2

evolve(slow_rosenbrock, {bounds!r}, popsize=25, generations=30, seed=5, checkpoint={ckpt!r})
print("finished")
"""


def test_checkpoint_kill_and_resume(tmp_path):
    full = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=30, seed=5)

    ckpt = tmp_path / "run.npz"
    script = tmp_path / "run.py"
    script.write_text(textwrap.dedent(SCRIPT.format(bounds=ROSEN_BOUNDS, ckpt=str(ckpt))))
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    killed_at = run_and_kill([sys.executable, str(script)], ckpt, tmp_path / "run.log", 5, timeout=30.0, env=env)
    assert killed_at >= 5

    # loadable without pickles, and killed mid-way
    with np.load(ckpt, allow_pickle=False) as z:
        assert {"population", "population_energies", "history", "bounds", "rng_state", "meta"} <= set(z.files)
        meta = json.loads(str(z["meta"][()]))
        json.loads(str(z["rng_state"][()]))
        assert z["population"].shape == (25, 2)
    assert 5 <= meta["generation"] < 30
    assert meta["settings"] == {"popsize": 25, "mutation": 0.9, "recombination": 0.9,
                                "strategy": "best1bin", "seed": 5}
    state = read_checkpoint(ckpt)
    np.testing.assert_array_equal(state["history"], full.history[:meta["generation"] + 1])

    resumed = evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=30, seed=5, resume=ckpt,
                     checkpoint=ckpt)
    np.testing.assert_array_equal(resumed.x, full.x)
    assert resumed.fun == full.fun
    np.testing.assert_array_equal(resumed.history, full.history)
    assert_same(full, resumed)
    assert read_checkpoint(ckpt)["meta"]["generation"] == 30

    bad = [(-2.0, 2.0), (-1.0, 3.5)]
    with pytest.raises(ValueError, match="different settings: bounds"):
        evolve(rosenbrock, bad, popsize=25, generations=30, seed=5, resume=ckpt)
    with pytest.raises(ValueError, match=r"mutation \(checkpoint 0.9, requested 0.7\)"):
        evolve(rosenbrock, ROSEN_BOUNDS, popsize=25, generations=30, seed=5, mutation=0.7, resume=ckpt)


def test_json_checkpoint_resume_with_failures(tmp_path):
    full = evolve(flaky, ROSEN_BOUNDS, popsize=10, generations=12, seed=8)
    ckpt = tmp_path / "run.json"
    part = evolve(flaky, ROSEN_BOUNDS, popsize=10, generations=4, seed=8, checkpoint=ckpt)
    assert part.generations == 4
    json.loads(ckpt.read_text())
    resumed = evolve(flaky, ROSEN_BOUNDS, popsize=10, generations=12, seed=8, resume=ckpt, workers=map)
    assert_same(full, resumed)
    assert resumed.failures == full.failures
    with pytest.raises(ValueError, match="popsize"):
        evolve(flaky, ROSEN_BOUNDS, popsize=12, generations=12, seed=8, resume=ckpt)


# -- the validated DE options shared by every design -----------------------------------------------------
@pytest.mark.parametrize("kw, needle", [
    ({"popsize": 3}, "popsize = 3: must be >= 5"),
    ({"generations": -1}, "generations = -1: must be >= 0"),
    ({"mutation": 3.0}, "mutation = 3.0: allowed range (0, 2]"),
    ({"mutation": (0.5, 0.4)}, "mutation = (0.5, 0.4): a dithering pair needs 0 <= low < high <= 2"),
    ({"recombination": 1.5}, "recombination = 1.5: allowed range [0, 1]"),
    ({"seed": -1}, "seed = -1: must be an integer >= 0"),
    ({"checkpoint": "c.txt"}, "checkpoint = c.txt: the file must end in .npz or .json"),
    ({"resume": "missing.npz"}, "resume = missing.npz: no such checkpoint file"),
])
def test_de_options_refuse_naming_the_parameter(kw, needle):
    from rollerbattery.design.errors import DesignInputError
    from rollerbattery.design.options import DEOptions

    with pytest.raises(DesignInputError) as exc:
        DEOptions(**kw)
    assert needle in str(exc.value) and "--" not in str(exc.value)
    with pytest.raises(DesignInputError, match=re.escape(needle)):  # evolve validates the same way
        evolve(sphere, SPHERE_BOUNDS, **{"popsize": 6, "generations": 1, **kw})


def test_de_options_defaults_and_keywords():
    from rollerbattery.design.options import DE_DEFAULTS, LINEAR_DE, NONLINEAR_DE, DEOptions, resolve_options

    assert (LINEAR_DE.generations, NONLINEAR_DE.generations) == (350, 500)
    assert {k: getattr(LINEAR_DE, k) for k in DE_DEFAULTS} == DE_DEFAULTS
    assert resolve_options(None, NONLINEAR_DE) is NONLINEAR_DE
    o = resolve_options(DEOptions(popsize=7), LINEAR_DE, popsize=None, seed=4)
    assert (o.popsize, o.seed, o.generations) == (7, 4, 350)
    with pytest.raises(TypeError, match="unknown DE options popsiz"):
        resolve_options(None, LINEAR_DE, popsiz=7)
