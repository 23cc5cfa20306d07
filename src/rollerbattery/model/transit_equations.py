"""The equations of motion of the transit, M(q) q'' = F(q, q', t), compiled for the integrators.

Nothing here is mechanics: the element functions (mass matrix, forces, energies, point
kinematics) come from :mod:`rollerbattery.model.derive`; this module only gathers the global
DOFs into each element's local coordinates, scatters back, and solves for q''.

The global mass matrix splits into two blocks with no inertial coupling:

* the *battery block* (theta_*, eta_*, delta_*): the balancers, the beam modes (through
  v_C = sum psi_l(1) eta_l) and the absorbers; it depends on the rotations and is factored by
  Cholesky at every evaluation (18 x 18 with all absorbers);
* the *cable block* (X_*, u_cab, w_cab): the string's consistent mass and the cabin's point
  mass; it is constant (the cabin's coordinates are its own displacement, see
  :func:`rollerbattery.model.elements.vehicle`), so its inverse is computed once.

The block split is checked at construction against the element mass matrices evaluated at a
random state (:meth:`TransitEquations.check_blocks`), so a change of the elements that couples
the blocks is refused rather than silently mis-solved.

Time enters through the grip separations h_i(t) (Eqs. 1-2) and through the cable element
e under the grip, x_e <= x_T(t) = x_1 + v_T t < x_{e+1} (with ``cabin.weight_on_cable`` also
through the cabin's weight, a load moving with the grip: :meth:`TransitEquations.moving_load`).
The element index is passed explicitly (``seg``) so that an integrator stepping exactly to node
passages evaluates every stage of a step on the element of that step.
"""

from __future__ import annotations

import numpy as np

from .contracts import TransitData, TransitWork
from .derive import generated
from .elements import VEHICLE_PARAMS
from .grip import GripLaw

__all__ = ["TransitEquations"]


class TransitEquations:
    """Compiled transit equations of one parameter set and speed.

    Parameters
    ----------
    system : rollerbattery.model.system.System
        Built with ``vehicle=True``.
    speed : float, optional
        Vehicle speed v_T (nondimensional); default ``params.transit.speed``.

    Attributes
    ----------
    system : rollerbattery.model.system.System
        The model.
    kernels : module
        The generated module of compiled element functions and transit kernels
        (:func:`rollerbattery.model.derive.generated`): ``transit_accel``, ``transit_jacobian``,
        ``BATTERY_POINTS``, ...
    data : TransitData
        The arrays the compiled kernels take (:class:`rollerbattery.model.contracts.TransitData`).
    grip : GripLaw
        Eqs. 1-2 for this speed.
    breakpoints : ndarray
        Sorted times in [0, duration] where the inputs change smoothness: node passages of the
        grip and the starts/ends of the rise, plateau and fall under each roller.
    segments : ndarray of int, shape (len(breakpoints) - 1,)
        Cable element under the grip on each interval between breakpoints.
    node_times : ndarray, shape (n_nodes,)
        Passage times of the grip at the cable nodes.
    """

    def __init__(self, system, speed: float | None = None) -> None:
        if not system.has_vehicle:
            raise ValueError("TransitEquations needs System(params, vehicle=True)")
        self.system = system
        gen = generated(system.tree)
        self.kernels = gen
        p = system.params
        self.grip = GripLaw.from_params(p, speed)
        self.speed = self.grip.speed
        n = system.n
        nodes = system.nodes
        self.node_times = (nodes - nodes[0]) / self.speed
        node_dof = np.full(len(nodes), -1, dtype=np.int64)
        for i in range(1, len(nodes) - 1):
            node_dof[i] = system.index(f"X_{i + 1}")
        self.node_dof = node_dof

        # block split of the mass matrix
        groups = [_group(d) for d in system.dofs]
        bset = np.array([i for i, g in enumerate(groups) if g == "battery"], dtype=np.int64)
        cset = np.array([i for i, g in enumerate(groups) if g == "cable"], dtype=np.int64)
        g2b = np.full(n, -1, dtype=np.int64)
        g2b[bset] = np.arange(len(bset))
        pv = system.p_vehicle
        Mv = np.zeros((4, 4))
        gen.vehicle_eval(np.zeros(4), np.zeros(4), np.zeros(2), np.zeros(2), np.zeros(2), pv, Mv, np.zeros(4))
        Mlin_cc = system.M_lin[np.ix_(cset, cset)].copy()
        M_c = Mlin_cc.copy()
        iu, iw = system.index("u_cab"), system.index("w_cab")
        for a, ia in ((2, iu), (3, iw)):
            for b, ib in ((2, iu), (3, iw)):
                M_c[np.searchsorted(cset, ia), np.searchsorted(cset, ib)] += Mv[a, b]
        self.Minv_c = np.linalg.inv(M_c)
        self.bset, self.cset, self.g2b = bset, cset, g2b
        self.Mlin_bb = system.M_lin[np.ix_(bset, bset)].copy()
        Kl = system.K_lin
        nz = [np.nonzero(Kl[i])[0] for i in range(n)]
        self.K_ptr = np.concatenate([[0], np.cumsum([len(z) for z in nz])]).astype(np.int64)
        self.K_idx = np.concatenate(nz).astype(np.int64)
        self.K_val = np.concatenate([Kl[i, z] for i, z in enumerate(nz)])
        # battery-block gather restricted to the local coordinates with inertia
        Mu = np.empty((len(gen.BATTERY_COORDS),) * 2)
        rng = np.random.default_rng(1)
        uu = rng.normal(scale=0.05, size=Mu.shape[0])
        z = np.zeros(gen.N_ROLLERS)
        gen.battery_eval(uu, uu, z, z, z, system.p_battery, Mu, np.empty(Mu.shape[0]))
        Mu_full = np.abs(Mu) + np.abs(gen.battery_linear(system.p_battery)[0])
        loc = [a for a in range(Mu.shape[0]) if Mu_full[a].any()]
        width = max(int(system.A_cnt.max()), 1)
        bl_idx = np.zeros((len(loc), width), dtype=np.int64)
        bl_coef = np.zeros((len(loc), width))
        bl_cnt = np.zeros(len(loc), dtype=np.int64)
        for k, a in enumerate(loc):
            for mm in range(system.A_cnt[a]):
                jb = g2b[system.A_idx[a, mm]]
                if jb >= 0:
                    bl_idx[k, bl_cnt[k]] = jb
                    bl_coef[k, bl_cnt[k]] = system.A_coef[a, mm]
                    bl_cnt[k] += 1
        self.data = TransitData(
            p_battery=system.p_battery, A_idx=system.A_idx, A_coef=system.A_coef, A_cnt=system.A_cnt, p_vehicle=pv,
            node_x=nodes.astype(float), node_dof=node_dof, i_u=np.int64(iu), i_w=np.int64(iw),
            speed=float(self.speed), grip_coefficients=self.grip.coefficients(), arrival=self.grip.arrival.copy(),
            K_ptr=self.K_ptr, K_idx=self.K_idx, K_val=self.K_val, D=system.D.copy(), bset=bset, cset=cset, g2b=g2b,
            Minv_c=self.Minv_c, Mlin_bb=self.Mlin_bb, bl_loc=np.array(loc, dtype=np.int64), bl_idx=bl_idx,
            bl_coef=bl_coef, bl_cnt=bl_cnt, Mlin_cc=Mlin_cc, static_load=self._contact_loads(),
            unilateral=self.unilateral)
        self.work_shape = (n, len(gen.BATTERY_COORDS), len(bset))
        g = self.grip
        bp = [0.0, g.duration]
        bp += list(self.node_times)
        for a in g.arrival:
            bp += [a, a + g.tau1, a + g.tau3, a + g.tauf]
        bp = np.unique(np.clip(np.array(bp), 0.0, g.duration))
        # node passages and roller arrivals coincide (the rollers sit on nodes): merge near-equal times
        keep = np.concatenate([[True], np.diff(bp) > 1e-9 * (1.0 + g.duration)])
        bp = bp[keep]
        bp[-1] = g.duration
        self.breakpoints = bp
        self.segments = np.array([self.segment(0.5 * (a + b)) for a, b in zip(bp[:-1], bp[1:])], dtype=np.int64)
        self.check_blocks()

    @property
    def unilateral(self) -> bool:
        """Whether the roller contact is unilateral (``transit.contact``, docs/model.md "Unilateral contact")."""
        return self.system.params.transit.contact == "unilateral"

    def _contact_loads(self) -> np.ndarray:
        """Static roller loads of a unilateral contact (all must press), zeros for the bilateral one."""
        tree = self.system.tree
        if not self.unilateral:
            return np.zeros(len(tree.roller_names))
        from .statics import roller_loads

        F0 = roller_loads(self.system.params)
        bad = [f"{r} ({f:.6g})" for r, f in zip(tree.roller_names, F0) if not f > 0]
        if bad:
            raise ValueError(f"transit.contact = 'unilateral' needs a positive static load on every roller; "
                             f"{', '.join(bad)} do not press the rope: raise the battery's deviation or the "
                             f"cable.tension, or use transit.contact = 'bilateral'")
        return F0

    # -- checks and conveniences (Python level) ------------------------------------------------
    def check_blocks(self, seed: int = 0) -> None:
        """Refuse a model whose mass matrix couples the battery and cable blocks.

        Parameters
        ----------
        seed : int
            seed of the random state at which the element mass matrices are evaluated
        """
        sysm = self.system
        rng = np.random.default_rng(seed)
        u = rng.normal(scale=0.05, size=len(self.kernels.BATTERY_COORDS))
        Mu = np.empty((u.size, u.size))
        z = np.zeros(self.kernels.N_ROLLERS)
        self.kernels.battery_eval(u, u, z, z, z, sysm.p_battery, Mu, np.empty(u.size))
        M = sysm.A_battery.T @ Mu @ sysm.A_battery
        if np.abs(M[np.ix_(self.cset, self.bset)]).max(initial=0.0) > 0 or \
                np.abs(M[np.ix_(self.cset, self.cset)]).max(initial=0.0) > 0:
            raise RuntimeError("battery element has inertia on cable/cabin DOFs: block solve invalid")
        Mv = np.empty((4, 4))
        v = rng.normal(scale=0.05, size=4)
        self.kernels.vehicle_eval(v, v, np.array([0.3, 0.7]), np.array([-0.2, 0.2]), np.zeros(2), sysm.p_vehicle,
                                  Mv, np.empty(4))
        M0 = np.zeros((4, 4))
        self.kernels.vehicle_eval(np.zeros(4), np.zeros(4), np.zeros(2), np.zeros(2), np.zeros(2), sysm.p_vehicle,
                                  M0, np.empty(4))
        if not np.array_equal(Mv, M0) or np.abs(Mv[:2]).max() > 0:
            raise RuntimeError("vehicle mass matrix is not constant on the cabin DOFs: block solve invalid")

    @property
    def point_names(self) -> tuple[str, ...]:
        """Names of the battery's points, in the order of :meth:`points` (``BATTERY_POINTS``)."""
        return tuple(self.kernels.BATTERY_POINTS)

    def segment(self, t):
        """Index e of the cable element under the grip at time t (0-based, clipped to the span).

        Parameters
        ----------
        t : float or ndarray
            time(s) (nondimensional)

        Returns
        -------
        int, or ndarray of int64 for an array ``t``
        """
        e = np.clip(np.searchsorted(self.node_times, t, side="right") - 1, 0, len(self.node_times) - 2)
        return e.astype(np.int64) if np.ndim(e) else int(e)

    def accel(self, t: float, q: np.ndarray, qd: np.ndarray, seg: int | None = None) -> np.ndarray:
        """q'' of the transit at time t, shape (n,).

        Parameters
        ----------
        t : float
            time
        q, qd : ndarray, shape (n,)
            generalized coordinates and velocities
        seg : int, optional
            cable element under the grip (default: from t)
        """
        out = np.empty(self.system.n)
        self.kernels.transit_accel(t, self.segment(t) if seg is None else seg, q, qd, out, self.data, self.work())
        return out

    def work(self) -> TransitWork:
        """Fresh scratch arrays for the compiled kernels (:class:`~rollerbattery.model.contracts.TransitWork`).

        The compiled allocator run as Python (``py_func``: the same arrays), so a process that only calls the kernels
        from Python does not compile it; the batch member kernel, which allocates its own, does.
        """
        return self.kernels.make_work.py_func(*self.work_shape)

    @property
    def weight_on_cable(self) -> bool:
        """True when the cabin's weight loads the cable (``cabin.weight_on_cable``, the element's w_on = 1)."""
        return bool(self.data.p_vehicle[_W_ON] != 0.0)

    def unloaded_data(self):
        """``data`` with the cabin's weight off the cable (w_on = 0): the model that is at rest at q = q' = 0.

        Returns
        -------
        TransitData
            ``data`` itself when the weight is off already.
        """
        if not self.weight_on_cable:
            return self.data
        pv = self.data.p_vehicle.copy()
        pv[_W_ON] = 0.0
        return self.data._replace(p_vehicle=pv)

    def moving_load(self, t: float, seg: int | None = None) -> np.ndarray:
        """Generalized force of the cabin's weight on the cable at time t, shape (n,) (zero with the weight off).

        Evaluated from the compiled vehicle element at rest, as the difference of its forces with the
        weight on and off: m g cos(phi) along -e2, split on the nodes of the element under the grip
        by the shape functions N_a, N_b (:func:`rollerbattery.model.elements.vehicle`); a fixed
        support node takes its share out of the model.

        Parameters
        ----------
        t : float
            time (nondimensional)
        seg : int, optional
            cable element under the grip (default: from t)
        """
        n = self.system.n
        out = np.zeros(n)
        if not self.weight_on_cable:
            return out
        seg = self.segment(t) if seg is None else seg
        z = np.zeros(n)
        uv, uvd, w, wd = np.empty(4), np.empty(4), np.empty(2), np.empty(2)
        d = self.data
        ia, ib = self.kernels._vehicle_inputs(t, seg, z, z, d.node_x, d.node_dof, d.i_u, d.i_w, d.speed, uv, uvd, w,
                                              wd)
        f = np.empty((2, 4))
        for k, pv in enumerate((d.p_vehicle, self.unloaded_data().p_vehicle)):
            self.kernels.vehicle_eval(uv, uvd, w, wd, np.zeros(2), pv, np.empty((4, 4)), f[k])
        load = -(f[0] - f[1])  # M u'' = -f: the force is -f
        for i, k in ((ia, 0), (ib, 1)):
            if i >= 0:
                out[i] = load[k]
        return out

    def grip_influence(self) -> np.ndarray:
        """G_h, shape (n, n_rollers): q'' at rest per unit grip separation h_i (q'' = G_h h exactly at rest).

        At q = q' = 0 the contact springs are the only loaded elements and their force is linear
        in h, so this is exact; the exponential integrator integrates G_h h(t) analytically.

        The unloaded model must be at rest there. The cabin's weight m g and the suspension's preload
        k_b b0 cancel only to rounding, and that residual, divided by a small mass (a light cabin, a
        short cable element), can be a large acceleration; it is accepted when a static displacement
        below 1e-10 of the model's length scale 1 + L_cab + b0 would explain it (row sums of
        |d q''/d q|), which no inconsistent reference state (an error of order b0 or g) meets.

        With the cabin's weight on the cable (:attr:`weight_on_cable`) the model is not at rest at
        q = 0: the weight is a load moving with the grip, a time-dependent input independent of h.
        G_h and the check are then evaluated on :meth:`unloaded_data` (the same model with the weight
        off), and the moving load stays in the integrator's nonlinear remainder.
        """
        n = self.system.n
        t = 0.5 * (self.node_times[0] + self.node_times[1])
        q0 = np.zeros(n)
        nr = self.kernels.N_ROLLERS
        data = self.unloaded_data()
        cols = np.empty((nr + 1, n))  # row 0: no grip load; row 1 + i: unit separation at roller i
        for k in range(nr + 1):
            work = self.work()
            for a in (work.h, work.hd, work.hdd):
                a[:] = 0.0
            if k:
                work.h[k - 1] = 1.0
            self.kernels.accel_given_h(t, 0, q0, q0, cols[k], data, work)
        if not np.isfinite(cols).all():
            raise ValueError("the accelerations at rest are not finite: the parameters are beyond what the model "
                             "can evaluate in floating point")
        if np.abs(cols[0]).max() > 1e-14:
            cab = self.system.params.cabin
            scale = 1.0 + cab.arm_length + cab.mass * cab.gravity / cab.suspension_stiffness
            J = np.zeros((n, 2 * n))
            self.kernels.transit_jacobian(t, 0, 1e-7, data, self.work(), J)
            tol = 1e-14 + 1e-10 * scale * np.abs(J[:, :n]).sum(axis=1)
            if not np.all(np.abs(cols[0]) <= tol):
                raise RuntimeError("the unloaded model is not at rest: reference state inconsistent")
        G = cols[1:].T.copy()
        return G

    def rhs(self):
        """y' = g(t, y) with y = [q, q'] (plain Python callable, for reference integrators)."""
        n = self.system.n
        k = self.kernels.transit_accel
        data = self.data
        work = self.work()

        def g(t: float, y: np.ndarray) -> np.ndarray:
            out = np.empty(2 * n)
            out[:n] = y[n:]
            k(t, self.segment(t), y[:n], y[n:], out[n:], data, work)
            return out

        return g

    def energy(self, t: float, q: np.ndarray, qd: np.ndarray, seg: int | None = None,
               lifted: np.ndarray | None = None) -> np.ndarray:
        """[E, L_t, P_nc] of the whole system at time t (energy, explicit dL/dt, nonconservative power).

        dE/dt = -L_t + P_nc - sum_m d_m q'_m^2 holds along every motion (the test of the transit
        integrator integrates it).

        Parameters
        ----------
        t : float
            time
        q, qd : ndarray, shape (n,)
            generalized coordinates and velocities
        seg : int, optional
            cable element under the grip (default: from t)
        lifted : ndarray of bool, shape (n_rollers,), optional
            open contacts of a unilateral contact: their energy s F0 e - F0^2 / (2 K) replaces 1/2 K e^2
            (docs/model.md, "Unilateral contact")
        """
        out = np.empty(3)
        self.kernels.transit_energy(t, self.segment(t) if seg is None else seg, q, qd, out, self.data)
        if lifted is not None and np.any(lifted):
            d = np.empty(2)
            self.kernels.contact_energy(t, q, np.asarray(lifted, dtype=float), self.data, self.work(), d)
            out[0] += d[0]
            out[1] += d[1]
        return out

    def points(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Positions, velocities, accelerations of the battery's named points, shape (n_points, 3, 2).

        Parameters
        ----------
        t : float
            time
        q, qd, qdd : ndarray, shape (n,)
            generalized coordinates, velocities and accelerations
        """
        out = np.empty((len(self.point_names), 3, 2))
        self.kernels.transit_points(t, q, qd, qdd, out, self.data)
        return out


_W_ON = VEHICLE_PARAMS.index("w_on")


def _group(dof: str) -> str:
    return "cable" if dof.startswith("X_") or dof in ("u_cab", "w_cab") else "battery"
