"""Animation of the vehicle transit for the report: battery, cable, hoisting beam and cabin, side by side (GIF).

Only drawing: the positions come from the recorded transits (:class:`~rollerbattery.transit.result.TransitResult`)
and the model's generated kinematics (:meth:`~rollerbattery.model.transit_equations.TransitEquations.points`).

What is drawn, in the fixed frame (e1_0 horizontal, e2_0 vertical; the battery frame is tilted by phi_R):

* the battery: hinge C, balancers C-B_k, B_k-A_j, A_j-P_i and the sheave centres P_i at the positions of
  the generated kinematics (absolute, battery frame, origin at C); the absorber masses are drawn at their
  own positions (``abs_*`` points), offset above their sites for visibility;
* the cable: node abscissae x_i on the e1 axis with the transverse displacements X_i along e2; it is drawn
  through the sheave centres (the paper gives no sheave radius; the contact acts at the sheave centres,
  docs/model.md item 9);
* the hoisting beam: schematic cantilever above C with v(x) = sum_l psi_l(x) eta_l, its tip linked to C;
* the grip at x_T = x_1 + v_T t on the deformed cable, and the cabin below it (its own displacements
  u_cab, w_cab from its reference position hanging (L_cab + b_0) below the undeformed grip point); the
  hanger is drawn shortened to :data:`HANGER_DRAWN` so that the battery stays large in the picture.

Every displacement from the reference configuration is multiplied by one magnification, stated in the
figure; the absorber strokes (absorber mass relative to its site), which are larger, by a second one,
also stated. The reference configuration is drawn in light grey.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..graphics import LINKS, pyplot

NICE_SCALES = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)
"""Magnifications :func:`choose_scale` picks from."""

BEAM_HEIGHT = 0.55
"""Height of the schematic beam above C (drawing only)."""

ABSORBER_OFFSET = 0.06
"""Offset along e2 at which the absorber masses are drawn above their sites (drawing only)."""

HANGER_DRAWN = 0.35
"""Drawn length of the cabin's hanger (the model's L_cab + b_0 is about 1.2; drawing only)."""


class TransitGeometry:
    """Positions of a recorded transit in the drawing, frame by frame.

    Parameters
    ----------
    result : TransitResult
        The recorded transit (``q`` and ``time``).
    params : Parameters
        The parameters the transit was run with (absorbers included).
    """

    def __init__(self, result, params) -> None:
        from ..model import beam as _beam
        from ..model.system import System
        from ..model.transit_equations import TransitEquations

        self.result = result
        self.params = params
        self.system = System(params, vehicle=True)
        if tuple(self.system.dofs) != tuple(result.dofs):
            raise ValueError("the transit was run with another model (DOFs differ)")
        self.eq = TransitEquations(self.system, result.speed)
        self.names = self.eq.point_names
        z = np.zeros(self.system.n)
        self.ref = self.eq.points(0.0, z, z, z)[:, 0, :]
        phi = params.geometry.phi_R
        self.R = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        self.evert = np.array([math.sin(phi), math.cos(phi)])  # e2_0 in battery components
        self.ehor = np.array([math.cos(phi), -math.sin(phi)])  # e1_0 in battery components
        self.nodes = self.system.nodes
        self.y_cable = float(self.ref[self.names.index("P1"), 1])
        cab = params.cabin
        self.hang = cab.arm_length + cab.mass * cab.gravity / cab.suspension_stiffness
        self.sites = [self.names.index(a) for a in self.system.absorbers]
        self.abs_pts = [self.names.index(f"abs_{a}") for a in self.system.absorbers]
        self.battery_pts = [k for k, n in enumerate(self.names) if not n.startswith("abs_")]
        ix = self.system.index
        self.i_x = [ix(f"X_{i + 1}") for i in range(1, len(self.nodes) - 1)]
        self.i_u, self.i_w = ix("u_cab"), ix("w_cab")
        self.i_eta = [ix(d) for d in self.system.dofs if d.startswith("eta_")]
        self.xb = np.linspace(0.0, 1.0, 30)
        self.psi = np.array([_beam.mode_shape(l + 1, self.xb) for l in range(len(self.i_eta))])
        self.absorbers = tuple(self.system.absorbers)

    def world(self, p: np.ndarray) -> np.ndarray:
        """Battery-frame components (..., 2) to fixed-frame components.

        Parameters
        ----------
        p : ndarray
            Points, last axis (e1, e2).

        Returns
        -------
        ndarray
        """
        return np.asarray(p) @ self.R.T

    def max_displacement(self, every: int = 5) -> tuple[float, float]:
        """Largest displacement of a battery point or cable node, and largest absorber stroke, over the transit.

        Parameters
        ----------
        every : int
            Sample stride.

        Returns
        -------
        (float, float)
            Largest displacement component of the sheaves, hinges and cable nodes; largest stroke component
            of the absorber masses relative to their sites (0 without absorbers).
        """
        z = np.zeros(self.system.n)
        big = stroke = 0.0
        q = self.result.q
        for j in range(0, len(self.result.time), every):
            pos = self.eq.points(self.result.time[j], q[j], z, z)[:, 0, :]
            d = pos - self.ref
            big = max(big, float(np.abs(d[self.battery_pts]).max()), float(np.abs(q[j, self.i_x]).max()))
            if self.sites:
                stroke = max(stroke, float(np.abs(d[self.abs_pts] - d[self.sites]).max()))
        return big, stroke

    def frame(self, j: int, scale: float, stroke_scale: float | None = None) -> dict[str, np.ndarray]:
        """Drawn positions (fixed frame) at sample ``j`` with displacements multiplied by ``scale``.

        Parameters
        ----------
        j : int
            Sample index of the transit.
        scale : float
            Magnification of the displacements.
        stroke_scale : float, optional
            Magnification of the absorber strokes (default ``scale``).

        Returns
        -------
        dict
            ``points`` (n_points, 2) by :attr:`names`, ``cable`` (n_nodes, 2), ``beam`` (n, 2), ``hanger``
            (2, 2: grip, cabin) and ``absorbers`` (n_absorbers, 2).
        """
        r = self.result
        t, q = float(r.time[j]), r.q[j]
        z = np.zeros(self.system.n)
        pos = self.eq.points(t, q, z, z)[:, 0, :]
        d = pos - self.ref
        pts = self.ref + scale * d
        w = np.zeros(len(self.nodes))
        w[1:-1] = q[self.i_x]
        cable = np.column_stack([self.nodes, self.y_cable + scale * w])
        xT = self.nodes[0] + r.speed * t
        wT = float(np.interp(xT, self.nodes, w))
        grip = np.array([xT, self.y_cable + scale * wT])
        cabin = (np.array([xT, self.y_cable]) - HANGER_DRAWN * self.evert
                 + scale * (q[self.i_u] * self.ehor + q[self.i_w] * self.evert))
        ss = scale if stroke_scale is None else stroke_scale
        ab = np.array([pts[s] + ABSORBER_OFFSET * np.array([0.0, 1.0]) + ss * (d[a] - d[s])
                       for s, a in zip(self.sites, self.abs_pts)]).reshape(-1, 2)
        # beam: fixed frame, schematic cantilever from the tower (x = -1) to above C, deflection vertical
        v = self.psi.T @ q[self.i_eta] if self.i_eta else np.zeros_like(self.xb)
        beam = np.column_stack([self.xb - 1.0, BEAM_HEIGHT + scale * v])
        return {"points": self.world(pts), "cable": self.world(cable), "beam": beam,
                "hanger": self.world(np.array([grip, cabin])), "absorbers": self.world(ab) if len(ab) else ab,
                "time": np.array(t)}


def choose_scale(max_displacement: float, target: float = 0.25) -> float:
    """The largest of :data:`NICE_SCALES` that keeps the largest drawn displacement within ``target``.

    Parameters
    ----------
    max_displacement : float
        Largest displacement to draw.
    target : float
        Largest drawn displacement (drawing units; the battery is 1.77 long).

    Returns
    -------
    float
    """
    if not (max_displacement > 0 and math.isfinite(max_displacement)):
        return 1.0
    ok = [s for s in NICE_SCALES if s * max_displacement <= target]
    return float(ok[-1] if ok else NICE_SCALES[0])


def animate_transits(panels: Sequence[tuple[str, Any, Any]], path: str | Path, n_frames: int = 80, fps: int = 10,
                     scale: float | None = None, stroke_scale: float | None = None, dpi: int = 80) -> dict[str, Any]:
    """Write a GIF of transits side by side (same instants, same magnification).

    Parameters
    ----------
    panels : sequence of (str, TransitResult, Parameters)
        Title, recorded transit and its parameters, one per panel (e.g. uncontrolled, controlled).
    path : str or Path
        The GIF file.
    n_frames : int
        Number of frames, evenly spread over the transit window (>= 2).
    fps : int
        Frames per second of the GIF.
    scale : float, optional
        Magnification of the displacements (default :func:`choose_scale` of the largest displacement).
    stroke_scale : float, optional
        Magnification of the absorber strokes (default :func:`choose_scale` of the largest stroke, target
        0.08, at most ``scale``).
    dpi : int
        Resolution (the figure is 12 x 3.9 inches).

    Returns
    -------
    dict
        ``scale``, ``stroke_scale``, ``frames``, ``fps``, ``bytes``, ``size_px`` and ``times`` (first, last).
    """
    plt = pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    if n_frames < 2:
        raise ValueError(f"n_frames = {n_frames}: must be >= 2")
    geos = [TransitGeometry(r, p) for _, r, p in panels]
    n_s = min(len(g.result.time) for g in geos)
    idx = np.unique(np.linspace(0, n_s - 1, n_frames).round().astype(int))
    big = [g.max_displacement() for g in geos]
    if scale is None:
        scale = choose_scale(max(b[0] for b in big))
    if stroke_scale is None:
        stroke_scale = min(scale, choose_scale(max(b[1] for b in big), target=0.08))
    fig, axes = plt.subplots(1, len(geos), figsize=(6.0 * len(geos), 3.9), squeeze=False)
    artists = []
    for ax, g, (title, _, _) in zip(axes[0], geos, panels):
        f0 = g.frame(0, 0.0)  # the reference configuration
        P = dict(zip(g.names, f0["points"]))
        for a, b in LINKS:
            ax.plot([P[a][0], P[b][0]], [P[a][1], P[b][1]], color="0.85", lw=1)
        ax.plot(*f0["cable"].T, color="0.85", lw=1)
        ax.plot([-1.0, -1.0], [BEAM_HEIGHT - 0.1, BEAM_HEIGHT + 0.2], color="0.3", lw=4)  # tower
        links = [ax.plot([], [], color="k", lw=1.6)[0] for _ in LINKS]
        sheaves = ax.plot([], [], "o", color="tab:red", ms=5)[0]
        hinges = ax.plot([], [], "o", color="tab:orange", ms=3)[0]
        cable = ax.plot([], [], color="tab:blue", lw=1.4)[0]
        beam = ax.plot([], [], color="tab:gray", lw=3)[0]
        hang = ax.plot([], [], color="0.4", lw=1)[0]
        tip = ax.plot([], [], color="tab:gray", lw=1)[0]
        grip = ax.plot([], [], "v", color="tab:purple", ms=6)[0]
        cab = ax.plot([], [], "s", color="tab:purple", ms=12)[0]
        absm = ax.plot([], [], "s", color="tab:green", ms=5)[0]
        ax.set_xlim(-1.15, 1.8)
        ax.set_ylim(-0.72, 0.78)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(title, fontsize=10)
        artists.append((g, links, sheaves, hinges, cable, beam, hang, tip, grip, cab, absm))
    txt = fig.suptitle("", fontsize=10)
    fig.text(0.5, 0.02, f"displacements magnified x{scale:g}, absorber strokes x{stroke_scale:g} (reference "
             "configuration in grey).\nRed: sheaves; orange: hinges; green: absorber masses (drawn above their "
             "sites); purple: grip and cabin (hanger shortened); grey: hoisting beam (schematic)", ha="center",
             fontsize=7)
    fig.tight_layout(rect=(0, 0.08, 1, 0.95))

    def draw(k: int):
        out = []
        for g, links, sheaves, hinges, cable, beam, hang, tip, grip, cab, absm in artists:
            f = g.frame(int(idx[k]), scale, stroke_scale)
            P = dict(zip(g.names, f["points"]))
            for ln, (a, b) in zip(links, LINKS):
                ln.set_data([P[a][0], P[b][0]], [P[a][1], P[b][1]])
            sp = np.array([P[f"P{i}"] for i in range(1, 9)])
            hp = np.array([P[n] for n in ("A1", "A2", "A3", "A4", "B1", "B2", "C")])
            sheaves.set_data(sp[:, 0], sp[:, 1])
            hinges.set_data(hp[:, 0], hp[:, 1])
            cable.set_data(*f["cable"].T)
            beam.set_data(*f["beam"].T)
            tip.set_data([f["beam"][-1, 0], P["C"][0]], [f["beam"][-1, 1], P["C"][1]])
            hang.set_data(*f["hanger"].T)
            grip.set_data([f["hanger"][0, 0]], [f["hanger"][0, 1]])
            cab.set_data([f["hanger"][1, 0]], [f["hanger"][1, 1]])
            if len(f["absorbers"]):
                absm.set_data(*f["absorbers"].T)
            out += [*links, sheaves, hinges, cable, beam, hang, tip, grip, cab, absm]
        t = float(geos[0].result.time[idx[k]])
        txt.set_text(f"vehicle transit, v_T = {geos[0].result.speed:g}: t = {t:6.1f} of {geos[0].result.time[-1]:.1f}")
        return out

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    path = Path(path)
    anim.save(str(path), writer=PillowWriter(fps=fps), dpi=dpi)
    w, h = fig.get_size_inches() * dpi
    plt.close(fig)
    return {"scale": float(scale), "stroke_scale": float(stroke_scale), "frames": int(len(idx)), "fps": int(fps), "bytes": path.stat().st_size,
            "size_px": [int(round(w)), int(round(h))],
            "times": [float(geos[0].result.time[idx[0]]), float(geos[0].result.time[idx[-1]])]}


__all__ = ["ABSORBER_OFFSET", "BEAM_HEIGHT", "HANGER_DRAWN", "NICE_SCALES", "TransitGeometry", "animate_transits", "choose_scale"]
