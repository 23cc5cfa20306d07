"""Template of the compiled transit integrators: exponential ETDRK4 (default) and Bogacki-Shampine 3(2).

Not imported directly: :mod:`rollerbattery.transit.integrator` writes this text, after an
import of the kernels of the generated model module, into a module file keyed by the model's
hash, so numba caches the compiled integrator on disk and a change of the model can never run
a stale integrator.

Contract of the integrators ``etd4`` and ``bs3`` (all times nondimensional; the named tuples are
those of :mod:`rollerbattery.model.contracts`):

* integrates y' = (q', q''(t, q, q')) from y0 at ``t_start`` to ``t_end``, never stepping across
  a breakpoint of ``intervals`` (an ``Intervals``): every step ends at or before the next one, each
  interval between breakpoints is integrated with the cable element ``intervals.seg[k]`` of that
  interval, and the FSAL stage is re-evaluated after each breakpoint (the inputs lose smoothness
  there);
* error control (``control``, a ``StepControl``): the local error estimate e of each step is
  accepted when sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y_new,i|)))^2)) <= 1, with a PI
  step-size controller (beta = 0.04);
* the model: ``data`` (a ``TransitData``) and the scratch ``work`` (a ``TransitWork``) of
  ``transit_accel``;
* output: y at the sample times ``t_out`` (sorted, inside the window) by the method's dense output;
* returns (status, t_reached, nfev, n_accepted, n_rejected); status (the integer values of
  :class:`rollerbattery.transit.status.TransitStatus`) 0 success, 1 too many steps, 2 step-size
  collapse (h < 1e-12 (1 + |t|)), 3 non-finite or diverged state (any |y_i| > ``control.ymax``),
  6 (``etd4``) more contact events than ``work.ev_t`` holds (a chattering unilateral contact);
* unilateral contact (``data.unilateral``, ``etd4`` only, with ``events = work``): the contact state
  ``work.lifted`` is set from the sign of the contact forces g_i = F_i,static - s K e_i at ``t_start``; a
  step whose end has a contact force of the other sign (at its end, or by the dense output at a quarter,
  half or three quarters of it or at an output sample inside it, confirmed by the step to there) is
  shortened by false position (Illinois) on its step size until it ends just past the first switch,
  |g_i| <= 1e-10 max F_static, and that contact switches there (the event: ``work.ev_t``, ``work.ev_r``,
  ``work.ev_n``); the remainder is re-evaluated after it, as after a breakpoint.
  On failure the outputs past ``t_reached`` are NaN.
"""
# ruff: noqa: F821  (transit_accel and N_ROLLERS are imported from the generated model module above)
import math

import numba
import numpy as np

from rollerbattery.model.contracts import TransitData
from rollerbattery.model.grip import separation


@numba.njit(cache=True, _nrt=False)
def _f(t, seg, y, k, n, data, work):
    for i in range(n):
        k[i] = y[n + i]
    transit_accel(t, seg, y[:n], y[n:], k[n:], data, work)


@numba.njit(cache=True)
def _initial_samples(y, t_start, t_out, y_out):
    """Fill the samples at or before ``t_start`` with the initial state; the index of the next one."""
    j = 0
    while j < t_out.shape[0] and t_out[j] <= t_start:
        for i in range(y.shape[0]):  # element loops: numba's slice assignment compiles its broadcasting messages
            y_out[j, i] = y[i]
        j += 1
    return j


@numba.njit(cache=True)
def _clip_step(t, h, t_b, h_max):
    """The next step size, never past the breakpoint ``t_b``; (h, last step of the interval)."""
    if h > h_max:
        h = h_max
    if t + h >= t_b - 1e-12 * (1.0 + abs(t_b)):
        return t_b - t, True
    return h, False


@numba.njit(cache=True, _nrt=False)
def _error_norm(e, y, ynew, rtol, atol, ymax):
    """RMS of e_i / (atol_i + rtol max(|y_i|, |ynew_i|)), and whether ynew is finite and within ymax."""
    m = y.shape[0]
    err = 0.0
    finite = True
    for i in range(m):
        sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
        err += (e[i] / sc) * (e[i] / sc)
        if not (abs(ynew[i]) <= ymax):
            finite = False
    return math.sqrt(err / m), finite


@numba.njit(cache=True)
def _grow(err, err_old):
    """Step-size factor after an accepted step: PI controller for a 2nd/3rd-order error (exponent 1/3)."""
    fac = 0.9 * err ** (-1.0 / 3.0 + 0.08 * 0.75) * err_old ** 0.08 if err > 0 else 5.0
    return min(5.0, max(0.2, fac))


@numba.njit(cache=True)
def _shrink(err):
    """Step-size factor after a rejected step."""
    return max(0.2, 0.9 * err ** (-1.0 / 3.0))


@numba.njit(cache=True)
def _nan_tail(y_out, j_out):
    """Mark the samples the integration did not reach."""
    for j in range(j_out, y_out.shape[0]):
        for i in range(y_out.shape[1]):
            y_out[j, i] = np.nan


@numba.njit(cache=True)
def sample_points(t_out, y_out, a_out, data, n_points, pts_out):
    """Point kinematics (positions, velocities, accelerations) at the samples from q, q', q''."""
    m = y_out.shape[1]
    n = m // 2
    buf = np.empty((n_points, 3, 2))
    hs = np.empty((3, N_ROLLERS))
    us = np.empty((3, data.A_idx.shape[0]))
    for j in range(t_out.shape[0]):
        ok = y_out[j, 0] == y_out[j, 0]
        if ok:
            transit_points_into(t_out[j], y_out[j, :n], y_out[j, n:], a_out[j], buf, data, hs, us)
        for i in range(n_points):
            for c in range(3):
                for d in range(2):
                    pts_out[j, i, c, d] = buf[i, c, d] if ok else np.nan


@numba.njit(cache=True)
def sample_accelerations(t_out, y_out, seg_out, data, work, qdd_out):
    """q'' at the samples from the model (for integrators without an acceleration dense output)."""
    n = y_out.shape[1] // 2
    for j in range(t_out.shape[0]):
        if not (y_out[j, 0] == y_out[j, 0]):
            for i in range(qdd_out.shape[1]):
                qdd_out[j, i] = np.nan
            continue
        transit_accel(t_out[j], seg_out[j], y_out[j, :n], y_out[j, n:], qdd_out[j], data, work)


@numba.njit(cache=True)
def bs3(y0, t_start, t_end, intervals, control, t_out, y_out, data, work):
    """Bogacki-Shampine 3(2) with FSAL and cubic Hermite dense output (contract in the module docstring).

    Its stability interval on the imaginary axis is |h lambda| <= sqrt(3) with |R| < 1 inside,
    against about 1.3 for lightly damped modes with Dormand-Prince 5(4) (whose |R(iy)| exceeds 1 slightly
    for small y): per evaluation of the right-hand side it allows 2.6 times more time where
    the step is limited by the stability of the stiff beam and cable modes, as here (a
    Dormand-Prince 5(4) integrator, removed after the comparison of docs/model.md, amplified the
    nearly undamped upper beam mode at its stability limit).
    """
    m = y0.shape[0]
    n = m // 2
    rtol, atol, h_max, max_steps, ymax = control.rtol, control.atol, control.h_max, control.max_steps, control.ymax
    breakpoints, seg = intervals.breakpoints, intervals.seg
    y = y0.copy()
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    yt = np.empty(m)
    ynew = np.empty(m)
    nfev = 0
    nacc = 0
    nrej = 0
    n_out = t_out.shape[0]
    j_out = _initial_samples(y, t_start, t_out, y_out)
    t = t_start
    h = control.h_init
    err_old = 1e-4
    status = 0
    nb = breakpoints.shape[0]
    for kb in range(nb - 1):
        t_a = breakpoints[kb]
        t_b = breakpoints[kb + 1]
        if t_b <= t_start or t_a >= t_end:
            continue
        t_b = min(t_b, t_end)
        if t < t_a:
            t = t_a
        sg = seg[kb]
        _f(t, sg, y, k1, n, data, work)
        nfev += 1
        last = False
        while not last:
            if nacc + nrej >= max_steps:
                status = 1
                break
            h, last = _clip_step(t, h, t_b, h_max)
            if h < 1e-12 * (1.0 + abs(t)):
                status = 2
                break
            for i in range(m):
                yt[i] = y[i] + 0.5 * h * k1[i]
            _f(t + 0.5 * h, sg, yt, k2, n, data, work)
            for i in range(m):
                yt[i] = y[i] + 0.75 * h * k2[i]
            _f(t + 0.75 * h, sg, yt, k3, n, data, work)
            for i in range(m):
                ynew[i] = y[i] + h * (2.0 / 9.0 * k1[i] + 1.0 / 3.0 * k2[i] + 4.0 / 9.0 * k3[i])
            _f(t + h, sg, ynew, k4, n, data, work)
            nfev += 3
            for i in range(m):
                yt[i] = h * (-5.0 / 72.0 * k1[i] + 1.0 / 12.0 * k2[i] + 1.0 / 9.0 * k3[i] - 0.125 * k4[i])
            err, finite = _error_norm(yt, y, ynew, rtol, atol, ymax)
            if not finite or not (err == err):
                if h < 1e-9 * (1.0 + abs(t)):
                    status = 3
                    break
                h *= 0.1
                last = False
                nrej += 1
                continue
            if err <= 1.0:
                while j_out < n_out and t_out[j_out] <= t + h:
                    th = (t_out[j_out] - t) / h
                    h00 = (1.0 + 2.0 * th) * (1.0 - th) * (1.0 - th)
                    h10 = th * (1.0 - th) * (1.0 - th)
                    h01 = th * th * (3.0 - 2.0 * th)
                    h11 = th * th * (th - 1.0)
                    for i in range(m):
                        y_out[j_out, i] = h00 * y[i] + h10 * h * k1[i] + h01 * ynew[i] + h11 * h * k4[i]
                    j_out += 1
                fac = _grow(err, err_old)
                err_old = max(err, 1e-4)
                t = t + h
                for i in range(m):
                    y[i] = ynew[i]
                    k1[i] = k4[i]
                nacc += 1
                h = h * fac
            else:
                h = h * _shrink(err)
                last = False
                nrej += 1
        if status != 0:
            break
        if t >= t_end - 1e-12 * (1.0 + abs(t_end)):
            break
    _nan_tail(y_out, j_out)
    return status, t, nfev, nacc, nrej


# ---- exponential integrator -------------------------------------------------------------------
_INVFACT = np.array([1.0 / math.factorial(k) for k in range(20)])


@numba.njit(cache=True)
def _phis(z):
    """exp(z), phi_1(z) .. phi_4(z) for complex z.

    phi_0 = exp, phi_(k+1)(z) = (phi_k(z) - 1/k!) / z. Near 0 (|z| < 0.5) phi_4 is summed from
    its Taylor series (14 terms: truncation below 1e-16) and the others follow upwards,
    phi_k = 1/k! + z phi_(k+1), which is stable there.
    """
    if z.real * z.real + z.imag * z.imag < 0.25:
        p4 = _INVFACT[17] + 0.0j
        for j in range(16, 3, -1):
            p4 = _INVFACT[j] + z * p4
        p3 = _INVFACT[3] + z * p4
        p2 = 0.5 + z * p3
        p1 = 1.0 + z * p2
        e = 1.0 + z * p1
        return e, p1, p2, p3, p4
    e = np.exp(z)
    iz = 1.0 / z
    p1 = (e - 1.0) * iz
    p2 = (p1 - 1.0) * iz
    p3 = (p2 - 0.5) * iz
    p4 = (p3 - 1.0 / 6.0) * iz
    return e, p1, p2, p3, p4


@numba.njit(cache=True, _nrt=False)
def _phi_tables(lam, h, ph, ph2):
    """ph[j, k] = phi_j(lam_k h) and ph2[j, k] = phi_j(lam_k h / 2), j = 0..4 (phi_0 = exp)."""
    for k in range(lam.shape[0]):
        zh = lam[k] * (0.5 * h)
        ph2[0, k], ph2[1, k], ph2[2, k], ph2[3, k], ph2[4, k] = _phis(zh)
        ph[0, k], ph[1, k], ph[2, k], ph[3, k], ph[4, k] = _phis(2.0 * zh)


@numba.njit(cache=True, _nrt=False)
def _to_modal(Wr, Wi, y, z):
    """Modal coordinates z = W y."""
    m = y.shape[0]
    for k in range(z.shape[0]):
        sr = 0.0
        si = 0.0
        for i in range(m):
            sr += Wr[k, i] * y[i]
            si += Wi[k, i] * y[i]
        z[k] = complex(sr, si)


@numba.njit(cache=True, fastmath={"contract", "reassoc"}, _nrt=False)
def _to_phys(z, VrT, ViT, wgt, y):
    """y = sum_k wgt_k Re(V_k z_k) (conjugate pairs counted once with weight 2); V stored transposed."""
    m = VrT.shape[1]
    p = VrT.shape[0]
    for i in range(m):
        y[i] = 0.0
    # four modes per pass over y, each added in turn (the same sums, in the same order, as one mode per pass): y
    # stays in registers for four modes instead of one
    k = 0
    while k + 4 <= p:
        a0 = z[k].real * wgt[k]
        b0 = z[k].imag * wgt[k]
        a1 = z[k + 1].real * wgt[k + 1]
        b1 = z[k + 1].imag * wgt[k + 1]
        a2 = z[k + 2].real * wgt[k + 2]
        b2 = z[k + 2].imag * wgt[k + 2]
        a3 = z[k + 3].real * wgt[k + 3]
        b3 = z[k + 3].imag * wgt[k + 3]
        for i in range(m):
            s = y[i] + (VrT[k, i] * a0 - ViT[k, i] * b0)
            s = s + (VrT[k + 1, i] * a1 - ViT[k + 1, i] * b1)
            s = s + (VrT[k + 2, i] * a2 - ViT[k + 2, i] * b2)
            y[i] = s + (VrT[k + 3, i] * a3 - ViT[k + 3, i] * b3)
        k += 4
    while k < p:
        a = z[k].real * wgt[k]
        b = z[k].imag * wgt[k]
        for i in range(m):
            y[i] += VrT[k, i] * a - ViT[k, i] * b
        k += 1


@numba.njit(cache=True, fastmath={"contract", "reassoc"}, _nrt=False)
def _remainder(t, sg, y, n, Wr, Wi, J, Gh, data, work, acc, r, out, events):
    """Modal remainder N = W[:, n:] (q'' - J y - G_h h(t)) of the splitting y' = A y + G_h h + N.

    A = V diag(lam) W; J (n x 2n) holds its acceleration rows (its velocity rows are [0, I], so the
    remainder has no velocity part). The grip forcing at rest, G_h h(t), is integrated exactly by
    the caller and removed here. ``r`` receives the physical remainder, ``out`` the modal one; n is
    the number of DOFs (y = [q, q'], 2n), passed rather than taken from y: under reassociation the
    compiled summation order depends on what the compiler knows of the loop bounds, and this keeps
    it (and the results, bit for bit) unchanged. ``events`` is that of :func:`etd4`: None (a bilateral contact)
    compiles the closed contact's q'' only.
    """
    if events is None:
        transit_accel_closed(t, sg, y[:n], y[n:], acc, data, work)
    else:
        transit_accel(t, sg, y[:n], y[n:], acc, data, work)
    hv = work.h
    m = y.shape[0]
    for i in range(n):
        s = acc[i]
        for j in range(m):
            s -= J[i, j] * y[j]
        for j in range(N_ROLLERS):
            s -= Gh[i, j] * hv[j]
        r[i] = s
    for k in range(out.shape[0]):
        sr = 0.0
        si = 0.0
        for i in range(n):
            sr += Wr[k, n + i] * r[i]
            si += Wi[k, n + i] * r[i]
        out[k] = complex(sr, si)


@numba.njit(cache=True, _nrt=False)
def _grip_cubic(t_a, t_b, gcoef, garr, hc, tmp):
    """The grip separations on one breakpoint interval as one cubic per roller, expanded at tq1.

    Fills hc[d] with the d-th time derivative of h at tq1 = t_a + (t_b - t_a)/4 (d = 0..3): h, h', h''
    from Eqs. 1-2, h''' from h'' at tq1 and at tq2 = t_a + 3 (t_b - t_a)/4 (never at the ends, where
    rounding may pick the neighbouring phase). ``tmp`` (3, N_ROLLERS) is scratch. Returns tq1.
    """
    tq1 = t_a + 0.25 * (t_b - t_a)
    tq2 = t_a + 0.75 * (t_b - t_a)
    separation(tq1, gcoef, garr, hc[0], hc[1], hc[2])
    separation(tq2, gcoef, garr, tmp[0], tmp[1], tmp[2])
    for i in range(N_ROLLERS):
        hc[3, i] = (tmp[2, i] - hc[2, i]) / (tq2 - tq1)
    return tq1


@numba.njit(cache=True, _nrt=False)
def _grip_taylor(dq, hc, hk):
    """Taylor coefficients hk[d] = h^(d)(t), d = 0..3, of the interval's cubic at t = tq1 + dq."""
    for i in range(N_ROLLERS):
        hk[0, i] = hc[0, i] + dq * (hc[1, i] + dq * (0.5 * hc[2, i] + dq * hc[3, i] / 6.0))
        hk[1, i] = hc[1, i] + dq * (hc[2, i] + 0.5 * dq * hc[3, i])
        hk[2, i] = hc[2, i] + dq * hc[3, i]
        hk[3, i] = hc[3, i]


@numba.njit(cache=True, _nrt=False)
def _grip_forcing(hk, WhR, WhI, h, ph, ph2, ck, Fh, Fh2):
    """Exact modal response to the grip forcing over a step and a half step, from rest.

    With the modal Taylor coefficients c_d = W_h h^(d)(t) (into ``ck``, shape (4, p)) the forcing
    integrates to F(tau) = sum_d tau^(d+1) phi_(d+1)(lam tau) c_d: ``Fh`` = F(h), ``Fh2`` = F(h/2).
    """
    hh = 0.5 * h
    for k in range(ck.shape[1]):
        for d in range(4):
            sr = 0.0
            si = 0.0
            for i in range(N_ROLLERS):
                sr += WhR[k, i] * hk[d, i]
                si += WhI[k, i] * hk[d, i]
            ck[d, k] = complex(sr, si)
        Fh2[k] = hh * (ph2[1, k] * ck[0, k] + hh * (ph2[2, k] * ck[1, k] + hh * (ph2[3, k] * ck[2, k]
                                                                                + hh * ph2[4, k] * ck[3, k])))
        Fh[k] = h * (ph[1, k] * ck[0, k] + h * (ph[2, k] * ck[1, k] + h * (ph[3, k] * ck[2, k]
                                                                          + h * ph[4, k] * ck[3, k])))


@numba.njit(cache=True, _nrt=False)
def _half_step(z, Fh2, ph2, N, h, out):
    """Stages a and b of ETDRK4 (Cox-Matthews): z(h/2) from z with the remainder N held constant."""
    for k in range(z.shape[0]):
        out[k] = ph2[0, k] * z[k] + Fh2[k] + 0.5 * h * ph2[1, k] * N[k]


@numba.njit(cache=True, _nrt=False)
def _stage_c(za, Fh, Fh2, ph2, Nu, Nb, h, out):
    """Stage c of ETDRK4: a half step from stage a with the remainder 2 N(b) - N(t)."""
    for k in range(za.shape[0]):
        out[k] = ph2[0, k] * za[k] + (Fh[k] - ph2[0, k] * Fh2[k]) + 0.5 * h * ph2[1, k] * (2.0 * Nb[k] - Nu[k])


@numba.njit(cache=True, _nrt=False)
def _combine(h, z, ph, Fh, Nu, Na, Nb, Nc, z4, dz):
    """The 4th-order solution z4 and its difference dz to the embedded ETD2 solution (modal)."""
    for k in range(z.shape[0]):
        P1, P2, P3 = ph[1, k], ph[2, k], ph[3, k]
        f1 = P1 - 3.0 * P2 + 4.0 * P3
        f2 = P2 - 2.0 * P3
        f3 = -P2 + 4.0 * P3
        z4[k] = ph[0, k] * z[k] + Fh[k] + h * (f1 * Nu[k] + 2.0 * f2 * (Na[k] + Nb[k]) + f3 * Nc[k])
        z2 = ph[0, k] * z[k] + Fh[k] + h * (P1 * Nu[k] + P2 * (Nc[k] - Nu[k]))
        dz[k] = z4[k] - z2


@numba.njit(cache=True, _nrt=False)
def _step(t, h, sg, n, z, Nu, tq1, hc, hk, WhR, WhI, ph, ph2, ck, Fh, Fh2, VrT, ViT, wgt, Wr, Wi, J, Gh, data, work,
          acc, za, zb, zc, z4, dz, ra, rb, rc, Na, Nb, Nc, yt, ynew, events):
    """One ETDRK4 step of size h from (t, z) with the remainder Nu at t (the phi tables of h in ph, ph2).

    Writes the stages, the 4th-order solution z4 (modal) and ynew (physical), and the error estimate's
    physical difference to the embedded ETD2 solution into ``yt``.
    """
    _grip_taylor(t - tq1, hc, hk)
    _grip_forcing(hk, WhR, WhI, h, ph, ph2, ck, Fh, Fh2)
    _half_step(z, Fh2, ph2, Nu, h, za)
    _to_phys(za, VrT, ViT, wgt, yt)
    _remainder(t + 0.5 * h, sg, yt, n, Wr, Wi, J, Gh, data, work, acc, ra, Na, events)
    _half_step(z, Fh2, ph2, Na, h, zb)
    _to_phys(zb, VrT, ViT, wgt, yt)
    _remainder(t + 0.5 * h, sg, yt, n, Wr, Wi, J, Gh, data, work, acc, rb, Nb, events)
    _stage_c(za, Fh, Fh2, ph2, Nu, Nb, h, zc)
    _to_phys(zc, VrT, ViT, wgt, yt)
    _remainder(t + h, sg, yt, n, Wr, Wi, J, Gh, data, work, acc, rc, Nc, events)
    _combine(h, z, ph, Fh, Nu, Na, Nb, Nc, z4, dz)
    _to_phys(z4, VrT, ViT, wgt, ynew)
    _to_phys(dz, VrT, ViT, wgt, yt)


@numba.njit(cache=True, _nrt=False)
def _contact_switch(g, lifted):
    """min_i sigma_i g_i, sigma_i = +1 for a closed contact and -1 for an open one: < 0 once a contact switches."""
    phi = np.inf
    for i in range(g.shape[0]):
        v = -g[i] if lifted[i] > 0.0 else g[i]
        if v < phi:
            phi = v
    return phi


@numba.njit(cache=True, _nrt=False)
def _dense_coefficients(h, ck, Nu, Na, Nb, Nc, bk):
    """The dense output's modal coefficients of one step of size h, ``bk`` (4, p): b_1 .. b_4 of :func:`_dense_mode`.

    The forcing of mode k over the step is the grip's cubic, sum_d ck[d] s^d / d!, plus the quadratic through the
    remainder's stage values (t; t + h/2 as the mean of stages a and b; t + h), Nu + c1 s/h + c2 (s/h)^2; with
    s^d / d! collected, b_1 = ck0 + Nu, b_2 = ck1 + c1/h, b_3 = ck2 + 2 c2/h^2, b_4 = ck3.
    """
    for k in range(Nu.shape[0]):
        mid = 0.5 * (Na[k] + Nb[k])
        c1 = -3.0 * Nu[k] + 4.0 * mid - Nc[k]
        c2 = 2.0 * Nu[k] - 4.0 * mid + 2.0 * Nc[k]
        bk[0, k] = ck[0, k] + Nu[k]
        bk[1, k] = ck[1, k] + c1 / h
        bk[2, k] = ck[2, k] + 2.0 * c2 / (h * h)
        bk[3, k] = ck[3, k]


@numba.njit(cache=True, inline="always")
def _dense_mode(k, tau, lam_k, ilam_k, e, z, bk):
    """Modal coordinate k at t + tau of the dense output, e = exp(lam_k tau): the exact solution of
    z' = lam_k z + sum_j b_j s^(j-1) / (j-1)!, that is e z_k + sum_j tau^j phi_j(lam_k tau) b_j (j = 1..4).

    tau^j phi_j = (tau^(j-1) phi_(j-1) - tau^(j-1) / (j-1)!) / lam_k from tau phi_1 = (e - 1) / lam_k; near
    lam_k tau = 0 (|lam_k tau| < 0.5), where that recurrence cancels, phi_j comes from :func:`_phis`' series.
    """
    zk = lam_k * tau
    if zk.real * zk.real + zk.imag * zk.imag < 0.25:
        _, p1, p2, p3, p4 = _phis(zk)
        t2 = tau * tau
        P1 = tau * p1
        P2 = t2 * p2
        P3 = t2 * tau * p3
        P4 = t2 * t2 * p4
    else:
        P1 = (e - 1.0) * ilam_k
        P2 = (P1 - tau) * ilam_k
        P3 = (P2 - 0.5 * tau * tau) * ilam_k
        P4 = (P3 - tau * tau * tau / 6.0) * ilam_k
    return e * z[k] + P1 * bk[0, k] + P2 * bk[1, k] + P3 * bk[2, k] + P4 * bk[3, k]


@numba.njit(cache=True, _nrt=False)
def _dense_state(tau, lam, ilam, z, bk, zs, VrT, ViT, wgt, yt):
    """The state at t + tau inside an accepted step by the dense output's interpolant (:func:`_dense_mode`, as
    :func:`_dense_output`, with the exponentials evaluated directly), into ``yt``; ``bk`` from
    :func:`_dense_coefficients`."""
    for k in range(lam.shape[0]):
        e = _phis(lam[k] * tau)[0]
        zs[k] = _dense_mode(k, tau, lam[k], ilam[k], e, z, bk)
    _to_phys(zs, VrT, ViT, wgt, yt)


_INVINT = np.array([0.0] + [1.0 / j for j in range(1, 20)])
_SERIES = 17
"""Taylor coefficients of a slow mode's dense output (:func:`_slow_series`): with |lam h| < 0.5 the first omitted
term is below 0.5^17 / 17! = 2e-20 of the mode's size. (15 would do, 2.3e-17, but the integrator then compiles
to code whose steps differ in rounding from those of 17 -- not with numba's bounds checks on, so not through the
samples --, and 17 keeps the integration of the earlier dense output bit for bit.)"""


@numba.njit(cache=True, _nrt=False)
def _slow_series(h, lam, z, bk, cs, slow):
    """The dense output of the slow modes of one step as polynomials in tau: z_k(tau) = sum_j cs[k, j] tau^j.

    Mode k is slow (``slow[k]``) when |lam_k h| < 0.5. Its interpolant (:func:`_dense_mode`) solves z' = lam_k z +
    sum_j b_j s^(j-1) / (j-1)!, so its Taylor coefficients are c_0 = z_k and j c_j = lam_k c_(j-1) + b_j / (j-1)!
    (b_j = 0 for j > 4); :data:`_SERIES` of them reach the rounding of z_k. The samples of the step then cost a
    polynomial in the real tau instead of the phi functions' complex series at every sample.
    """
    for k in range(lam.shape[0]):
        zh = lam[k] * h
        slow[k] = zh.real * zh.real + zh.imag * zh.imag < 0.25
        if slow[k]:
            c = z[k]
            cs[k, 0] = c
            for j in range(1, _SERIES):
                c = lam[k] * c
                if j <= 4:
                    c = c + bk[j - 1, k] * _INVFACT[j - 1]
                c = c * _INVINT[j]
                cs[k, j] = c


@numba.njit(cache=True)
def _contact_start(t, y, n, data, work, g):
    """Open the contacts whose force g_i is negative in the initial state, close the others; the switch function."""
    contact_force(t, y[:n], data, work, g)
    for i in range(g.shape[0]):
        work.lifted[i] = 1.0 if g[i] < 0.0 else 0.0
    work.ev_n[0] = 0
    return _contact_switch(g, work.lifted)


@numba.njit(cache=True, fastmath={"contract", "reassoc"}, _nrt=False)
def _sample_state(zs, lam, VrT, ViT, wgt, y, a):
    """q, q' (into ``y``) and J y (into ``a``) at a sample from its modal coordinates, in one pass over V's
    position rows.

    A = [[0, I], J] makes each eigenvector's velocity rows lam_k times its position rows, so q = V_q z,
    q' = V_q lam z and J y = (A y)_q' = V_q lam^2 z (conjugate pairs counted once with weight 2, as
    :func:`_to_phys`); they equal the products with the stored rows to the eigenvectors' rounding.
    """
    n = a.shape[0]
    for i in range(n):
        y[i] = 0.0
        y[n + i] = 0.0
        a[i] = 0.0
    p = lam.shape[0]
    k = 0
    while k < p:  # two modes per pass over the outputs (each added in turn, as one per pass)
        z0 = zs[k] * wgt[k]
        z1 = lam[k] * z0
        z2 = lam[k] * z1
        k2 = min(k + 1, p - 1)
        w2 = wgt[k2] if k2 > k else 0.0
        u0 = zs[k2] * w2
        u1 = lam[k2] * u0
        u2 = lam[k2] * u1
        for i in range(n):
            vr = VrT[k, i]
            vi = ViT[k, i]
            wr = VrT[k2, i]
            wi = ViT[k2, i]
            y[i] = (y[i] + (vr * z0.real - vi * z0.imag)) + (wr * u0.real - wi * u0.imag)
            y[n + i] = (y[n + i] + (vr * z1.real - vi * z1.imag)) + (wr * u1.real - wi * u1.imag)
            a[i] = (a[i] + (vr * z2.real - vi * z2.imag)) + (wr * u2.real - wi * u2.imag)
        k += 2


@numba.njit(cache=True, fastmath={"contract", "reassoc"}, _nrt=False)
def _dense_accel(sig, ru, ra, rb, rc, Gh, hv, a):
    """q'' = J y + G_h h + r at a sample (J y already in ``a``), r the step's quadratic interpolant of the
    physical remainder."""
    for i in range(a.shape[0]):
        rm = 0.5 * (ra[i] + rb[i])
        s_ = ru[i] + sig * (-3.0 * ru[i] + 4.0 * rm - rc[i]) + sig * sig * (2.0 * ru[i] - 4.0 * rm + 2.0 * rc[i])
        for j in range(N_ROLLERS):
            s_ += Gh[i, j] * hv[j]
        a[i] += s_


@numba.njit(cache=True, fastmath={"contract", "reassoc"}, _nrt=False)
def _dense_output(t, h, j_out, t_out, y_out, a_out, lam, ilam, VrT, ViT, wgt, Gh, gcoef, garr, z, ck, Nu, Na, Nb,
                  Nc, ru, ra, rb, rc, es, ed, zs, yt, hv1, hv2, hv3, bk, cs, slow, spacing):
    """Write the samples t_out[j_out:] inside the accepted step [t, t + h]; returns the next sample index.

    The modal state at t + tau is the exact solution of z' = lam z + forcing + N(s), N the step's
    quadratic interpolant of the remainder through its stage values (t; t + h/2 as the mean of stages
    a and b; t + h): for the slow modes (|lam h| < 0.5) its Taylor polynomial (:func:`_slow_series`), for the
    others :func:`_dense_mode`, with exp(lam tau) updated from one sample to the next by exp(lam d). ``ed`` holds
    exp(lam d) of the spacing ``spacing[0]`` (-1: none yet; the caller resets it with the operator), recomputed
    when the spacing changes by more than the rounding of the sample times. The accelerations come from the
    same interpolant (:func:`_sample_state`, :func:`_dense_accel`).
    ``hv1``, ``hv2``, ``hv3`` (8,) are scratch for the grip separations, ``bk`` (4, p) for
    :func:`_dense_coefficients`, ``cs`` (p, :data:`_SERIES`) and ``slow`` (p,) for :func:`_slow_series`.
    """
    n_out = t_out.shape[0]
    p = lam.shape[0]
    n = a_out.shape[1]
    first = True
    if j_out < n_out and t_out[j_out] <= t + h:
        _dense_coefficients(h, ck, Nu, Na, Nb, Nc, bk)
        _slow_series(h, lam, z, bk, cs, slow)
    tau_prev = 0.0
    while j_out < n_out and t_out[j_out] <= t + h:
        tau = t_out[j_out] - t
        if first:
            for k in range(p):
                if not slow[k]:
                    es[k] = np.exp(lam[k] * tau)
        else:
            d = tau - tau_prev
            # a new exp(lam d) only when the spacing changes by more than the sample times' own rounding (a few
            # ulps of t: the linspace of the samples has spacings that differ in their last bits)
            if abs(d - spacing[0]) > 1e-13 * (1.0 + abs(t_out[j_out])):
                for k in range(p):
                    ed[k] = np.exp(lam[k] * d)
                spacing[0] = d
            for k in range(p):
                if not slow[k]:
                    es[k] = es[k] * ed[k]
        first = False
        tau_prev = tau
        sig = tau / h
        for k in range(p):
            if slow[k]:
                cr = cs[k, _SERIES - 1].real
                ci = cs[k, _SERIES - 1].imag
                for j in range(_SERIES - 2, -1, -1):  # real tau: two real products per term
                    cr = cr * tau + cs[k, j].real
                    ci = ci * tau + cs[k, j].imag
                zs[k] = complex(cr, ci)
            else:
                zs[k] = _dense_mode(k, tau, lam[k], ilam[k], es[k], z, bk)
        a = a_out[j_out]
        _sample_state(zs, lam, VrT, ViT, wgt, yt, a)
        for i in range(2 * n):
            y_out[j_out, i] = yt[i]
        separation(t_out[j_out], gcoef, garr, hv1, hv2, hv3)
        _dense_accel(sig, ru, ra, rb, rc, Gh, hv1, a)
        j_out += 1
    return j_out


@numba.njit(cache=True)
def etd4(y0, t_start, t_end, intervals, control, t_out, y_out, a_out, data, work, ops, events):
    """Exponential Runge-Kutta (Cox-Matthews ETDRK4) on y' = A_k y + N(t, y) (contract in the module docstring).

    A_k = V diag(lam) W is a fixed linear operator per interval (``intervals.opi[k]`` indexes the
    operators ``ops``, a ``ModalArrays``, for breakpoint interval k; typically a few per cable element).
    Any matrix gives a consistent scheme; the closer to the Jacobian, the larger the steps. The
    linear part, including the stiff beam and cable modes, is propagated exactly; only the
    remainder N is approximated. Error estimate: the ETD2 solution built from the same stages, so
    the local error of the embedded 2nd-order solution is controlled (exponent 1/3) and the
    4th-order solution is kept (local extrapolation). The grip forcing at rest G_h h(t) is a cubic
    polynomial in t on each interval between breakpoints; it is removed from the remainder and
    integrated exactly (phi_1 .. phi_4), so it costs no accuracy. Dense output integrates the
    step's quadratic interpolant of N exactly; the accelerations at the samples, ``a_out``
    (n_out, n), are J y + G_h h + r with r the same interpolant of the physical remainder (no
    extra evaluation).

    ``events`` is None for a bilateral contact and ``work`` for a unilateral one (``data.unilateral``; its contact
    state and events are kept there): numba compiles the event location only into the second, so a bilateral
    transit does not pay its compilation.

    The arrays are read out of the named tuples once (per call, or per interval for the operator),
    not at every use: each read of a named tuple's field is a reference count taken and released,
    which numba cannot elide in a function of this size.
    """
    if (events is not None) != data.unilateral:
        raise ValueError("etd4: events must be the work of a unilateral contact and None for a bilateral one")
    m = y0.shape[0]
    n = m // 2
    rtol, atol, h_max, max_steps, ymax = control.rtol, control.atol, control.h_max, control.max_steps, control.ymax
    breakpoints, seg, opi = intervals.breakpoints, intervals.seg, intervals.opi
    lam_all, VrT_all, ViT_all, Wr_all, Wi_all = ops.lam, ops.VrT, ops.ViT, ops.Wr, ops.Wi
    J_all, wgt_all, Gh, WhR_all, WhI_all = ops.J, ops.wgt, ops.Gh, ops.WhR, ops.WhI
    gcoef, garr = data.grip_coefficients, data.arrival
    y = y0.copy()
    ynew = np.empty(m)
    yt = np.empty(m)
    acc = np.empty(n)
    nfev = 0
    nacc = 0
    nrej = 0
    n_out = t_out.shape[0]
    j_out = _initial_samples(y, t_start, t_out, y_out)
    t = t_start
    h = control.h_init
    err_old = 1e-4
    status = 0
    nb = breakpoints.shape[0]
    p = lam_all.shape[1]
    z = np.empty(p, dtype=np.complex128)
    za = np.empty(p, dtype=np.complex128)
    zb = np.empty(p, dtype=np.complex128)
    zc = np.empty(p, dtype=np.complex128)
    z4 = np.empty(p, dtype=np.complex128)
    dz = np.empty(p, dtype=np.complex128)
    zs = np.empty(p, dtype=np.complex128)
    es = np.empty(p, dtype=np.complex128)
    ed = np.empty(p, dtype=np.complex128)
    Fh = np.empty(p, dtype=np.complex128)
    Fh2 = np.empty(p, dtype=np.complex128)
    # modal remainder at t and at the stages a, b, c; the physical remainder there
    Nu = np.empty(p, dtype=np.complex128)
    Na = np.empty(p, dtype=np.complex128)
    Nb = np.empty(p, dtype=np.complex128)
    Nc = np.empty(p, dtype=np.complex128)
    ru = np.empty(n)
    ra = np.empty(n)
    rb = np.empty(n)
    rc = np.empty(n)
    ph = np.empty((5, p), dtype=np.complex128)  # phi_0..4(lam h)
    ph2 = np.empty((5, p), dtype=np.complex128)  # phi_0..4(lam h / 2)
    ck = np.empty((4, p), dtype=np.complex128)
    bk = np.empty((4, p), dtype=np.complex128)  # the dense output's coefficients of a step
    cs = np.empty((p, _SERIES), dtype=np.complex128)  # its slow modes' Taylor coefficients
    slow = np.zeros(p, dtype=np.bool_)
    spacing = np.full(1, -1.0)  # the sample spacing of exp(lam d) in ed
    hc = np.empty((4, N_ROLLERS))
    hk = np.empty((4, N_ROLLERS))
    hv1 = np.empty(N_ROLLERS)
    hv2 = np.empty(N_ROLLERS)
    hv3 = np.empty(N_ROLLERS)
    h_phi = -1.0
    lifted, ev_t, ev_r = work.lifted, work.ev_t, work.ev_r
    g_new = np.empty(N_ROLLERS)
    g_chk = np.empty(N_ROLLERS)
    y_chk = np.empty(m)
    phi_old = 0.0
    tol_g = 0.0
    if events is not None:
        phi_old = _contact_start(t_start, y, n, data, work, g_new)
        for i in range(N_ROLLERS):
            tol_g = max(tol_g, 1e-10 * abs(data.static_load[i]))
    if n_out > 0 and j_out > 0:
        if events is None:
            transit_accel_closed(t_start, seg[0], y[:n], y[n:], acc, data, work)
        else:
            transit_accel(t_start, seg[0], y[:n], y[n:], acc, data, work)
        for i in range(n):
            a_out[0, i] = acc[i]
    for kb in range(nb - 1):
        t_a = breakpoints[kb]
        t_b = breakpoints[kb + 1]
        if t_b <= t_start or t_a >= t_end:
            continue
        t_b = min(t_b, t_end)
        if t < t_a:
            t = t_a
        sg = seg[kb]
        ko = opi[kb]
        lam = lam_all[ko]
        VrT = VrT_all[ko]
        ViT = ViT_all[ko]
        Wr = Wr_all[ko]
        Wi = Wi_all[ko]
        J = J_all[ko]
        wgt = wgt_all[ko]
        ilam = 1.0 / lam
        WhR = WhR_all[ko]
        WhI = WhI_all[ko]
        tq1 = _grip_cubic(t_a, t_b, gcoef, garr, hc, hk)
        h_phi = -1.0
        spacing[0] = -1.0  # ed belongs to the previous operator
        _to_modal(Wr, Wi, y, z)
        _remainder(t, sg, y, n, Wr, Wi, J, Gh, data, work, acc, ru, Nu, events)
        nfev += 1
        last = False
        while not last:
            if nacc + nrej >= max_steps:
                status = 1
                break
            h, last = _clip_step(t, h, t_b, h_max)
            if h < 1e-12 * (1.0 + abs(t)):
                status = 2
                break
            if h != h_phi:
                _phi_tables(lam, h, ph, ph2)
                h_phi = h
            # the stages of _step, written out: calling _step here cost 6 % of a transit, and still 3.5-5 % with the
            # kernels compiled without reference counting (measured, same bits)
            _grip_taylor(t - tq1, hc, hk)
            _grip_forcing(hk, WhR, WhI, h, ph, ph2, ck, Fh, Fh2)
            _half_step(z, Fh2, ph2, Nu, h, za)
            _to_phys(za, VrT, ViT, wgt, yt)
            _remainder(t + 0.5 * h, sg, yt, n, Wr, Wi, J, Gh, data, work, acc, ra, Na, events)
            _half_step(z, Fh2, ph2, Na, h, zb)
            _to_phys(zb, VrT, ViT, wgt, yt)
            _remainder(t + 0.5 * h, sg, yt, n, Wr, Wi, J, Gh, data, work, acc, rb, Nb, events)
            _stage_c(za, Fh, Fh2, ph2, Nu, Nb, h, zc)
            _to_phys(zc, VrT, ViT, wgt, yt)
            _remainder(t + h, sg, yt, n, Wr, Wi, J, Gh, data, work, acc, rc, Nc, events)
            nfev += 3
            _combine(h, z, ph, Fh, Nu, Na, Nb, Nc, z4, dz)
            _to_phys(z4, VrT, ViT, wgt, ynew)
            _to_phys(dz, VrT, ViT, wgt, yt)
            err, finite = _error_norm(yt, y, ynew, rtol, atol, ymax)
            if not finite or not (err == err):
                if h < 1e-9 * (1.0 + abs(t)):
                    status = 3
                    break
                h *= 0.1
                last = False
                nrej += 1
                continue
            h_ctrl = h  # the step the controller chose: an event that shortens this one does not shrink the next
            if events is not None and err <= 1.0:
                contact_force(t + h, ynew[:n], data, work, g_new)
                phi_new = _contact_switch(g_new, lifted)
                # a switch inside the step (and possibly its return): look at the step's quarters and at every
                # output sample inside it (the forces a user reads) by the dense output; the earliest switch seen
                # there is confirmed by the step to it, which then replaces this one
                n_in = 0
                while j_out + n_in < n_out and t_out[j_out + n_in] < t + h:
                    n_in += 1
                tau_sw = -1.0
                _dense_coefficients(h, ck, Nu, Na, Nb, Nc, bk)
                for q in range(3 + n_in):
                    tau = 0.25 * (q + 1) * h if q < 3 else t_out[j_out + q - 3] - t
                    if not (tau > 0.0) or (tau_sw > 0.0 and tau >= tau_sw):
                        continue
                    _dense_state(tau, lam, ilam, z, bk, zs, VrT, ViT, wgt, y_chk)
                    contact_force(t + tau, y_chk[:n], data, work, g_chk)
                    if _contact_switch(g_chk, lifted) < 0.0:
                        tau_sw = tau
                if tau_sw > 0.0:
                    # the step to there: a confirmed switch brackets the event in [t, t + tau_sw]; otherwise the
                    # dense output and the step disagree there and the shorter step is taken without a switch
                    _phi_tables(lam, tau_sw, ph, ph2)
                    _step(t, tau_sw, sg, n, z, Nu, tq1, hc, hk, WhR, WhI, ph, ph2, ck, Fh, Fh2, VrT, ViT, wgt,
                          Wr, Wi, J, Gh, data, work, acc, za, zb, zc, z4, dz, ra, rb, rc, Na, Nb, Nc, yt, ynew, events)
                    nfev += 3
                    contact_force(t + tau_sw, ynew[:n], data, work, g_new)
                    phi_new = _contact_switch(g_new, lifted)
                    h_phi = tau_sw
                    h = tau_sw
                    last = False
                    err, finite = _error_norm(yt, y, ynew, rtol, atol, ymax)
                if phi_new < 0.0:
                    # a contact switches inside the step: shorten it to land just past the first switch
                    # (Illinois false position on the switch function of the step size; each trial is the step)
                    ha, fa, hb_, fb = 0.0, phi_old, h, phi_new
                    fa_w, fb_w = fa, fb
                    side = 0
                    h_try = h
                    for _it in range(64):
                        if fb > -tol_g or hb_ - ha <= 1e-13 * (1.0 + abs(t)):
                            break
                        h_try = hb_ - fb_w * (hb_ - ha) / (fb_w - fa_w)
                        if not (ha < h_try < hb_):
                            h_try = 0.5 * (ha + hb_)
                        _phi_tables(lam, h_try, ph, ph2)
                        _step(t, h_try, sg, n, z, Nu, tq1, hc, hk, WhR, WhI, ph, ph2, ck, Fh, Fh2, VrT, ViT, wgt, Wr,
                              Wi, J, Gh, data, work, acc, za, zb, zc, z4, dz, ra, rb, rc, Na, Nb, Nc, yt, ynew, events)
                        nfev += 3
                        contact_force(t + h_try, ynew[:n], data, work, g_new)
                        f_try = _contact_switch(g_new, lifted)
                        if f_try < 0.0:
                            hb_, fb, fb_w = h_try, f_try, f_try
                            if side == -1:
                                fa_w *= 0.5
                            side = -1
                        else:
                            ha, fa, fa_w = h_try, f_try, f_try
                            if side == 1:
                                fb_w *= 0.5
                            side = 1
                    if h_try != hb_:  # the stages of the step to hb_
                        _phi_tables(lam, hb_, ph, ph2)
                        _step(t, hb_, sg, n, z, Nu, tq1, hc, hk, WhR, WhI, ph, ph2, ck, Fh, Fh2, VrT, ViT, wgt, Wr,
                              Wi, J, Gh, data, work, acc, za, zb, zc, z4, dz, ra, rb, rc, Na, Nb, Nc, yt, ynew, events)
                        nfev += 3
                        contact_force(t + hb_, ynew[:n], data, work, g_new)
                    h_phi = hb_
                    if hb_ < h:
                        last = False
                    h = hb_
                    err, finite = _error_norm(yt, y, ynew, rtol, atol, ymax)
            if err <= 1.0:
                j_out = _dense_output(t, h, j_out, t_out, y_out, a_out, lam, ilam, VrT, ViT, wgt, Gh, gcoef, garr,
                                      z, ck, Nu, Na, Nb, Nc, ru, ra, rb, rc, es, ed, zs, yt, hv1, hv2, hv3, bk, cs,
                                      slow, spacing)
                fac = _grow(err, err_old)
                err_old = max(err, 1e-4)
                t = t + h
                for i in range(m):
                    y[i] = ynew[i]
                for k in range(p):
                    z[k] = z4[k]
                nacc += 1
                if events is not None:  # switch the contacts whose force changed sign at the step's end (the event)
                    for i in range(N_ROLLERS):
                        v = -g_new[i] if lifted[i] > 0.0 else g_new[i]
                        if v < 0.0:
                            ne = work.ev_n[0]
                            if ne >= ev_t.shape[0]:
                                status = 6
                                break
                            ev_t[ne] = t
                            ev_r[ne] = -(i + 1) if lifted[i] > 0.0 else i + 1
                            work.ev_n[0] = ne + 1
                            lifted[i] = 0.0 if lifted[i] > 0.0 else 1.0
                    if status != 0:
                        break
                    phi_old = _contact_switch(g_new, lifted)
                    h = max(h, h_ctrl)
                if not last:
                    _remainder(t, sg, y, n, Wr, Wi, J, Gh, data, work, acc, ru, Nu, events)
                    nfev += 1
                h = h * fac
            else:
                h = h * _shrink(err)
                last = False
                nrej += 1
        if status != 0:
            break
        if t >= t_end - 1e-12 * (1.0 + abs(t_end)):
            break
    _nan_tail(a_out, j_out)
    _nan_tail(y_out, j_out)
    return status, t, nfev, nacc, nrej


@numba.njit(cache=True)
def sample_forces(y_out, data, out):
    """Element force outputs (absorber spring and damper forces) at the samples, shape (n_samples, n_forces)."""
    p_battery, A_idx, A_coef, A_cnt = data.p_battery, data.A_idx, data.A_coef, data.A_cnt
    m = y_out.shape[1]
    n = m // 2
    nu = A_idx.shape[0]
    u = np.empty(nu)
    ud = np.empty(nu)
    z = np.zeros(N_ROLLERS)
    buf = np.empty(out.shape[1])
    for j in range(y_out.shape[0]):
        for k in range(nu):
            s = 0.0
            sd = 0.0
            for mm in range(A_cnt[k]):
                s += A_coef[k, mm] * y_out[j, A_idx[k, mm]]
                sd += A_coef[k, mm] * y_out[j, n + A_idx[k, mm]]
            u[k] = s
            ud[k] = sd
        battery_forces(u, ud, z, z, z, p_battery, buf)
        for i in range(buf.shape[0]):  # an element loop: a row assignment compiles numba's broadcasting messages
            out[j, i] = buf[i]


@numba.njit(cache=True, fastmath={"contract", "reassoc"}, _nrt=False)
def _member_metrics(t_out, y_out, a_out, data, idx15, gamma_mask, mean, mx, contact, margin, buf, hs, us, prev, integ):
    """Mean(|a|), Max(|a|) of the output points, Gamma, and each roller's smallest contact margin.

    Scratch: ``buf`` (n_points, 3, 2), ``hs`` (3, n_rollers), ``us`` (3, n_u), ``prev`` and ``integ`` (15,).
    """
    m = y_out.shape[1]
    n = m // 2
    npo = idx15.shape[0]
    point, node_dof, y0, static, sgn, K = contact
    nr = point.shape[0]
    h = hs[0]
    for i in range(nr):
        margin[i] = np.inf
    for k in range(npo):
        mx[k] = 0.0
        prev[k] = 0.0
        integ[k] = 0.0
    for j in range(t_out.shape[0]):
        transit_points_into(t_out[j], y_out[j, :n], y_out[j, n:], a_out[j], buf, data, hs, us)
        if nr:  # h of transit_points_into, at t_out[j]
            for i in range(nr):
                e = buf[point[i], 0, 1] - y0[i] - y_out[j, node_dof[i]] - sgn * h[i]
                r = (static[i] - sgn * K * e) / static[i]
                if r < margin[i] or not (r == r):
                    margin[i] = r
        for k in range(npo):
            ax = buf[idx15[k], 2, 0]
            ay = buf[idx15[k], 2, 1]
            am = math.sqrt(ax * ax + ay * ay)
            if am > mx[k] or not (am == am):
                mx[k] = am
            if j > 0:
                integ[k] += 0.5 * (am + prev[k]) * (t_out[j] - t_out[j - 1])
            prev[k] = am
    T = t_out[-1] - t_out[0]
    g = 0.0
    for k in range(npo):
        mean[k] = integ[k] / T
        if gamma_mask[k]:
            g += integ[k]
    return g


@numba.njit(cache=True, nogil=True)
def etd4_member(pb, t_end, intervals, control, t_out, data, ops, n_points, idx15, gamma_mask, mean, mx, contact,
                margin, events):
    """One member of a batch: the transit with battery parameters ``pb`` (``data`` with ``pb`` in
    place of its ``p_battery``) from rest, reduced to Gamma and Mean/Max(|a|) of the 15 points, and to the
    smallest contact margin min F_i / F_i,static of each roller (``contact``: a ``ContactData``; ``margin``
    of shape (n_rollers,) is written, NaN after a failure). ``events``: None for a bilateral contact, True for
    a unilateral one (``data.unilateral``; see :func:`etd4`).

    Compiled without the GIL, so a thread pool runs members in parallel. Returns
    (gamma, status, nfev, t_reached); a failed member gets Gamma = NaN and its status.
    """
    m = control.atol.shape[0]
    n = m // 2
    di = TransitData(pb, *data[1:])  # p_battery is the first field
    work = make_work(n, data.A_idx.shape[0], data.bset.shape[0])
    y_out = np.empty((t_out.shape[0], m))
    a_out = np.empty((t_out.shape[0], n))
    y0 = np.zeros(m)
    if events is None:
        st, t, nf, na, nr = etd4(y0, 0.0, t_end, intervals, control, t_out, y_out, a_out, di, work, ops, None)
    else:
        st, t, nf, na, nr = etd4(y0, 0.0, t_end, intervals, control, t_out, y_out, a_out, di, work, ops, work)
    if st == 0:
        npo = idx15.shape[0]
        g = _member_metrics(t_out, y_out, a_out, di, idx15, gamma_mask, mean, mx, contact, margin,
                            np.empty((n_points, 3, 2)), np.empty((3, N_ROLLERS)), np.empty((3, data.A_idx.shape[0])),
                            np.empty(npo), np.empty(npo))
    else:
        g = np.nan
        for k in range(idx15.shape[0]):
            mean[k] = np.nan
            mx[k] = np.nan
        for k in range(margin.shape[0]):
            margin[k] = np.nan
    return g, st, nf, t
