"""benchmarks/run.py: registry, --only, --list and the JSON shape (with a tiny registered benchmark)."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def load_runner():
    sys.path.insert(0, str(BENCH))
    try:
        import run
    finally:
        sys.path.remove(str(BENCH))
    return run


def test_registry_has_the_linear_design():
    run = load_runner()
    assert "linear_design" in run.BENCHMARKS
    assert callable(run.load("linear_design"))


def test_only_selects_and_merges(capsys, monkeypatch):
    run = load_runner()
    monkeypatch.setitem(run.BENCHMARKS, "tiny", "test_benchmarks:tiny_benchmark")
    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    assert run.main(["--json", "--only", "tiny"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["tiny_s"] == 0.5 and doc["benchmarks"]["tiny"]["tiny_s"] == 0.5
    assert "linear_design" not in doc["benchmarks"] and doc["machine"]["cpus"] >= 1
    assert run.main(["--only", "nonsense"]) == 2
    assert "allowed: linear_design" in capsys.readouterr().err


def tiny_benchmark():
    return {"tiny_s": 0.5}


def test_linear_design_benchmark_figures():
    """The real benchmark with a 2-generation budget: the keys that make bench reports."""
    run = load_runner()
    out = run.load("linear_design")(generations=2, loads=("nonsym",))
    assert out["linear_design_full_s"] > 0 and out["linear_design_generations"] == 2
    assert out["linear_design_nonsym_lambda_ours"] <= out["linear_design_nonsym_lambda_uncontrolled"]


def test_list_command():
    p = subprocess.run([sys.executable, str(BENCH / "run.py"), "--list"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "linear_design" in p.stdout.split()


def test_dense_output_benchmark_integrates_the_same_at_every_sample_rate():
    """The premise of benchmarks/dense_output.py: the samples never change the steps, so the rows differ by the
    samples' cost only."""
    run = load_runner()
    out = run.load("dense_output")(repeats=1)
    nfev = {out[f"dense_output_nfev_{k}"] for k in ("20", "10", "1", "0p2")}
    assert len(nfev) == 1
    assert out["dense_output_samples_20"] > out["dense_output_samples_0p2"] > 0
    assert out["dense_output_ms_20"] > 0 and out["dense_output_per_sample_us"] == out["dense_output_per_sample_us"]


def test_work_precision_rows_follow_the_tolerance():
    """benchmarks/work_precision.py integrates each row at its own tolerance: a 16 times tighter rtol gives peaks
    and Gamma closer to the tight reference (measured: 38 and 97 times) for more evaluations (2.7 times)."""
    run = load_runner()
    out = run.load("work_precision")(runs=1, designs=("none",), rtols=(1e-3, 1.6e-2))
    tight, loose = out["work_precision_rows"]
    assert out["work_precision_failed"] == 0 and (tight["rtol"], loose["rtol"]) == (1e-3, 1.6e-2)
    assert tight["peak_err"] < loose["peak_err"] / 4
    assert tight["gamma_err"] < loose["gamma_err"] / 10
    assert tight["nfev"] > 2 * loose["nfev"]
    assert tight["ms"] > 0 and loose["ms"] > 0


def test_compile_profile_names_the_generated_modules_and_counts_outermost_compiles_once():
    """benchmarks/compile_profile.py: a callee's compile is inside its caller's, so the total sums the outermost
    events only; a function compiled twice (two signatures) adds up; the hashed module names become roles."""
    run = load_runner()
    run.load("compile_profile")  # imports the module
    import compile_profile

    events = [["rollerbattery_generated_94dda4", "battery_eval", False, 2.0],
              ["rollerbattery_integrator_19ceb", "etd4", True, 5.0],
              ["rollerbattery.model.grip", "separation", False, 0.25],
              ["rollerbattery.model.grip", "separation", True, 0.5]]
    out = compile_profile.aggregate(events)
    assert out["compile_profile_compile_s"] == 5.5
    rows = {r["function"]: r for r in out["compile_profile_functions"]}
    assert rows["elements:battery_eval"] == {"function": "elements:battery_eval", "inclusive_s": 2.0,
                                             "outermost": False}
    assert rows["integrator:etd4"]["outermost"] and rows["rollerbattery.model.grip:separation"]["inclusive_s"] == 0.75
    assert [r["function"] for r in out["compile_profile_functions"]][0] == "integrator:etd4"


DIFFRAX_CHECK = """
import sys
import jax
jax.config.update("jax_enable_x64", True)
sys.path.insert(0, sys.argv[1])
import diffrax_baseline
from rollerbattery.parameters import Parameters
from rollerbattery.transit.prepare import prepare
for spec in ("none", "paper-nonlinear"):
    eq = prepare(Parameters().with_absorbers(spec), 0.025).equations
    print(spec, diffrax_baseline.rhs_rel_diff(eq, samples=8, seed=3))
"""


def test_the_diffrax_baseline_integrates_our_model():
    """Baseline (c) of benchmarks/diffrax_baseline.py: the JAX right-hand side, traced from the generated element
    functions, is the compiled one (to rounding) at random states and times, uncontrolled and with absorbers.

    Runs where jax and diffrax are installed (``pip install -e ".[bench]"``), in a subprocess: a process that has
    loaded JAX must not fork, and other tests fork worker pools."""
    if importlib.util.find_spec("jax") is None or importlib.util.find_spec("diffrax") is None:
        pytest.skip("jax and diffrax are not installed (optional: pip install -e '.[bench]')")
    p = subprocess.run([sys.executable, "-c", DIFFRAX_CHECK, str(BENCH)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    worst = {line.split()[0]: float(line.split()[1]) for line in p.stdout.splitlines()}
    assert set(worst) == {"none", "paper-nonlinear"}
    assert all(w <= 1e-10 for w in worst.values()), worst
