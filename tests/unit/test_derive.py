import pytest
"""Code generation: the printer keeps operator precedence; the cache is not stale."""

import math

import numpy as np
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


@pytest.mark.slow
def test_cached_module_matches_a_fresh_generation():
    mod = derive.generated()
    cached = open(mod.__file__).read()
    assert cached == derive.generate_source()
