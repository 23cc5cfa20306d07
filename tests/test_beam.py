"""Hoisting beam: cantilever roots and Galerkin matrices against closed forms."""

import numpy as np

from rollerbattery.model import beam


def test_cantilever_roots():
    np.testing.assert_allclose(beam.cantilever_roots(4), [1.8751, 4.6941, 7.8548, 10.9955], atol=5e-5)


def test_modes_orthonormal_and_galerkin_stiffness():
    """int psi_l psi_m = delta_lm and int psi_l'' psi_m'' = beta^4 delta_lm, by quadrature."""
    x = np.linspace(0, 1, 20001)
    psi = np.array([beam.mode_shape(l, x) for l in range(1, 5)])
    w = np.full_like(x, x[1] - x[0])
    w[0] = w[-1] = w[0] / 2
    np.testing.assert_allclose((psi * w) @ psi.T, np.eye(4), atol=1e-6)
    d2 = np.gradient(np.gradient(psi, x, axis=1), x, axis=1)
    K = (d2[:, 50:-50] * w[50:-50]) @ d2[:, 50:-50].T
    beta4 = beam.stiffness_diagonal(4)
    np.testing.assert_allclose(np.diag(K), beta4, rtol=2e-2)
    # the Galerkin frequencies of the bare cantilever: omega = beta^2
    np.testing.assert_allclose(np.sqrt(np.linalg.eigvalsh(np.diag(beta4))), np.array(beam.cantilever_roots(4)) ** 2)


def test_boundary_conditions_and_tip():
    for l in range(1, 5):
        assert abs(beam.mode_shape(l, 0.0)) < 1e-12  # clamped
    np.testing.assert_allclose(beam.tip_values(4), [2, -2, 2, -2], atol=1e-6)
