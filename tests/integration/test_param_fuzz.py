"""Seeded fuzz of ``--params`` files: a value the validation accepts never ends in a traceback.

Parameter files are made from the defaults (``rollerbattery params``) with one numeric field, or a few at once,
scaled by a log-uniform factor in 1e-6..1e6, or set to a wrong type, a non-finite number, an unknown key, or
broken TOML, and run through ``modal`` and ``transit``. Every run must exit 0, 1 (a reported failure: an
integration that did not reach the end, or a modal analysis that failed) or 2 (refused; the message names
the field), and never print a traceback. The runs go through typer's CliRunner (in-process, so the compiled
code is loaded once); a few go through a real subprocess, where a traceback would reach stderr.

Runtime: each new parameter set builds its own exponential operators. The transits run with at most
``MAX_STEPS`` steps and ``MAX_SAMPLE_VALUES`` recorded values (the defaults take 375 steps and record
1.3e5 values), so a parameter set that makes the transit very stiff or very long ends in status 1 or is
refused after a second rather than after minutes; both are outcomes the test accepts anyway.
"""

from __future__ import annotations

import collections
import copy
import functools
import json
import math
import subprocess
import sys
import tomllib

import numpy as np
import pytest
import tomli_w
from typer.testing import CliRunner

from rollerbattery.cli import app
from rollerbattery.transit import prepare as preparation
from rollerbattery.transit import simulate

SEED = 20240611
DECADES = 6
"""Factors are 10**u, u uniform in [-DECADES, DECADES]."""

MAX_STEPS = 5000
MAX_SAMPLE_VALUES = 2_000_000
MAX_MESH = 12
"""Largest element count of a fuzzed mesh field: larger valid meshes compute too, but each element costs
two eigen-decompositions of a (2n x 2n) operator (seconds for the allowed 200 elements per span)."""

TRACEBACK = "Traceback"


@pytest.fixture(autouse=True)
def _bounded_transits(monkeypatch):
    monkeypatch.setattr(simulate, "Solver", functools.partial(simulate.Solver, max_steps=MAX_STEPS))
    monkeypatch.setattr(preparation, "MAX_SAMPLE_VALUES", MAX_SAMPLE_VALUES)


@pytest.fixture(scope="module")
def defaults() -> dict:
    r = CliRunner().invoke(app, ["params"])
    assert r.exit_code == 0, r.output
    return tomllib.loads(r.stdout)


def _numeric_fields(d: dict, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    """Paths of the numeric leaves (not booleans) of a nested dict."""
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out += _numeric_fields(v, prefix + (k,))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out.append(prefix + (k,))
    return out


def _get(d: dict, path):
    for k in path:
        d = d[k]
    return d


def _with(d: dict, changes: dict) -> dict:
    out = copy.deepcopy(d)
    for path, v in changes.items():
        cur = out
        for k in path[:-1]:
            cur = cur.setdefault(k, {})
        cur[path[-1]] = v
    return out


def _scaled(value, factor: float):
    """``value * factor``; a zero default is replaced by 0.01 first, an integer stays an integer."""
    if isinstance(value, int):
        n = int(round(value * factor))
        return n if n <= MAX_MESH or n > 200 else MAX_MESH
    return (value if value != 0 else 0.01) * factor


class Case:
    """One parameter file: its text and the dotted fields a refusal must name."""

    def __init__(self, label: str, text: str, fields: list[tuple[str, ...]], absorbers: bool = False):
        self.label, self.text, self.fields, self.absorbers = label, text, fields, absorbers


def _case(label, base, changes) -> Case:
    return Case(label, tomli_w.dumps(_with(base, changes)), list(changes),
                absorbers=any(p[0] == "absorbers" for p in changes))


def _names_a_field(msg: str, fields) -> bool:
    """Whether ``msg`` names one of ``fields``: ``cabin.mass`` (or an enclosing ``absorbers.D1``), or a
    model-level check's ``grip: lc2 = ...``."""
    for path in fields:
        if any(".".join(path[:k]) in msg for k in range(min(2, len(path)), len(path) + 1)):
            return True
        if path[0] in msg and path[-1] in msg:
            return True
    return False


def _run(case: Case, path, counts: collections.Counter) -> None:
    path.write_text(case.text, encoding="utf-8")
    runner = CliRunner()
    for cmd in ("modal", "transit"):
        args = [cmd, "--params", str(path), "--json"]
        if case.absorbers:  # the absorber tables of the file are the installed absorbers
            args += ["--absorbers", str(path)]
        r = runner.invoke(app, args)
        where = f"{case.label}: {cmd} ({', '.join('.'.join(f) for f in case.fields) or case.text!r})"
        assert r.exception is None or isinstance(r.exception, SystemExit), \
            f"{where}: {type(r.exception).__name__}: {r.exception}"
        assert r.exit_code in (0, 1, 2), f"{where}: exit {r.exit_code}\n{r.output}"
        assert TRACEBACK not in r.output, f"{where}\n{r.output}"
        counts[(cmd, r.exit_code)] += 1
        if r.exit_code == 2:
            msg = r.stderr
            assert msg.strip(), where
            if case.fields:
                assert _names_a_field(msg, case.fields), f"{where}: the refusal names no field changed:\n{msg}"
            else:
                assert str(path) in msg, f"{where}: the refusal names no file:\n{msg}"
        elif r.exit_code == 0 or cmd == "transit":
            # valid JSON, no NaN tokens (a failed transit reports null)
            d = json.loads(r.stdout, parse_constant=lambda c: pytest.fail(f"{where}: {c} in the JSON"))
            if cmd == "transit":
                assert (d["status"] == 0) == (r.exit_code == 0), where


def _report(counts: collections.Counter, label: str) -> None:
    print(f"\n{label}: " + ", ".join(f"{cmd} exit {code}: {n}" for (cmd, code), n in sorted(counts.items())))


def _single_field_cases(base: dict, rng: np.random.Generator, fields, per_field: int = 1) -> list[Case]:
    out = []
    for path in fields:
        for _ in range(per_field):
            f = 10.0 ** rng.uniform(-DECADES, DECADES)
            out.append(_case(f"{'.'.join(path)} x {f:.3g}", base, {path: _scaled(_get(base, path), f)}))
    return out


def _combination_cases(base: dict, rng: np.random.Generator, fields, n: int) -> list[Case]:
    out = []
    for i in range(n):
        picked = [fields[j] for j in rng.choice(len(fields), size=int(rng.integers(2, 6)), replace=False)]
        changes = {p: _scaled(_get(base, p), 10.0 ** rng.uniform(-DECADES, DECADES)) for p in picked}
        out.append(_case(f"combination {i}", base, changes))
    return out


def _bad_value_cases(base: dict, rng: np.random.Generator, fields) -> list[Case]:
    out = []
    bad = ["abc", "1.5", [1.0, 2.0], True, False, math.nan, math.inf, -math.inf, {"x": 1}]
    for k, value in enumerate(bad):
        path = fields[int(rng.integers(len(fields)))]
        out.append(_case(f"{'.'.join(path)} = {value!r}", base, {path: value}))
    out.append(_case("cabin.nmae (unknown key)", base, {("cabin", "nmae"): 1.0}))
    c = _case("[gripp] (unknown section)", base, {("gripp", "lc"): 0.4})
    c.fields = [("gripp",)]
    out.append(c)
    out.append(_case("absorbers.D1 (unknown site)", base, {("absorbers", "D1", "mass"): 0.01}))
    for k, text in enumerate(("[cabin\nmass = 1.0\n", "[cabin]\nmass = = 1\n", "[cabin]\nmass = 1e\n",
                              "[cabin]\nmass = 1.0\nmass = 2.0\n", "\x00\x01")):
        out.append(Case(f"broken TOML {k}", text, []))
    return out


def _cabin_and_absorber_fields(base):
    """The numeric fields, with one absorber site standing for the seven (they are validated alike)."""
    fields = _numeric_fields(base)
    return [p for p in fields if p[0] != "absorbers" or p[1] == "C"]


def test_reported_bugs_and_bad_values(defaults, tmp_path):
    """The reported cases, wrong types, non-finite values, unknown keys and broken TOML, plus a seeded sample."""
    rng = np.random.default_rng(SEED)
    fields = _cabin_and_absorber_fields(defaults)
    cases = [
        _case("light cabin", defaults, {("cabin", "mass"): 1e-3}),
        _case("huge arm", defaults, {("cabin", "arm_length"): 1e300}),
        _case("overdamped suspension", defaults, {("cabin", "suspension_damping_ratio"): 0.7}),
    ]
    cases += _bad_value_cases(defaults, rng, fields)
    cases += _single_field_cases(defaults, rng, [fields[j] for j in rng.choice(len(fields), 8, replace=False)])
    cases += _combination_cases(defaults, rng, fields, 3)
    counts: collections.Counter = collections.Counter()
    for k, case in enumerate(cases):
        _run(case, tmp_path / f"case{k}.toml", counts)
    _report(counts, f"{len(cases)} parameter files")
    assert counts[("transit", 0)] and counts[("modal", 2)] and counts[("transit", 2)]


@pytest.mark.slow
def test_every_field_and_combinations(defaults, tmp_path):
    """Every numeric field three times (a seeded factor each) and seeded multi-field combinations."""
    rng = np.random.default_rng(SEED + 1)
    fields = _cabin_and_absorber_fields(defaults)
    cases = _single_field_cases(defaults, rng, fields, 3) + _combination_cases(defaults, rng, fields, 30)
    counts: collections.Counter = collections.Counter()
    for k, case in enumerate(cases):
        _run(case, tmp_path / f"case{k}.toml", counts)
    _report(counts, f"{len(cases)} parameter files")
    assert counts[("transit", 0)] and counts[("transit", 2)]


@pytest.mark.parametrize("label,text,cmd,code,word", [
    ("light cabin", "[cabin]\nmass = 1e-3\n", "transit", 0, None),
    ("huge arm", "[cabin]\narm_length = 1e300\n", "modal", 2, "cabin.arm_length"),
    ("not a number", "[cable]\ntension = nan\n", "transit", 2, "cable.tension"),
    ("broken TOML", "[cabin\nmass = 1\n", "modal", 2, "not valid TOML"),
])
def test_no_traceback_in_a_real_process(tmp_path, label, text, cmd, code, word):
    path = tmp_path / "p.toml"
    path.write_text(text, encoding="utf-8")
    r = subprocess.run([sys.executable, "-m", "rollerbattery.cli", cmd, "--params", str(path), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert TRACEBACK not in r.stderr and TRACEBACK not in r.stdout, r.stderr
    assert r.returncode == code, r.stderr
    if word is not None:
        assert word in r.stderr
    else:
        assert json.loads(r.stdout)["status"] == 0
