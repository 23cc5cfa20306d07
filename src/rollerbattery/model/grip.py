"""Grip-imposed roller-cable separation h_i(t) (paper Eqs. 1-2).

The printed "tan theta_0" of Eq. 1 is a *time rate* (dh/dt at grip entry). With theta_0 the
geometric entry angle of the grip wedge it is s0 = v_T tan(theta_0) (docs/model.md item 16).
With tau measured from the grip's arrival under a roller:

* g_u(tau), 0 <= tau < tau1: Hermite cubic from (hc_min, slope s0) to (hc_max, slope 0);
* hc_max on the plateau tau1 <= tau < tau3;
* g_d(tau), tau3 <= tau < tauf: Hermite cubic from (hc_max, 0) to (hc_min, slope -s0);

with tau1 = lc1/(2 v_T), tau3 = (lc + lc2)/(2 v_T), tauf = lc/v_T. The grip's reference point
starts at the left cable support at t = 0, so tau_Pi = (x_Pi - x_1)/v_T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .geometry import cable_nodes, roller_abscissae


@dataclass(frozen=True)
class GripLaw:
    """Numbers of Eqs. 1-2 for one parameter set (nondimensional).

    Attributes
    ----------
    hc_min, hc_max, lc, lc2, lc1 : float
        Grip geometry.
    speed : float
        Vehicle speed v_T.
    s0 : float
        Entry rate dh/dt = v_T tan(theta_0).
    tau1, tau3, tauf : float
        End of the rise, start of the fall, end of the passage (time from arrival under a roller).
    arrival : ndarray, shape (n_rollers,)
        Arrival times tau_Pi of the grip under the rollers P1..Pn.
    x_start, x_end : float
        Abscissae of the two cable supports (the transit runs from one to the other).
    """

    hc_min: float
    hc_max: float
    lc: float
    lc2: float
    lc1: float
    speed: float
    s0: float
    tau1: float
    tau3: float
    tauf: float
    arrival: np.ndarray
    x_start: float
    x_end: float

    @classmethod
    def from_params(cls, params, speed: float | None = None) -> "GripLaw":
        """Build from :class:`~rollerbattery.parameters.Parameters` (``speed`` overrides ``transit.speed``).

        Parameters
        ----------
        params : Parameters
            model parameters (``grip``, ``transit``, ``geometry``, ``mesh``)
        speed : float, optional
            vehicle speed v_T (> 0); default ``params.transit.speed``
        """
        g = params.grip
        v = params.transit.speed if speed is None else float(speed)
        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"speed = {v!r}: must be a finite number > 0")
        nodes = cable_nodes(params)
        xr = roller_abscissae(params)
        lc1 = g.ramp_lc1
        return cls(hc_min=g.hc_min, hc_max=g.hc_max, lc=g.lc, lc2=g.lc2, lc1=lc1, speed=v,
                   s0=v * math.tan(math.radians(g.theta_0)), tau1=lc1 / (2 * v), tau3=(g.lc + g.lc2) / (2 * v),
                   tauf=g.lc / v, arrival=(xr - nodes[0]) / v, x_start=float(nodes[0]), x_end=float(nodes[-1]))

    @property
    def duration(self) -> float:
        """Transit window [0, duration]: the grip runs from the left to the right support."""
        return (self.x_end - self.x_start) / self.speed

    def coefficients(self) -> np.ndarray:
        """Flat vector for the compiled evaluator :func:`separation`."""
        return np.array([self.hc_min, self.hc_max, self.lc, self.lc2, self.lc1, self.speed, self.s0,
                         self.tau1, self.tau3, self.tauf])

    def __call__(self, t):
        """h_i(t), dh_i/dt, d2h_i/dt2 for the rollers; arrays of shape (n_rollers,) (or (len(t), n_rollers))."""
        t = np.asarray(t, dtype=float)
        c = self.coefficients()
        flat = np.atleast_1d(t)
        out = np.zeros((flat.size, 3, self.arrival.size))
        for k, tk in enumerate(flat):
            separation(tk, c, self.arrival, out[k, 0], out[k, 1], out[k, 2])
        if t.ndim == 0:
            return out[0, 0], out[0, 1], out[0, 2]
        return out[:, 0], out[:, 1], out[:, 2]


@numba.njit(cache=True, _nrt=False)
def _profile(tau, c):
    """(h, h', h'') of one roller at time tau after the grip's arrival."""
    hmin, hmax, lc, lc2, lc1, v, s0, tau1, tau3, tauf = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9]
    if tau < 0.0 or tau >= tauf:
        return 0.0, 0.0, 0.0
    if tau < tau1:
        # Eq. 1, g_u
        a2 = 4.0 / (lc1 * lc1) * (3.0 * (hmax - hmin) * v - lc1 * s0) * v
        a3 = -4.0 / (lc1 * lc1 * lc1) * (4.0 * (hmax - hmin) * v - lc1 * s0) * v * v
        return (hmin + s0 * tau + a2 * tau * tau + a3 * tau * tau * tau,
                s0 + 2.0 * a2 * tau + 3.0 * a3 * tau * tau, 2.0 * a2 + 6.0 * a3 * tau)
    if tau < tau3:
        return hmax, 0.0, 0.0
    # Eq. 1, g_d, written with y = v tau: numerator N(y) / (v (lc - lc2)^3)
    y = v * tau
    den = v * (lc - lc2) ** 3
    p = lc + lc2 - 2.0 * y
    q = lc - y
    r1 = 5.0 * lc - lc2 - 4.0 * y
    r2 = lc + 3.0 * lc2 - 4.0 * y
    A = (lc - lc2) * s0
    N = v * (hmin * r1 * p * p - 4.0 * hmax * r2 * q * q) + A * p * p * q
    # derivatives with respect to y (dp/dy = -2, dq/dy = -1, dr1/dy = dr2/dy = -4)
    dN = v * (hmin * (-4.0 * p * p - 4.0 * r1 * p) - 4.0 * hmax * (-4.0 * q * q - 2.0 * r2 * q)) \
        + A * (-4.0 * p * q - p * p)
    d2N = v * (hmin * (16.0 * p + 16.0 * p + 8.0 * r1) - 4.0 * hmax * (8.0 * q + 8.0 * q + 2.0 * r2)) \
        + A * (8.0 * q + 4.0 * p + 4.0 * p)
    return N / den, dN * v / den, d2N * v * v / den


@numba.njit(cache=True, _nrt=False)  # no allocation: compiled without reference counting (hot path)
def separation(t, c, arrival, h, hd, hdd):
    """Fill h, h', h'' (shape (n_rollers,)) at time t; ``c`` from :meth:`GripLaw.coefficients`."""
    for i in range(arrival.shape[0]):
        a, b, d = _profile(t - arrival[i], c)
        h[i] = a
        hd[i] = b
        hdd[i] = d
