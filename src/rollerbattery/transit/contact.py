"""Roller contact forces along a transit: the static load plus the force of the contact spring.

The model is incremental about the static state (docs/model.md, items 6 and 9): its contact spring at roller
P_i stretches by e_i = e2 . (r_Pi - r_Pi,0) - X_Pi - s h_i (s = +1 for a compression battery, -1 for a
support battery; :func:`rollerbattery.model.elements.battery`) and carries K e_i on top of the static state.
The force with which roller and rope press on each other (positive while they press) is therefore

    F_i(t) = F_i,static - s K e_i(t),

with F_i,static the static roller load of :func:`rollerbattery.model.statics.static_loads` (the rope's
tension and deviation over the battery). A positive e_i (compression battery) moves the roller away from
the rope beyond the grip's separation and unloads it. F_i < 0 is a tension the bilateral spring can carry
and a real roller cannot: the rope would lift off (docs/model.md, "Contact forces").

With a unilateral contact (``transit.contact = "unilateral"``, docs/model.md "Unilateral contact") the
roller leaves the rope where F_i would turn negative: the integrator locates each lift-off and touch-down
(:class:`ContactEvents`), the force is zero while the contact is open, and g_i = F_i,static - s K e_i < 0
measures the rope-roller gap, -g_i / K.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["contact_stretch", "contact_forces", "ContactEvents"]


@dataclass(frozen=True)
class ContactEvents:
    """Lift-offs and touch-downs of a unilateral contact, in the order the integrator located them.

    Attributes
    ----------
    time : ndarray, shape (k,)
        Event times (nondimensional).
    roller : ndarray of int, shape (k,)
        Roller index (0-based, P1 = 0).
    lift_off : ndarray of bool, shape (k,)
        True where the roller leaves the rope, False where it comes back.
    """

    time: np.ndarray
    roller: np.ndarray
    lift_off: np.ndarray

    @classmethod
    def from_work(cls, work, equations) -> "ContactEvents":
        """The events an ``etd4`` integration left in its ``TransitWork`` (none for a bilateral contact).

        Parameters
        ----------
        work : TransitWork
            the work arrays of the integration (``ev_t``, ``ev_r``, ``ev_n``)
        equations : TransitEquations
            the equations integrated (whether the contact is unilateral)
        """
        k = int(work.ev_n[0]) if equations.unilateral else 0
        code = np.asarray(work.ev_r[:k], dtype=np.int64)
        return cls(np.array(work.ev_t[:k], dtype=float), np.abs(code) - 1, code > 0)

    @classmethod
    def none(cls) -> "ContactEvents":
        """No events."""
        return cls(np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool))

    def open_at(self, t: np.ndarray, n_rollers: int) -> np.ndarray:
        """Whether each contact is open (roller off the rope) at the sample times, shape (n_samples, n_rollers).

        A sample at an event's time takes the state after it. Every contact is closed at the start (a transit
        from the static equilibrium, where every roller presses).

        Parameters
        ----------
        t : ndarray, shape (n_samples,)
            sample times (nondimensional)
        n_rollers : int
            number of rollers
        """
        t = np.asarray(t, dtype=float)
        out = np.zeros((len(t), n_rollers), dtype=bool)
        for i in range(n_rollers):
            sel = self.roller == i
            te, lo = self.time[sel], self.lift_off[sel]
            if not len(te):
                continue
            k = np.searchsorted(te, t, side="right")  # events at or before each sample
            out[:, i] = np.where(k > 0, lo[np.maximum(k - 1, 0)], False)
        return out

    def summary(self, n_rollers: int, t_end: float) -> list[dict]:
        """Per roller: number of lift-offs and their total duration (an open contact at ``t_end`` counts to it).

        Parameters
        ----------
        n_rollers : int
            number of rollers
        t_end : float
            end of the window (nondimensional time)
        """
        rows = []
        for i in range(n_rollers):
            sel = self.roller == i
            te, lo = self.time[sel], self.lift_off[sel]
            n_lo = int(np.count_nonzero(lo))
            dur, t_off = 0.0, None
            for t, up in zip(te, lo):
                if up:
                    t_off = t
                elif t_off is not None:
                    dur += t - t_off
                    t_off = None
            if t_off is not None:
                dur += t_end - t_off
            rows.append({"lift_offs": n_lo, "lifted_time": float(dur)})
        return rows


def contact_stretch(system, q: np.ndarray, h: np.ndarray, roller_e2: np.ndarray | None = None) -> np.ndarray:
    """Stretch e_i of the contact springs at the samples, shape (n_samples, n_rollers).

    Parameters
    ----------
    system : System
        the model (with or without the vehicle)
    q : ndarray, shape (n_samples, n)
        generalized coordinates
    h : ndarray, shape (n_samples, n_rollers)
        grip separations h_i(t) (Eqs. 1-2)
    roller_e2 : ndarray, shape (n_samples, n_rollers), optional
        e2 coordinates of the sheave centres at the samples, when the caller has them (a transit's point
        kinematics); default: evaluated here by the element's ``battery_points``
    """
    tree = system.tree
    y0 = np.array([tree.nodes[r].y for r in system.rollers])
    node_dof = [system.index(f"X_{k + 1}") for k in system.roller_nodes]
    if roller_e2 is None:
        roller_e2 = _roller_e2(system, q)
    return roller_e2 - y0 - q[:, node_dof] - tree.sign * h


def _roller_e2(system, q: np.ndarray) -> np.ndarray:
    """e2 of the sheave centres at the samples from the generated ``battery_points`` (NaN where q is not finite)."""
    gen = system._gen
    names = gen.BATTERY_POINTS
    k_roll = [names.index(r) for r in system.rollers]
    A = system.A_battery
    zu = np.zeros(A.shape[0])
    zr = np.zeros(len(system.rollers))
    out = np.zeros((len(names), 3, 2))
    y = np.full((q.shape[0], len(system.rollers)), np.nan)
    for j in range(q.shape[0]):
        if np.all(np.isfinite(q[j])):
            gen.battery_points(A @ q[j], zu, zr, zr, zr, system.p_battery, zu, out)
            y[j] = out[k_roll, 0, 1]
    return y


def contact_forces(system, q: np.ndarray, h: np.ndarray, static: np.ndarray | None = None,
                   roller_e2: np.ndarray | None = None) -> np.ndarray:
    """Contact force F_i(t) = F_i,static - s K e_i(t) at every roller (positive: pressing), shape (n_samples, n_rollers).

    Parameters
    ----------
    system : System
        the model
    q : ndarray, shape (n_samples, n)
        generalized coordinates
    h : ndarray, shape (n_samples, n_rollers)
        grip separations
    static : ndarray, shape (n_rollers,), optional
        static roller loads (default :func:`rollerbattery.model.statics.roller_loads` of ``system.params``)
    roller_e2 : ndarray, shape (n_samples, n_rollers), optional
        e2 coordinates of the sheave centres (see :func:`contact_stretch`)
    """
    if static is None:
        from ..model.statics import roller_loads

        static = roller_loads(system.params)
    F0 = np.asarray(static, dtype=float)
    K = system.params.cable.contact_stiffness
    return F0[None, :] - system.tree.sign * K * contact_stretch(system, q, h, roller_e2)
