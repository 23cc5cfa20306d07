"""Template of the compiled transit integrators: exponential ETDRK4 (default) and Bogacki-Shampine 3(2).

Not imported directly: :mod:`rollerbattery.transit.integrator` writes this text, after an
import of the kernels of the generated model module, into a module file keyed by the model's
hash, so numba caches the compiled integrator on disk and a change of the model can never run
a stale integrator.

Contract of the integrators ``etd4`` and ``bs3`` (all times nondimensional):

* integrates y' = (q', q''(t, q, q')) from y0 at ``t_start`` to ``t_end``, never stepping across
  a breakpoint: every step ends at or before the next one, each interval between breakpoints is
  integrated with the cable element ``seg[k]`` of that interval, and the FSAL stage is
  re-evaluated after each breakpoint (the inputs lose smoothness there);
* error control: the local error estimate e of each step is accepted when
  sqrt(mean((e_i / (atol_i + rtol max(|y_i|, |y_new,i|)))^2)) <= 1, with a PI step-size
  controller (beta = 0.04);
* output: y at the sample times ``t_out`` (sorted, inside the window) by the method's dense output;
* returns (status, t_reached, nfev, n_accepted, n_rejected); status 0 success, 1 too many steps,
  2 step-size collapse (h < 1e-12 (1 + |t|)), 3 non-finite or diverged state
  (any |y_i| > ``ymax``). On failure the outputs past ``t_reached`` are NaN.
"""
# ruff: noqa: F821  (transit_accel is imported from the generated model module above)
import math

import numba
import numpy as np

from rollerbattery.model.grip import separation

@numba.njit(cache=True)
def _f(t, seg, y, k, n, data, work):
    for i in range(n):
        k[i] = y[n + i]
    transit_accel(t, seg, y[:n], y[n:], k[n:], data, work)


@numba.njit(cache=True)
def _initial_samples(y, t_start, t_out, y_out):
    """Fill the samples at or before ``t_start`` with the initial state; the index of the next one."""
    j = 0
    while j < t_out.shape[0] and t_out[j] <= t_start:
        y_out[j, :] = y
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


@numba.njit(cache=True)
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
        y_out[j, :] = np.nan


@numba.njit(cache=True)
def sample_points(t_out, y_out, a_out, data, n_points, pts_out):
    """Point kinematics (positions, velocities, accelerations) at the samples from q, q', q''."""
    m = y_out.shape[1]
    n = m // 2
    buf = np.empty((n_points, 3, 2))
    for j in range(t_out.shape[0]):
        if not (y_out[j, 0] == y_out[j, 0]):
            pts_out[j] = np.nan
            continue
        transit_points(t_out[j], y_out[j, :n], y_out[j, n:], a_out[j], buf, data)
        pts_out[j] = buf


@numba.njit(cache=True)
def sample_accelerations(t_out, y_out, seg_out, data, work, qdd_out):
    """q'' at the samples from the model (for integrators without an acceleration dense output)."""
    n = y_out.shape[1] // 2
    for j in range(t_out.shape[0]):
        if not (y_out[j, 0] == y_out[j, 0]):
            qdd_out[j, :] = np.nan
            continue
        transit_accel(t_out[j], seg_out[j], y_out[j, :n], y_out[j, n:], qdd_out[j], data, work)


@numba.njit(cache=True)
def bs3(y0, t_start, t_end, breakpoints, seg, rtol, atol, h_init, h_max, max_steps, ymax, t_out, y_out, data, work):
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
    h = h_init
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


@numba.njit(cache=True, fastmath={"contract", "reassoc"})
def _to_phys(z, VrT, ViT, wgt, y):
    """y = sum_k wgt_k Re(V_k z_k) (conjugate pairs counted once with weight 2); V stored transposed."""
    m = VrT.shape[1]
    p = VrT.shape[0]
    for i in range(m):
        y[i] = 0.0
    for k in range(p):
        a = z[k].real * wgt[k]
        b = z[k].imag * wgt[k]
        for i in range(m):
            y[i] += VrT[k, i] * a - ViT[k, i] * b


@numba.njit(cache=True, fastmath={"contract", "reassoc"})
def _remainder(t, sg, y, z, lam, Wr, Wi, J, out, n, data, work, acc, r, Gh):
    """Modal remainder N = W[:, n:] (q'' - J y) of the ETD splitting y' = A y + N (A = V diag(lam) W).

    J (n x 2n) holds the acceleration rows of A; its velocity rows are [0, I], so the
    remainder has no velocity part. The grip forcing at rest, G_h h(t), is integrated exactly by
    the caller and removed here.
    """
    transit_accel(t, sg, y[:n], y[n:], acc, data, work)
    hv = work[0]
    m = y.shape[0]
    for i in range(n):
        s = acc[i]
        for j in range(m):
            s -= J[i, j] * y[j]
        for j in range(8):
            s -= Gh[i, j] * hv[j]
        r[i] = s
    p = lam.shape[0]
    for k in range(p):
        sr = 0.0
        si = 0.0
        for i in range(n):
            sr += Wr[k, n + i] * r[i]
            si += Wi[k, n + i] * r[i]
        out[k] = complex(sr, si)


@numba.njit(cache=True)
def etd4(y0, t_start, t_end, breakpoints, seg, opi, rtol, atol, h_init, h_max, max_steps, ymax, t_out, y_out,
         a_out, data, work, lam_all, VrT_all, ViT_all, Wr_all, Wi_all, J_all, wgt_all, Gh, WhR_all, WhI_all):
    """Exponential Runge-Kutta (Cox-Matthews ETDRK4) on y' = A_e y + N(t, y) (contract in the module docstring).

    A_k = V diag(lam) W is a fixed linear operator per interval (``opi[k]`` indexes the operator
    arrays for breakpoint interval k; typically a few per cable element). Any matrix gives a
    consistent scheme; the closer to the Jacobian, the larger the steps). The linear part,
    including the stiff beam and cable modes, is propagated exactly; only the remainder N is
    approximated. Error estimate: the ETD2 solution built from the same stages, so the local
    error of the embedded 2nd-order solution is controlled (exponent 1/3) and the 4th-order
    solution is kept (local extrapolation). The grip forcing at rest G_h h(t) is a cubic
    polynomial in t on each interval between breakpoints; it is removed from the remainder and
    integrated exactly (phi_1 .. phi_4), so it costs no accuracy. Dense output integrates the step's quadratic
    interpolant of N exactly; the accelerations at the samples, ``a_out`` (n_out, n), are
    J y + r with r the same interpolant of the physical remainder (no extra evaluation).
    """
    m = y0.shape[0]
    n = m // 2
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
    h = h_init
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
    Nu = np.empty(p, dtype=np.complex128)
    Na = np.empty(p, dtype=np.complex128)
    Nb = np.empty(p, dtype=np.complex128)
    Nc = np.empty(p, dtype=np.complex128)
    E = np.empty(p, dtype=np.complex128)
    E2 = np.empty(p, dtype=np.complex128)
    P12 = np.empty(p, dtype=np.complex128)
    P1 = np.empty(p, dtype=np.complex128)
    P2 = np.empty(p, dtype=np.complex128)
    P3 = np.empty(p, dtype=np.complex128)
    zs = np.empty(p, dtype=np.complex128)
    es = np.empty(p, dtype=np.complex128)
    ed = np.empty(p, dtype=np.complex128)
    ru = np.empty(n)
    hk = np.empty((4, 8))
    Fh = np.empty(p, dtype=np.complex128)
    Fh2 = np.empty(p, dtype=np.complex128)
    P4 = np.empty(p, dtype=np.complex128)
    P22 = np.empty(p, dtype=np.complex128)
    P32 = np.empty(p, dtype=np.complex128)
    P42 = np.empty(p, dtype=np.complex128)
    ck = np.empty((4, p), dtype=np.complex128)
    gcoef, garr = data[10], data[11]
    hv1 = np.empty(8)
    hv2 = np.empty(8)
    hv3 = np.empty(8)
    ra = np.empty(n)
    rb = np.empty(n)
    rc = np.empty(n)
    h_phi = -1.0
    if n_out > 0 and j_out > 0:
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
        Vr = VrT_all[ko]
        Vi = ViT_all[ko]
        Wr = Wr_all[ko]
        Wi = Wi_all[ko]
        J = J_all[ko]
        wgt = wgt_all[ko]
        ilam = 1.0 / lam
        WhR = WhR_all[ko]
        WhI = WhI_all[ko]
        # h is one cubic per roller on this interval: its third derivative from h'' at two interior
        # points (never at the ends, where rounding may pick the neighbouring phase)
        tq1 = t_a + 0.25 * (t_b - t_a)
        tq2 = t_a + 0.75 * (t_b - t_a)
        separation(tq1, gcoef, garr, hv1, hv2, hv3)
        separation(tq2, gcoef, garr, hk[0], hk[1], hk[2])
        h3 = np.empty(8)
        hq0 = np.empty(8)
        hq1 = np.empty(8)
        hq2 = np.empty(8)
        for i in range(8):
            h3[i] = (hk[2, i] - hv3[i]) / (tq2 - tq1)
            hq0[i] = hv1[i]
            hq1[i] = hv2[i]
            hq2[i] = hv3[i]
        h_phi = -1.0
        # modal coordinates of the current state: z = W y
        for k in range(p):
            sr = 0.0
            si = 0.0
            for i in range(m):
                sr += Wr[k, i] * y[i]
                si += Wi[k, i] * y[i]
            z[k] = complex(sr, si)
        _remainder(t, sg, y, z, lam, Wr, Wi, J, Nu, n, data, work, acc, ru, Gh)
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
                for k in range(p):
                    zh = lam[k] * (0.5 * h)
                    e2, P12[k], P22[k], P32[k], P42[k] = _phis(zh)
                    E2[k] = e2
                    e, P1[k], P2[k], P3[k], P4[k] = _phis(2.0 * zh)
                    E[k] = e
                h_phi = h
            # exact grip forcing: modal Taylor coefficients c_k = W_h h^(k)(t), then
            # F(tau) = sum_k tau^(k+1) phi_(k+1)(lam tau) c_k
            # Taylor coefficients at t of the interval's cubic (expanded from the interior point tq1)
            dq = t - tq1
            for i in range(8):
                hk[0, i] = hq0[i] + dq * (hq1[i] + dq * (0.5 * hq2[i] + dq * h3[i] / 6.0))
                hk[1, i] = hq1[i] + dq * (hq2[i] + 0.5 * dq * h3[i])
                hk[2, i] = hq2[i] + dq * h3[i]
                hk[3, i] = h3[i]
            for k in range(p):
                for d in range(4):
                    sr = 0.0
                    si = 0.0
                    for i in range(8):
                        sr += WhR[k, i] * hk[d, i]
                        si += WhI[k, i] * hk[d, i]
                    ck[d, k] = complex(sr, si)
                hh = 0.5 * h
                Fh2[k] = hh * (P12[k] * ck[0, k] + hh * (P22[k] * ck[1, k] + hh * (P32[k] * ck[2, k] + hh * P42[k] * ck[3, k])))
                Fh[k] = h * (P1[k] * ck[0, k] + h * (P2[k] * ck[1, k] + h * (P3[k] * ck[2, k] + h * P4[k] * ck[3, k])))
            for k in range(p):
                za[k] = E2[k] * z[k] + Fh2[k] + 0.5 * h * P12[k] * Nu[k]
            _to_phys(za, Vr, Vi, wgt, yt)
            _remainder(t + 0.5 * h, sg, yt, za, lam, Wr, Wi, J, Na, n, data, work, acc, ra, Gh)
            for k in range(p):
                zb[k] = E2[k] * z[k] + Fh2[k] + 0.5 * h * P12[k] * Na[k]
            _to_phys(zb, Vr, Vi, wgt, yt)
            _remainder(t + 0.5 * h, sg, yt, zb, lam, Wr, Wi, J, Nb, n, data, work, acc, rb, Gh)
            for k in range(p):
                zc[k] = E2[k] * za[k] + (Fh[k] - E2[k] * Fh2[k]) + 0.5 * h * P12[k] * (2.0 * Nb[k] - Nu[k])
            _to_phys(zc, Vr, Vi, wgt, yt)
            _remainder(t + h, sg, yt, zc, lam, Wr, Wi, J, Nc, n, data, work, acc, rc, Gh)
            nfev += 3
            for k in range(p):
                f1 = P1[k] - 3.0 * P2[k] + 4.0 * P3[k]
                f2 = P2[k] - 2.0 * P3[k]
                f3 = -P2[k] + 4.0 * P3[k]
                z4[k] = E[k] * z[k] + Fh[k] + h * (f1 * Nu[k] + 2.0 * f2 * (Na[k] + Nb[k]) + f3 * Nc[k])
                z2 = E[k] * z[k] + Fh[k] + h * (P1[k] * Nu[k] + P2[k] * (Nc[k] - Nu[k]))
                dz[k] = z4[k] - z2
            _to_phys(z4, Vr, Vi, wgt, ynew)
            _to_phys(dz, Vr, Vi, wgt, yt)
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
                # dense output: exact integral of the quadratic interpolant of N over (t, t + tau]
                tau_prev = -1.0
                d_prev = -1.0
                while j_out < n_out and t_out[j_out] <= t + h:
                    tau = t_out[j_out] - t
                    if tau_prev < 0.0:
                        for k in range(p):
                            es[k] = np.exp(lam[k] * tau)
                    else:
                        d = tau - tau_prev
                        if d != d_prev:
                            for k in range(p):
                                ed[k] = np.exp(lam[k] * d)
                            d_prev = d
                        for k in range(p):
                            es[k] = es[k] * ed[k]
                    tau_prev = tau
                    sig = tau / h
                    for k in range(p):
                        zk = lam[k] * tau
                        e = es[k]
                        if zk.real * zk.real + zk.imag * zk.imag < 0.25:
                            _, p1, p2, p3, p4 = _phis(zk)
                        else:
                            iz = ilam[k] * (1.0 / tau)
                            p1 = (e - 1.0) * iz
                            p2 = (p1 - 1.0) * iz
                            p3 = (p2 - 0.5) * iz
                            p4 = (p3 - 1.0 / 6.0) * iz
                        mid = 0.5 * (Na[k] + Nb[k])
                        c1 = -3.0 * Nu[k] + 4.0 * mid - Nc[k]
                        c2 = 2.0 * Nu[k] - 4.0 * mid + 2.0 * Nc[k]
                        frc = tau * (p1 * ck[0, k] + tau * (p2 * ck[1, k] + tau * (p3 * ck[2, k] + tau * p4 * ck[3, k])))
                        zs[k] = e * z[k] + frc + tau * (p1 * Nu[k] + sig * p2 * c1 + 2.0 * sig * sig * p3 * c2)
                    _to_phys(zs, Vr, Vi, wgt, yt)
                    for i in range(m):
                        y_out[j_out, i] = yt[i]
                    separation(t_out[j_out], gcoef, garr, hv1, hv2, hv3)
                    for i in range(n):
                        rm = 0.5 * (ra[i] + rb[i])
                        s_ = ru[i] + sig * (-3.0 * ru[i] + 4.0 * rm - rc[i]) + sig * sig * (2.0 * ru[i] - 4.0 * rm + 2.0 * rc[i])
                        for j in range(m):
                            s_ += J[i, j] * yt[j]
                        for j in range(8):
                            s_ += Gh[i, j] * hv1[j]
                        a_out[j_out, i] = s_
                    j_out += 1
                fac = _grow(err, err_old)
                err_old = max(err, 1e-4)
                t = t + h
                for i in range(m):
                    y[i] = ynew[i]
                for k in range(p):
                    z[k] = z4[k]
                nacc += 1
                if not last:
                    _remainder(t, sg, y, z, lam, Wr, Wi, J, Nu, n, data, work, acc, ru, Gh)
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
    pb, A_idx, A_coef, A_cnt = data[0], data[1], data[2], data[3]
    m = y_out.shape[1]
    n = m // 2
    nu = A_idx.shape[0]
    u = np.empty(nu)
    ud = np.empty(nu)
    z = np.zeros(8)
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
        battery_forces(u, ud, z, z, z, pb, buf)
        out[j] = buf


@numba.njit(cache=True)
def _member_metrics(t_out, y_out, a_out, data, n_points, idx15, gamma_mask, mean, mx):
    """Mean(|a|), Max(|a|) of the 15 output points and Gamma of one transit."""
    m = y_out.shape[1]
    n = m // 2
    buf = np.empty((n_points, 3, 2))
    npo = idx15.shape[0]
    prev = np.zeros(npo)
    integ = np.zeros(npo)
    for k in range(npo):
        mx[k] = 0.0
    for j in range(t_out.shape[0]):
        transit_points(t_out[j], y_out[j, :n], y_out[j, n:], a_out[j], buf, data)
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
def etd4_member(pb, t_end, breakpoints, seg, opi, rtol, atol, h_max, max_steps, ymax, t_out, data, n_points, idx15,
                gamma_mask, lam_all, VrT_all, ViT_all, Wr_all, Wi_all, J_all, wgt_all, Gh, WhR_all, WhI_all, mean, mx):
    """One member of a batch: the transit with battery parameters ``pb`` (``data`` with ``pb`` in
    place of its first entry) from rest, reduced to Gamma and Mean/Max(|a|) of the 15 points.

    Compiled without the GIL, so a thread pool runs members in parallel. Returns
    (gamma, status, nfev, t_reached); a failed member gets Gamma = NaN and its status.
    """
    m = atol.shape[0]
    n = m // 2
    di = (pb,) + data[1:]
    work = make_work(n, data[1].shape[0], data[16].shape[0])
    y_out = np.empty((t_out.shape[0], m))
    a_out = np.empty((t_out.shape[0], n))
    y0 = np.zeros(m)
    st, t, nf, na, nr = etd4(y0, 0.0, t_end, breakpoints, seg, opi, rtol, atol, 1e-2, h_max, max_steps, ymax,
                             t_out, y_out, a_out, di, work, lam_all, VrT_all, ViT_all, Wr_all, Wi_all, J_all,
                             wgt_all, Gh, WhR_all, WhI_all)
    if st == 0:
        g = _member_metrics(t_out, y_out, a_out, di, n_points, idx15, gamma_mask, mean, mx)
    else:
        g = np.nan
        for k in range(idx15.shape[0]):
            mean[k] = np.nan
            mx[k] = np.nan
    return g, st, nf, t
