"""Code generation: the printer keeps operator precedence; the cache is not stale; the shipped module."""

import hashlib
import importlib.util
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from rollerbattery.model import derive


def _compile(expr, syms):
    lines = [f"def fn({', '.join(s.name for s in syms)}):"]
    derive._emit(lines, [("r", expr)])
    lines.append("    return r")
    ns = {"math": math}
    exec("\n".join(lines), ns)
    return ns["fn"]


def test_printer_precedence(rng):
    a, b, c = sp.symbols("a b c", real=True)
    exprs = [a / b**2, a * b**-3 * c, sp.exp(-a**2 / b**2) * c, (a + b) ** 2 / (c - a) ** 4, a**2.5 / b, 1 / (a * b) ** 2]
    for e in exprs:
        fn = _compile(e, [a, b, c])
        ref = sp.lambdify([a, b, c], e, "math")
        for _ in range(5):
            x = rng.uniform(0.5, 2.0, 3)
            assert math.isclose(fn(*x), ref(*x), rel_tol=1e-12), e


def test_the_paper_battery_ships_the_derivation_of_the_current_model():
    path = derive.shipped_path()
    stale = sorted(f.name for f in derive.SHIPPED_DIR.glob("rb_*.py") if f != path)
    assert path.is_file() and not stale, (
        f"the shipped module {path.name} is missing or {stale} are stale: run python scripts/ship_generated_model.py"
    )


def test_a_shipped_topology_loads_without_sympy(tmp_path, monkeypatch):
    """A fresh cache takes the shipped text and its bytecode; the derivation is never called."""
    def refuse(tree=None):
        raise AssertionError("derived although the package ships this topology")

    monkeypatch.setenv("ROLLERBATTERY_CACHE", str(tmp_path))
    monkeypatch.setattr(derive, "_MODULES", {})
    monkeypatch.setattr(derive, "generate_source", refuse)
    mod_name = "rollerbattery_generated_" + hashlib.sha256(derive.shipped_path().name.encode()).hexdigest()[:16]
    in_use = sys.modules.get(mod_name)  # the module the other tests run; put back afterwards
    try:
        mod = derive.generated()
        assert mod.__name__ == mod_name
        assert Path(mod.__file__).read_text() == derive.shipped_path().read_text() + derive._kernels_section()
        assert Path(importlib.util.cache_from_source(mod.__file__)).is_file()
        assert mod.N_ROLLERS == 8 and mod.BATTERY_ROLLERS == tuple(f"P{i}" for i in range(1, 9))
    finally:
        if in_use is None:
            sys.modules.pop(mod_name, None)
        else:
            sys.modules[mod_name] = in_use


@pytest.mark.slow
def test_cached_module_matches_a_fresh_generation():
    """The module in use (for the paper's battery: the shipped one) is what the derivation prints."""
    mod = derive.generated()
    cached = open(mod.__file__).read()
    shipped_with = re.search(r"with sympy (\S+)\. Do not edit", cached.splitlines()[0])
    if shipped_with and shipped_with.group(1) != sp.__version__:
        pytest.skip(f"the shipped module was printed by sympy {shipped_with.group(1)}, this is {sp.__version__}")
    fresh = derive.generate_source()
    assert cached == fresh
    assert derive.shipped_path().read_text() == derive.generate_elements()
