"""Hoisting beam: cantilever roots and Galerkin matrices against closed forms."""

import numpy as np
import scipy.linalg as sla
from scipy.integrate import simpson
from scipy.optimize import brentq

from rollerbattery.model import beam


def _frequency_equation_roots(n):
    """First ``n`` roots of 1 + cos(b) cosh(b) = 0, bracketed around (2l - 1) pi / 2 (l = 1..n)."""
    f = lambda b: 1.0 + np.cos(b) * np.cosh(b)  # noqa: E731
    return np.array([brentq(f, (2 * l - 1) * np.pi / 2 - 0.5, (2 * l - 1) * np.pi / 2 + 0.5, xtol=1e-14)
                     for l in range(1, n + 1)])


def test_cantilever_roots():
    np.testing.assert_allclose(beam.cantilever_roots(4), [1.8751, 4.6941, 7.8548, 10.9955], atol=5e-5)
    # the module solves cos(b) + 1/cosh(b) = 0; here the frequency equation itself
    np.testing.assert_allclose(beam.cantilever_roots(4), _frequency_equation_roots(4), rtol=1e-13)


def _galerkin_by_quadrature(n, h=2e-4):
    """Mass and stiffness matrices int psi_l psi_m and int psi_l'' psi_m'' on [0, 1] (Simpson).

    psi'' is the second central difference of :func:`beam.mode_shape` with step ``h``; its relative
    error h^2 beta^2 / 12 is 4e-7 for beta_4 = 11 at h = 2e-4.
    """
    x = np.linspace(0.0, 1.0, 2001)
    psi = np.array([beam.mode_shape(l, x) for l in range(1, n + 1)])
    d2 = np.array([(beam.mode_shape(l, x + h) - 2 * beam.mode_shape(l, x) + beam.mode_shape(l, x - h)) / h**2
                   for l in range(1, n + 1)])
    Mq = simpson(psi[:, None, :] * psi[None, :, :], x=x, axis=-1)
    Kq = simpson(d2[:, None, :] * d2[None, :, :], x=x, axis=-1)
    return Mq, Kq


def test_modes_orthonormal_and_galerkin_stiffness():
    """int psi_l psi_m = delta_lm and int psi_l'' psi_m'' = beta^4 delta_lm, by quadrature.

    Measured: the mass matrix is the identity to 5e-13, each stiffness row equals beta_l^4 delta_lm to
    4e-6 of beta_l^4. A root off by the tabulated precision (5e-5 in beta_1) moves beta_1^4 by 1e-4.
    """
    Mq, Kq = _galerkin_by_quadrature(4)
    np.testing.assert_allclose(Mq, np.eye(4), atol=1e-10)
    beta4 = beam.stiffness_diagonal(4)
    assert np.all(np.abs(Kq - np.diag(beta4)).max(axis=1) < 2e-5 * beta4)


def test_bare_cantilever_frequencies_are_the_closed_form():
    """Galerkin frequencies of the bare cantilever, from the quadrature matrices: omega_l = beta_l^2.

    beta_l from the frequency equation 1 + cos(b) cosh(b) = 0 (1.8751, 4.6941, 7.8548, 10.9955);
    measured agreement 3e-7, checked to 2e-6. The matrices come from the shapes alone (not from
    ``stiffness_diagonal``); a relative error of 1e-4 in a shape's coefficient s_l moves omega by 13 %.
    Ritz frequencies are stationary in the shapes' errors, so the roots are checked on their own above.
    """
    Mq, Kq = _galerkin_by_quadrature(4)
    omega = np.sqrt(sla.eigh(Kq, Mq, eigvals_only=True))
    np.testing.assert_allclose(omega, _frequency_equation_roots(4) ** 2, rtol=2e-6)


def test_boundary_conditions_and_tip():
    for l in range(1, 5):
        assert abs(beam.mode_shape(l, 0.0)) < 1e-12  # clamped
    np.testing.assert_allclose(beam.tip_values(4), [2, -2, 2, -2], atol=1e-6)
