"""Cable string elements against the discrete-string closed form."""

import numpy as np
import scipy.linalg as sla

from rollerbattery.model import cable


def test_equally_spaced_string_eigenvalues():
    T, rho, L, ne = 0.009, 0.031, 2.823, 20
    h = L / ne
    M, K = cable.assemble(np.linspace(0, L, ne + 1), T, rho)
    w2 = sla.eigh(K, M, eigvals_only=True)
    k = np.arange(1, ne) * np.pi / L
    closed = 6 * T / (rho * h**2) * (1 - np.cos(k * h)) / (2 + np.cos(k * h))
    np.testing.assert_allclose(np.sort(w2), np.sort(closed), rtol=1e-10)
    # and the continuum limit for the lowest mode
    assert abs(np.sqrt(w2[0]) / (np.pi / L * np.sqrt(T / rho)) - 1) < 2e-3


def test_element_matrices():
    m, k = cable.element_matrices(0.5, 2.0, 3.0)
    np.testing.assert_allclose(m.sum(), 3.0 * 0.5)  # total mass mu h
    np.testing.assert_allclose(k @ np.ones(2), 0)  # rigid translation is strain-free
