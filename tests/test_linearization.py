"""Linearization against central finite differences of the nonlinear equations, and the
Lagrangian derivation against a second, independent one (d'Alembert with point accelerations)."""

import numpy as np
import pytest

from rollerbattery.model.derive import generated
from rollerbattery.model.elements import BATTERY_PARAMS
from rollerbattery.model.system import System


@pytest.fixture(scope="module", params=["none", "paper-linear-nonsym", "paper-nonlinear"])
def system(request):
    from rollerbattery.parameters import Parameters

    return System(Parameters().with_absorbers(request.param))


def test_stiffness_damping_mass_by_finite_differences(system):
    lin = system.linearize()
    n = system.n
    z = np.zeros(n)
    eps = 1e-6
    K_fd = np.zeros((n, n))
    C_fd = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        K_fd[:, j] = -(system.mass_and_force(e, z)[1] - system.mass_and_force(-e, z)[1]) / (2 * eps)
        C_fd[:, j] = -(system.mass_and_force(z, e)[1] - system.mass_and_force(z, -e)[1]) / (2 * eps)
    scale = np.abs(lin.K).max()
    np.testing.assert_allclose(K_fd, lin.K, atol=1e-7 * scale)
    np.testing.assert_allclose(C_fd, lin.C, atol=1e-9)
    np.testing.assert_allclose(system.mass_and_force(z, z)[0], lin.M, atol=1e-14)
    assert np.abs(lin.K - lin.K.T).max() < 1e-12 * scale  # conservative: symmetric stiffness


def test_grip_input_matrix_by_finite_differences(system):
    lin = system.linearize()
    z = np.zeros(system.n)
    for i in range(8):
        h = np.zeros(8)
        h[i] = 1e-6
        dF = (system.mass_and_force(z, z, h)[1] - system.mass_and_force(z, z, -h)[1]) / 2e-6
        np.testing.assert_allclose(dF, lin.B_h[:, i], atol=1e-8)
    # a uniform separation only pushes the cable nodes down and the rollers up
    assert np.all(lin.B_h[system.index("X_5"), :] <= 0)


def test_linearization_away_from_reference_is_not_the_reference_one(system):
    """The finite-difference check is able to fail: at a deflected state K changes (softening)."""
    lin = system.linearize()
    n = system.n
    q = np.zeros(n)
    q[system.index("theta_A1")] = 0.2
    eps = 1e-6
    j = system.index("theta_A1")
    e = np.zeros(n)
    e[j] = eps
    col = -(system.mass_and_force(q + e, np.zeros(n))[1] - system.mass_and_force(q - e, np.zeros(n))[1]) / (2 * eps)
    assert col[j] < lin.K[j, j] * 0.999


def test_lagrange_equals_dalembert(rng):
    """M u'' + f from the Lagrangian = sum_p m_p J_p^T a_p + dV/du - Q, at random states."""
    from rollerbattery.parameters import Parameters
    from rollerbattery.model.system import battery_parameter_vector

    gen = generated()
    p = battery_parameter_vector(Parameters().with_absorbers("paper-nonlinear"))
    nu = len(gen.BATTERY_COORDS)
    names = gen.BATTERY_POINTS
    P = dict(zip(BATTERY_PARAMS, p))
    mass_of = {f"P{i}": P[f"mS{i}"] for i in range(1, 9)}
    mass_of.update({f"A{j}": P["mA"] for j in range(1, 5)})
    mass_of.update({"B1": P["mB"], "B2": P["mB"], "C": P["mC"]})
    mass_of.update({f"abs_{n}": P[f"m_{n}"] for n in ("A1", "A2", "A3", "A4", "B1", "B2", "C")})
    for _ in range(3):
        u = rng.normal(scale=0.2, size=nu)
        ud = rng.normal(scale=0.3, size=nu)
        udd = rng.normal(scale=0.3, size=nu)
        w = rng.normal(scale=0.01, size=8)
        z = np.zeros(8)
        M = np.empty((nu, nu))
        f = np.empty(nu)
        gen.battery_eval(u, ud, w, z, z, p, M, f)
        lhs = M @ udd + f

        out = np.zeros((len(names), 3, 2))
        gen.battery_points(u, ud, w, z, z, p, udd, out)
        rhs = np.zeros(nu)
        eps = 1e-6
        for k, name in enumerate(names):
            J = np.zeros((2, nu))
            for j in range(nu):
                e = np.zeros(nu)
                e[j] = eps
                op = np.zeros((len(names), 3, 2))
                om = np.zeros((len(names), 3, 2))
                gen.battery_points(u + e, ud, w, z, z, p, udd, op)
                gen.battery_points(u - e, ud, w, z, z, p, udd, om)
                J[:, j] = (op[k, 0] - om[k, 0]) / (2 * eps)
            rhs += mass_of[name] * J.T @ out[k, 2]
        for j in range(nu):
            e = np.zeros(nu)
            e[j] = eps
            Vp = gen.battery_energy(u + e, ud, w, z, z, p)[4]
            Vm = gen.battery_energy(u - e, ud, w, z, z, p)[4]
            rhs[j] += (Vp - Vm) / (2 * eps)
        # nonconservative absorber forces: Pnc = u'.Q, linear in u'
        Q = np.zeros(nu)
        for j in range(nu):
            e = np.zeros(nu)
            e[j] = 1.0
            Q[j] = gen.battery_energy(u, e, w, z, z, p)[2] * ud[j]  # Q_j = -c_j(u) u'_j
        rhs -= Q
        np.testing.assert_allclose(lhs, rhs, atol=1e-7 * np.abs(rhs).max())
