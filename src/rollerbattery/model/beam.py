"""Hoisting beam: unit Euler-Bernoulli cantilever, Galerkin discretization with its own modes.

psi_l(x) = cosh(b x) - cos(b x) - s_l (sinh(b x) - sin(b x)),  s_l = (cosh b + cos b)/(sinh b + sin b),
with b = beta_l the roots of 1 + cos(b) cosh(b) = 0. The modes are orthonormal on [0, 1], so the
beam's kinetic energy is 1/2 sum eta_l'^2 and its strain energy 1/2 sum beta_l^4 eta_l^2.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.optimize import brentq


@lru_cache(maxsize=None)
def cantilever_roots(n: int) -> tuple[float, ...]:
    """First ``n`` roots beta_l L of 1 + cos(b) cosh(b) = 0 (1.8751, 4.6941, 7.8548, 10.9955, ...)."""
    f = lambda b: 1.0 + np.cos(b) * np.cosh(b)  # noqa: E731
    roots = []
    for l in range(1, n + 1):
        guess = (2 * l - 1) * np.pi / 2
        roots.append(brentq(lambda b: np.cos(b) + 1.0 / np.cosh(b), guess - 0.6, guess + 0.6, xtol=1e-14))
    assert all(abs(f(r)) < 1e-6 * np.cosh(r) for r in roots)
    return tuple(roots)


def mode_shape(l: int, x: np.ndarray | float) -> np.ndarray:
    """Mode ``l`` (1-based) psi_l(x) of the unit cantilever, normalized to unit L2 norm.

    Parameters
    ----------
    l : int
        mode number, 1-based
    x : float or ndarray
        abscissa along the unit beam, 0 (clamp) to 1 (tip)
    """
    b = cantilever_roots(l)[l - 1]
    s = (np.cosh(b) + np.cos(b)) / (np.sinh(b) + np.sin(b))
    x = np.asarray(x, dtype=float)
    return np.cosh(b * x) - np.cos(b * x) - s * (np.sinh(b * x) - np.sin(b * x))


def tip_values(n: int) -> np.ndarray:
    """psi_l(1) for l = 1..n (= +2, -2, +2, -2, ...), shape (n,).

    Parameters
    ----------
    n : int
        number of modes
    """
    return np.array([mode_shape(l, 1.0) for l in range(1, n + 1)])


def stiffness_diagonal(n: int) -> np.ndarray:
    """beta_l^4: the diagonal of the beam's stiffness matrix in the modal coordinates, shape (n,).

    Parameters
    ----------
    n : int
        number of modes
    """
    return np.array(cantilever_roots(n)) ** 4
