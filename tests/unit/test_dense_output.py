"""The dense output of ``etd4``: its fast evaluation of a step's samples against the interpolant's definition.

``_dense_output`` evaluates the step's interpolant (the exact solution of z' = lam z + b(s), b the grip's cubic
plus the remainder's quadratic) per sample as a Taylor polynomial in tau for the slow modes (``_slow_series``),
and takes q, q' and J y from the eigenvectors' position rows (``_sample_state``). Here it is compared with the
same interpolant evaluated mode by mode from the phi functions (``_dense_state``: ``_dense_mode`` and the stored
rows of V) and with q'' = J y + G_h h + r computed from the stored J, on the paper's operators.
"""

import numpy as np
import pytest

from rollerbattery.model.grip import separation
from rollerbattery.parameters import Parameters
from rollerbattery.transit.integrator import compiled
from rollerbattery.transit.prepare import prepare
from rollerbattery.transit.simulate import simulate_transit


def _step():
    # a transit first: on an empty cache, numba compiles etd4 together with the dense output it calls (as every
    # transit does); compiled alone first and cached, the dense output would be linked into a later compilation
    # of etd4 from the cache, whose machine code, and so the last bits of its steps, can differ
    simulate_transit(Parameters(), absorbers="none")
    prep = prepare(Parameters().with_absorbers("paper-nonlinear"), 0.025)
    ops = prep.arrays
    k = 5  # one of the operators
    lam = ops.lam[k]
    p = lam.shape[0]
    n = ops.J.shape[1]
    rng = np.random.default_rng(3)

    def modal(scale):
        return scale * (rng.standard_normal(p) + 1j * rng.standard_normal(p))

    h = 0.6  # a long step: slow modes (|lam h| < 0.5) and fast ones, samples near both ends
    t = float(prep.equations.node_times[2])
    data = prep.equations.data
    return dict(prep=prep, ops=ops, k=k, lam=lam, n=n, p=p, h=h, t=t, data=data, z=modal(1e-3),
                ck=np.stack([modal(1e-4) for _ in range(4)]), N=[modal(1e-4) for _ in range(4)],
                r=[1e-4 * rng.standard_normal(n) for _ in range(4)],
                t_out=t + np.array([0.0, 1e-3, 0.05, 0.1, 0.15, 0.35, 0.599, 0.6]))


@pytest.fixture(scope="module")
def step():
    return _step()


def _dense(s):
    mod = compiled(None)
    ops, k, p, n = s["ops"], s["k"], s["p"], s["n"]
    lam = s["lam"]
    y_out = np.full((len(s["t_out"]), 2 * n), np.nan)
    a_out = np.full((len(s["t_out"]), n), np.nan)
    c = np.complex128
    cs = np.empty((p, mod._SERIES), dtype=c)
    j = mod._dense_output(s["t"], s["h"], 0, s["t_out"], y_out, a_out, lam, 1.0 / lam, ops.VrT[k], ops.ViT[k],
                          ops.wgt[k], ops.Gh, s["data"].grip_coefficients, s["data"].arrival, s["z"], s["ck"],
                          *s["N"], *s["r"], np.empty(p, c), np.empty(p, c), np.empty(p, c), np.empty(2 * n),
                          np.empty(8), np.empty(8), np.empty(8), np.empty((4, p), c), cs, np.zeros(p, np.bool_),
                          np.full(1, -1.0))
    assert j == len(s["t_out"])
    return y_out, a_out


def test_the_samples_are_the_interpolant(step):
    """Each sample's state equals the interpolant evaluated by the phi functions and the stored V, to rounding."""
    s = step
    mod = compiled(None)
    ops, k, p, n, lam = s["ops"], s["k"], s["p"], s["n"], s["lam"]
    slow = np.abs(lam * s["h"]) < 0.5
    assert slow.any() and (~slow).any()  # both kinds of modes are exercised
    y_out, _ = _dense(s)
    bk = np.empty((4, p), np.complex128)
    mod._dense_coefficients(s["h"], s["ck"], *s["N"], bk)
    for tt, y in zip(s["t_out"], y_out):
        ref = np.empty(2 * n)
        mod._dense_state(tt - s["t"], lam, 1.0 / lam, s["z"], bk, np.empty(p, np.complex128), ops.VrT[k],
                         ops.ViT[k], ops.wgt[k], ref)
        scale = np.abs(ref).max()
        assert np.abs(y - ref).max() <= 2e-12 * scale, tt


def test_the_sampled_accelerations_are_J_y_plus_the_forcing(step):
    """q'' at a sample = J y + G_h h(t) + the remainder's quadratic interpolant, with the stored J."""
    s = step
    ops, k, n = s["ops"], s["k"], s["n"]
    y_out, a_out = _dense(s)
    ru, ra, rb, rc = s["r"]
    hv = [np.empty(8) for _ in range(3)]
    for tt, y, a in zip(s["t_out"], y_out, a_out):
        sig = (tt - s["t"]) / s["h"]
        rm = 0.5 * (ra + rb)
        r = ru + sig * (-3 * ru + 4 * rm - rc) + sig ** 2 * (2 * ru - 4 * rm + 2 * rc)
        separation(tt, s["data"].grip_coefficients, s["data"].arrival, *hv)
        ref = ops.J[k] @ y + ops.Gh @ hv[0] + r
        assert np.abs(a - ref).max() <= 2e-12 * np.abs(ref).max(), tt
