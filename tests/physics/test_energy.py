"""Energy conservation of the undamped, unforced nonlinear model over a long free vibration."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rollerbattery.model.system import System


@pytest.mark.parametrize("absorbers", ["none", "paper-nonlinear"])
def test_free_vibration_conserves_energy(params, absorbers):
    sys_ = System(params.with_absorbers(absorbers))
    n = sys_.n
    q0 = np.zeros(n)
    for name, val in (("theta_A1", 0.12), ("theta_B2", -0.05), ("theta_C", 0.03), ("eta_1", 2e-3), ("X_7", 0.01)):
        q0[sys_.index(name)] = val
    for name in sys_.dofs:
        if name.startswith("delta_"):
            q0[sys_.index(name)] = 0.02  # beyond x of most Table 6 absorbers: nonlinear range
    y0 = np.concatenate([q0, np.zeros(n)])
    g = sys_.rhs(damping=False)
    sol = solve_ivp(g, (0.0, 60.0), y0, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=False,
                    t_eval=np.linspace(0, 60.0, 61))
    assert sol.success
    E = np.array([sys_.energy(y[:n], y[n:]) for y in sol.y.T])
    assert E[0] > 0
    drift = np.abs(E - E[0]).max() / E[0]
    assert drift < 1e-7, drift
    # the motion is not trivial: kinetic energy exchanged with potential
    ke = np.array([0.5 * y[n:] @ sys_.mass_and_force(y[:n], y[n:])[0] @ y[n:] for y in sol.y.T])
    assert ke.max() > 0.3 * E[0]


def test_damped_free_vibration_loses_energy(params):
    sys_ = System(params.with_absorbers("paper-linear-nonsym"))
    n = sys_.n
    q0 = np.zeros(n)
    q0[sys_.index("theta_C")] = 0.02
    sol = solve_ivp(sys_.rhs(damping=True), (0.0, 40.0), np.concatenate([q0, np.zeros(n)]), method="DOP853",
                    rtol=1e-9, atol=1e-12, t_eval=[0.0, 20.0, 40.0])
    E = [sys_.energy(y[:n], y[n:]) for y in sol.y.T]
    assert E[2] < E[1] < E[0]
