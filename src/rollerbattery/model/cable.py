"""Prestressed string discretized with two-node linear elements (consistent mass)."""

from __future__ import annotations

import numpy as np


def element_matrices(h: float, tension: float, mass_per_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Consistent mass mu h/6 [[2,1],[1,2]] and stiffness T0/h [[1,-1],[-1,1]] of one element.

    Parameters
    ----------
    h : float
        element length
    tension : float
        cable tension T0
    mass_per_length : float
        cable mass per unit length mu
    """
    m = mass_per_length * h / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    k = tension / h * np.array([[1.0, -1.0], [-1.0, 1.0]])
    return m, k


def assemble(nodes: np.ndarray, tension: float, mass_per_length: float) -> tuple[np.ndarray, np.ndarray]:
    """Mass and stiffness matrices of the free nodes (supports removed), shape (n-2, n-2) each.

    Parameters
    ----------
    nodes : ndarray, shape (n,)
        node abscissae, supports first and last
    tension : float
        cable tension T0
    mass_per_length : float
        cable mass per unit length mu
    """
    n = len(nodes)
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    for e in range(n - 1):
        m, k = element_matrices(nodes[e + 1] - nodes[e], tension, mass_per_length)
        idx = np.array([e, e + 1])
        M[np.ix_(idx, idx)] += m
        K[np.ix_(idx, idx)] += k
    return M[1:-1, 1:-1], K[1:-1, 1:-1]
