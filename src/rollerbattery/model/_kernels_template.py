"""Template of the compiled transit kernels, appended verbatim to the generated module.

Not imported directly: :mod:`rollerbattery.model.derive` appends this text to the generated
element module, where ``battery_eval``, ``vehicle_eval``, ``battery_points``, ``battery_energy``
and ``vehicle_energy`` are defined, so that numba can cache the compiled kernels on disk.
All kernels take ``data``, a :class:`rollerbattery.model.contracts.TransitData` built by
:class:`rollerbattery.model.transit_equations.TransitEquations`; the accelerations also take ``work``,
a :class:`~rollerbattery.model.contracts.TransitWork` from :func:`make_work`.

The kernels of the integration's hot path allocate nothing and are compiled with ``_nrt=False``, without
numba's reference counting: an array argument otherwise costs an atomic increment and decrement per call
(and, shared by the threads of a batch, a cache line moved between cores). Such a kernel fails to compile
if it allocates; one that must allocate (:func:`transit_points`) wraps one that does not.
"""
# ruff: noqa: F821  (element functions and N_ROLLERS are globals of the generated module)
import numba
import numpy as np

from rollerbattery.model.contracts import MAX_CONTACT_EVENTS, TransitWork
from rollerbattery.model.grip import separation
from rollerbattery.model.system import gather, gather_into

_K = BATTERY_PARAMS.index("K")  # the contact stiffness in the battery's parameter vector


@numba.njit(cache=True, _nrt=False)
def _vehicle_inputs(t, seg, q, qd, node_x, node_dof, iu, iw, speed, uv, uvd, w, wd):
    """Vehicle element's local coordinates (uv, uvd) and inputs N_a, N_b (w, wd) on cable element seg.

    Returns the global indices (ia, ib) of the element's nodes, -1 for a fixed support.
    """
    xa, xb = node_x[seg], node_x[seg + 1]
    he = xb - xa
    xT = node_x[0] + speed * t
    w[0] = (xb - xT) / he
    w[1] = (xT - xa) / he
    wd[0] = -speed / he
    wd[1] = speed / he
    ia, ib = node_dof[seg], node_dof[seg + 1]
    uv[0] = q[ia] if ia >= 0 else 0.0
    uvd[0] = qd[ia] if ia >= 0 else 0.0
    uv[1] = q[ib] if ib >= 0 else 0.0
    uvd[1] = qd[ib] if ib >= 0 else 0.0
    uv[2] = q[iu]
    uv[3] = q[iw]
    uvd[2] = qd[iu]
    uvd[3] = qd[iw]
    return ia, ib


@numba.njit(cache=True)
def make_work(n, nu, nb):
    """Scratch arrays of :func:`transit_accel` (allocated once per integration), a ``TransitWork``."""
    return TransitWork(np.empty(N_ROLLERS), np.empty(N_ROLLERS), np.empty(N_ROLLERS), np.empty(nu), np.empty(nu), np.empty((nu, nu)),
                       np.empty(nu), np.empty(n), np.empty((nb, nb)), np.empty(nb), np.empty(4), np.empty(4),
                       np.empty(2), np.empty(2), np.empty((4, 4)), np.empty(4), np.zeros(2),
                       np.zeros(N_ROLLERS), np.empty(N_ROLLERS), np.empty((N_ROLLERS, nu)),
                       np.empty(MAX_CONTACT_EVENTS), np.empty(MAX_CONTACT_EVENTS, dtype=np.int64),
                       np.zeros(1, dtype=np.int64))


@numba.njit(cache=True, _nrt=False)
def _open_contacts(qdd, data, work):
    """Unilateral contact: add to q'' what the rollers off the rope change (after :func:`accel_given_h`).

    An open contact's energy is s F0 e - F0^2 / (2 K) in place of 1/2 K e^2 (docs/model.md, "Unilateral
    contact"): the element's f gains df = (s F0 - K e) de/du, the generalized forces -A^T df, and q'' the
    solution of M dq'' = -A^T df with the factors that :func:`accel_given_h` left (:func:`_solve_mass`: the
    battery block's Cholesky factor in ``work.Mb``, the cable block's inverse). Nothing is evaluated while
    every roller presses, so q'' is then the bilateral one bit for bit.
    """
    lifted = work.lifted
    n_open = 0
    for i in range(N_ROLLERS):
        if lifted[i] > 0.0:
            n_open += 1
    if n_open == 0:
        return
    u, e, G, F, x = work.u, work.ce, work.cG, work.F, work.x
    p = data.p_battery
    battery_contact(u, work.ud, work.h, work.hd, work.hdd, p, e, G)
    K = p[_K]
    F0 = data.static_load
    A_idx, A_coef, A_cnt = data.A_idx, data.A_coef, data.A_cnt
    for j in range(F.shape[0]):
        F[j] = 0.0
    for a in range(A_idx.shape[0]):
        df = 0.0
        for i in range(N_ROLLERS):
            if lifted[i] > 0.0:
                df += (BATTERY_SIGN * F0[i] - K * e[i]) * G[i, a]
        if df != 0.0:
            for m in range(A_cnt[a]):
                F[A_idx[a, m]] -= A_coef[a, m] * df
    _solve_mass(F, data.bset, data.cset, work.Mb, data.Minv_c, x, qdd, True)


@numba.njit(cache=True)
def _contact_stretch(t, q, data, work, hd):
    """The contact stretches e_i at time t into ``work.ce`` (and de_i/du into ``work.cG``), h_i' into ``hd``."""
    h = np.empty(N_ROLLERS)
    hdd = np.empty(N_ROLLERS)
    separation(t, data.grip_coefficients, data.arrival, h, hd, hdd)
    u = gather(data.A_idx, data.A_coef, data.A_cnt, q)
    battery_contact(u, u, h, hd, hdd, data.p_battery, work.ce, work.cG)


@numba.njit(cache=True)
def contact_force(t, q, data, work, g):
    """g_i = F_i,static - s K e_i at every roller (the bilateral contact force; < 0: the rope would lift off)."""
    _contact_stretch(t, q, data, work, np.empty(N_ROLLERS))
    K = data.p_battery[_K]
    F0 = data.static_load
    for i in range(N_ROLLERS):
        g[i] = F0[i] - BATTERY_SIGN * K * work.ce[i]


@numba.njit(cache=True)
def contact_energy(t, q, lifted, data, work, out):
    """out = [Delta V, Delta L_t]: what the open contacts (``lifted``) change in the energy and the explicit power.

    Delta V_i = s F0 e - F0^2 / (2 K) - 1/2 K e^2 and Delta L_t,i = -dDelta V_i/dh_i h_i' = g_i h_i'.
    """
    hd = np.empty(N_ROLLERS)
    _contact_stretch(t, q, data, work, hd)
    K = data.p_battery[_K]
    F0 = data.static_load
    dV = 0.0
    dL = 0.0
    for i in range(N_ROLLERS):
        if lifted[i] > 0.0:
            e = work.ce[i]
            dV += BATTERY_SIGN * F0[i] * e - F0[i] * F0[i] / (2.0 * K) - 0.5 * K * e * e
            dL += (F0[i] - BATTERY_SIGN * K * e) * hd[i]
    out[0] = dV
    out[1] = dL


@numba.njit(cache=True, _nrt=False)
def transit_accel(t, seg, q, qd, qdd, data, work):
    """q'' at time t on cable element seg (grip separations from Eqs. 1-2; open contacts of a unilateral one)."""
    transit_accel_closed(t, seg, q, qd, qdd, data, work)
    if data.unilateral:
        _open_contacts(qdd, data, work)


@numba.njit(cache=True, _nrt=False)
def transit_accel_closed(t, seg, q, qd, qdd, data, work):
    """q'' of :func:`transit_accel` with every roller on the rope: a bilateral contact's, and a unilateral one's
    while no roller is off (then :func:`_open_contacts` adds nothing). Compiled without the open contacts' code,
    which a bilateral transit never runs."""
    separation(t, data.grip_coefficients, data.arrival, work.h, work.hd, work.hdd)
    accel_given_h(t, seg, q, qd, qdd, data, work)


@numba.njit(cache=True, _nrt=False)
def accel_given_h(t, seg, q, qd, qdd, data, work):
    """q'' with the grip separations already in ``work.h``, ``work.hd``, ``work.hdd``.

    ``data`` and ``work`` are unpacked once, into variables named and ordered as the contracts' fields
    (tests/unit/test_transit_contracts.py checks them): read field by field, each array would cost a
    reference count taken and released per call, which numba does not elide in this function (4 % of
    a transit).
    """
    (p_battery, A_idx, A_coef, A_cnt, p_vehicle, node_x, node_dof, i_u, i_w, speed, grip_coefficients, arrival,
     K_ptr, K_idx, K_val, D, bset, cset, g2b, Minv_c, Mlin_bb, bl_loc, bl_idx, bl_coef, bl_cnt, Mlin_cc) = data[:26]
    h, hd, hdd, u, ud, Mu, fu, F, Mb, x, uv, uvd, w, wd, Mv, fv, wdd = work[:17]  # not the contact fields
    n = q.shape[0]
    nu = A_idx.shape[0]
    for k in range(nu):
        s = 0.0
        sd = 0.0
        for m in range(A_cnt[k]):
            s += A_coef[k, m] * q[A_idx[k, m]]
            sd += A_coef[k, m] * qd[A_idx[k, m]]
        u[k] = s
        ud[k] = sd
    battery_eval(u, ud, h, hd, hdd, p_battery, Mu, fu)
    for i in range(n):
        s = 0.0
        for k in range(K_ptr[i], K_ptr[i + 1]):
            s += K_val[k] * q[K_idx[k]]
        F[i] = -s - D[i] * qd[i]
    for a in range(nu):
        for m in range(A_cnt[a]):
            F[A_idx[a, m]] -= A_coef[a, m] * fu[a]
    # vehicle on cable element seg
    ia, ib = _vehicle_inputs(t, seg, q, qd, node_x, node_dof, i_u, i_w, speed, uv, uvd, w, wd)
    vehicle_eval(uv, uvd, w, wd, wdd, p_vehicle, Mv, fv)
    if ia >= 0:
        F[ia] -= fv[0]
    if ib >= 0:
        F[ib] -= fv[1]
    F[i_u] -= fv[2]
    F[i_w] -= fv[3]
    # battery block: M_b = (A^T M_u A)[b, b] + M_lin[b, b] (lower triangle), Cholesky
    nb = bset.shape[0]
    for i in range(nb):
        for j in range(i + 1):
            Mb[i, j] = Mlin_bb[i, j]
    nl = bl_loc.shape[0]
    for ka in range(nl):
        a = bl_loc[ka]
        for kb in range(nl):
            b = bl_loc[kb]
            mab = Mu[a, b]
            if mab == 0.0:
                continue
            for ma in range(bl_cnt[ka]):
                ja = bl_idx[ka, ma]
                ca = bl_coef[ka, ma] * mab
                for mb in range(bl_cnt[kb]):
                    jb = bl_idx[kb, mb]
                    if jb <= ja:
                        Mb[ja, jb] += ca * bl_coef[kb, mb]
    _cholesky_factor(Mb)
    _solve_mass(F, bset, cset, Mb, Minv_c, x, qdd, False)


@numba.njit(cache=True)
def transit_points(t, q, qd, qdd, out, data):
    """Positions, velocities, accelerations of the battery's named points at time t, out (n_points, 3, 2)."""
    nu = data.A_idx.shape[0]
    transit_points_into(t, q, qd, qdd, out, data, np.empty((3, N_ROLLERS)), np.empty((3, nu)))


@numba.njit(cache=True, _nrt=False)
def transit_points_into(t, q, qd, qdd, out, data, hs, us):
    """:func:`transit_points` with scratch arrays: ``hs`` (3, n_rollers) for h, h', h'' and ``us`` (3, n_u) for
    u, u', u''.

    ``data`` is unpacked once, as in :func:`accel_given_h` (this kernel runs at every sample).
    """
    (p_battery, A_idx, A_coef, A_cnt, p_vehicle, node_x, node_dof, i_u, i_w, speed, grip_coefficients, arrival,
     K_ptr, K_idx, K_val, D, bset, cset, g2b, Minv_c, Mlin_bb, bl_loc, bl_idx, bl_coef, bl_cnt, Mlin_cc) = data[:26]
    separation(t, grip_coefficients, arrival, hs[0], hs[1], hs[2])
    gather_into(A_idx, A_coef, A_cnt, q, us[0])
    gather_into(A_idx, A_coef, A_cnt, qd, us[1])
    gather_into(A_idx, A_coef, A_cnt, qdd, us[2])
    battery_points(us[0], us[1], hs[0], hs[1], hs[2], p_battery, us[2], out)


@numba.njit(cache=True)
def transit_energy(t, seg, q, qd, out, data):
    """out = [E, L_t, P_nc] of the whole system at time t (see ``TransitEquations.energy``)."""
    A_idx, A_coef, A_cnt = data.A_idx, data.A_coef, data.A_cnt
    K_ptr, K_idx, K_val = data.K_ptr, data.K_idx, data.K_val
    bset, cset, Mlin_bb, Mlin_cc = data.bset, data.cset, data.Mlin_bb, data.Mlin_cc
    h = np.empty(N_ROLLERS)
    hd = np.empty(N_ROLLERS)
    hdd = np.empty(N_ROLLERS)
    separation(t, data.grip_coefficients, data.arrival, h, hd, hdd)
    u = gather(A_idx, A_coef, A_cnt, q)
    ud = gather(A_idx, A_coef, A_cnt, qd)
    Eb, Ltb, Pb, Tb, Vb = battery_energy(u, ud, h, hd, hdd, data.p_battery)
    uv, uvd, w, wd = np.empty(4), np.empty(4), np.empty(2), np.empty(2)
    _vehicle_inputs(t, seg, q, qd, data.node_x, data.node_dof, data.i_u, data.i_w, data.speed, uv, uvd, w, wd)
    Ev, Ltv, Pv, Tv, Vv = vehicle_energy(uv, uvd, w, wd, np.zeros(2), data.p_vehicle)
    # linear continua: 1/2 q' M_lin q' is in neither element; M_lin = blocks used above
    n = q.shape[0]
    Elin = 0.0
    for i in range(n):
        s = 0.0
        for k in range(K_ptr[i], K_ptr[i + 1]):
            s += K_val[k] * q[K_idx[k]]
        Elin += 0.5 * q[i] * s
    nb = bset.shape[0]
    for i in range(nb):
        for j in range(nb):
            Elin += 0.5 * qd[bset[i]] * Mlin_bb[i, j] * qd[bset[j]]
    nc = cset.shape[0]
    for i in range(nc):
        for j in range(nc):
            Elin += 0.5 * qd[cset[i]] * Mlin_cc[i, j] * qd[cset[j]]
    out[0] = Eb + Ev + Elin
    out[1] = Ltb + Ltv
    out[2] = Pb + Pv


@numba.njit(cache=True, _nrt=False)
def _cholesky_factor(A):
    """Overwrite the lower triangle of the symmetric positive definite A with its Cholesky factor L (A = L L^T)."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d


@numba.njit(cache=True, _nrt=False)
def _solve_mass(F, bset, cset, Lb, Minv_c, x, qdd, add):
    """q'' = M^-1 F by blocks (``add``: q'' += M^-1 F): the battery block by its Cholesky factor ``Lb``
    (:func:`_cholesky_factor`), the constant cable block by its inverse ``Minv_c``; ``x`` (nb,) is scratch."""
    for i in range(bset.shape[0]):
        x[i] = F[bset[i]]
    _cholesky_substitute(Lb, x)
    for i in range(bset.shape[0]):
        qdd[bset[i]] = qdd[bset[i]] + x[i] if add else x[i]
    nc = cset.shape[0]
    for i in range(nc):
        s = 0.0
        for j in range(nc):
            s += Minv_c[i, j] * F[cset[j]]
        qdd[cset[i]] = qdd[cset[i]] + s if add else s


@numba.njit(cache=True, _nrt=False)
def _cholesky_substitute(L, b):
    """Solve L L^T x = b in place (x in b), L the lower triangle that :func:`_cholesky_factor` leaves."""
    n = L.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= L[k, i] * b[k]
        b[i] = s / L[i, i]


@numba.njit(cache=True)
def transit_jacobian(t, seg, eps, data, work, J):
    """Central-difference Jacobian of q'' at rest: J (n, 2n) = [d q''/d q, d q''/d q'].

    At rest every roller presses on the rope (positive static loads), so q'' is that of the closed contact
    (:func:`transit_accel_closed`) for a unilateral contact too.
    """
    n = J.shape[0]
    q = np.zeros(n)
    qd = np.zeros(n)
    ap = np.empty(n)
    am = np.empty(n)
    for j in range(n):
        q[j] = eps
        transit_accel_closed(t, seg, q, qd, ap, data, work)
        q[j] = -eps
        transit_accel_closed(t, seg, q, qd, am, data, work)
        q[j] = 0.0
        for i in range(n):
            J[i, j] = (ap[i] - am[i]) / (2.0 * eps)
        qd[j] = eps
        transit_accel_closed(t, seg, q, qd, ap, data, work)
        qd[j] = -eps
        transit_accel_closed(t, seg, q, qd, am, data, work)
        qd[j] = 0.0
        for i in range(n):
            J[i, n + j] = (ap[i] - am[i]) / (2.0 * eps)
