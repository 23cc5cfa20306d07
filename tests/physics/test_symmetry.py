"""Mirror symmetry: a symmetric geometry gives purely symmetric or skew-symmetric modes."""

import numpy as np

from rollerbattery.linear.modal import modal_analysis
from rollerbattery.model.system import System

MIRROR = {"theta_A1": ("theta_A4", -1), "theta_A2": ("theta_A3", -1), "theta_B1": ("theta_B2", -1),
          "theta_C": ("theta_C", -1), "delta_A1": ("delta_A4", 1), "delta_A2": ("delta_A3", 1),
          "delta_B1": ("delta_B2", 1), "delta_C": ("delta_C", 1)}


def mirror_matrix(system):
    n = system.n
    P = np.zeros((n, n))
    nx = len(system.nodes)
    pairs = dict(MIRROR)
    pairs.update({v[0]: (k, v[1]) for k, v in MIRROR.items()})
    for i, d in enumerate(system.dofs):
        if d in pairs:
            tgt, s = pairs[d]
            P[system.index(tgt), i] = s
        elif d.startswith("X_"):
            k = int(d[2:])
            P[system.index(f"X_{nx + 1 - k}"), i] = 1
        elif d.startswith("eta_"):
            P[i, i] = 1
    return P


def _symmetric_params(params, absorbers):
    p = params.replace(geometry={"phi_R": 0.0, "left_span": 0.5, "right_span": 0.5},
                       mesh={"left_span_elements": 3, "right_span_elements": 3})
    return p.with_absorbers(absorbers)


def test_symmetric_geometry_gives_symmetric_or_skew_modes(params):
    # symmetric absorber set: same tuning on mirrored sites
    from rollerbattery.parameters import Absorber

    ab = {n: Absorber(mass=m, f=f, zeta=0.02) for n, m, f in
          (("A1", 0.00128, 0.15), ("A4", 0.00128, 0.15), ("A2", 0.00128, 0.11), ("A3", 0.00128, 0.11),
           ("B1", 0.003193, 0.07), ("B2", 0.003193, 0.07), ("C", 0.0166, 0.28))}
    for absorbers in (None, ab):
        s = System(_symmetric_params(params, absorbers))
        P = mirror_matrix(s)
        assert np.allclose(P @ P, np.eye(s.n))
        lin = s.linearize()
        np.testing.assert_allclose(P.T @ lin.K @ P, lin.K, atol=1e-12)
        np.testing.assert_allclose(P.T @ lin.M @ P, lin.M, atol=1e-12)
        r = modal_analysis(lin)
        kinds = []
        for k in range(s.n):
            phi = r.shapes[:, k]
            if np.allclose(P @ phi, phi, atol=1e-7):
                kinds.append("sym")
            elif np.allclose(P @ phi, -phi, atol=1e-7):
                kinds.append("skew")
            else:
                kinds.append("neither")
        assert "neither" not in kinds
        assert kinds[0] == "skew" and kinds[1] == "sym"


def test_paper_geometry_is_only_nearly_symmetric(params):
    """The paper: L1 < L3 gives non-perfectly symmetric modes; mode 1 stays close to skew (mass-weighted)."""
    s = System(params.with_absorbers(None))
    lin = s.linearize()
    r = modal_analysis(lin, 9)
    names = [d for d in s.dofs if d.startswith("theta")]
    idx = [s.index(d) for d in names]
    m = np.diag(lin.M)[idx]

    def corr(phi):
        mir = np.zeros_like(phi)
        for a, (b, sign) in MIRROR.items():
            if a in names:
                mir[names.index(b)] = sign * phi[names.index(a)]
                mir[names.index(a)] = sign * phi[names.index(b)]
        return (m * phi) @ mir / ((m * phi) @ phi)

    c1 = corr(r.shapes[idx, 0])
    c2 = corr(r.shapes[idx, 1])
    assert c1 < -0.8 and c2 > 0.6  # mode 1 nearly skew, mode 2 nearly symmetric
    assert abs(c1 + 1) > 1e-3 and abs(c2 - 1) > 1e-3  # but not exactly: the spans differ
