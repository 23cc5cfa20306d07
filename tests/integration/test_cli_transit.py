"""CLI: transit and cycle."""

import json
import subprocess
import sys

import pytest


def _run(*args):
    return subprocess.run([sys.executable, "-m", "rollerbattery.cli", *args], capture_output=True, text=True,
                          timeout=300)


def test_transit_json_keys_and_paper_column(tmp_path):
    r = _run("transit", "--absorbers", "paper-nonlinear", "--json", "--out", str(tmp_path / "t.nc"),
             "--plot", str(tmp_path / "fig"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d) >= {"points", "gamma", "status", "wall_s"}
    assert list(d["points"]) == ["P1", "P2", "P3", "P4", "P5", "P6", "P7", "P8", "A1", "A2", "A3", "A4", "B1", "B2", "C"]
    assert set(d["points"]["C"]) == {"mean", "max"} and d["status"] == 0
    assert d["paper"]["column"] == "nonlinear"
    assert (tmp_path / "t.nc").exists() and (tmp_path / "fig" / "transit_absorber_cycles.png").exists()
    assert (tmp_path / "fig" / "grip_separations.png").stat().st_size > 10_000


def test_transit_table_and_bad_input():
    r = _run("transit", "--speed", "0.03")
    assert r.returncode == 0 and "Gamma (Eq. 9)" in r.stdout and "paper" not in r.stdout.split("\n")[0]
    for args, word in ((("--speed", "0"), "--speed"), (("--rtol", "2"), "--rtol"), (("--method", "euler"), "--method"),
                       (("--absorbers", "nope"), "nope")):
        r = _run("transit", *args)
        assert r.returncode == 2 and word in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("args,word", [(("--k", "-1", "--d", "0.1"), "--k"), (("--k", "1", "--d", "0.1", "--xi-k", "1"), "--xi-k")])
def test_cycle_refuses(args, word):
    r = _run("cycle", *args)
    assert r.returncode == 2 and word in r.stderr


def test_cycle_json_and_plot(tmp_path):
    r = _run("cycle", "--k", "2", "--d", "0.1", "--xi-k", "0.5", "--x", "0.01", "--amplitude", "1e-4", "--json",
             "--plot", str(tmp_path / "c.png"))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["secant_stiffness"] == pytest.approx(2 * (1 - 0.5 * 0.9999), rel=1e-6)
    assert (tmp_path / "c.png").exists()
