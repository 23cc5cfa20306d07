"""The absorber-law stage: force-displacement cycles of the nonlinearly visco-elastic absorber (Figs. 3-4)."""

from __future__ import annotations

import math

import numpy as np

from ...graphics import pyplot, save
from ...parameters import Absorber
from ..runner import Context
from ..tables import Figure, Row, StageResult, Table, fmt

LAW_SETTINGS = {"k": 1.0, "d": 0.01, "x": 0.5, "omega": 2 * math.pi, "amplitude": 1.0}
"""The paper's settings of Figs. 3-4: k_n = 1, d_n = 0.01, x_n = 0.5, delta = sin(2 pi t) (amplitude 1)."""

LAW_FIGURES: tuple[tuple[str, str, float, tuple[float, float]], ...] = (
    ("Fig. 3", "softening", -0.9, (-0.9, 0.9)),
    ("Fig. 4", "hardening", 0.9, (-0.9, 0.9)),
)
"""(paper figure, behaviour, xi_k, (xi_d of the top panel, xi_d of the bottom panel))."""

LAW_AMPLITUDES: tuple[float, ...] = (0.25, 0.5, 1.0)
"""Stroke amplitudes of the loop families (1.0 is the paper's)."""

LAW_FAMILY = (-0.9, -0.5, 0.0, 0.5, 0.9)
"""xi values of the supplementary families (one xi varied, the other zero)."""


def law_absorber(xi_k: float, xi_d: float, k: float = LAW_SETTINGS["k"], d: float = LAW_SETTINGS["d"],
                 x: float = LAW_SETTINGS["x"]) -> Absorber:
    """The absorber of the paper's Figs. 3-4 (unit mass, given k, d, x and nonlinearities).

    Parameters
    ----------
    xi_k, xi_d : float
        Stiffness and damping nonlinearities of Eqs. 6-7, in (-1, 1).
    k, d : float
        Linear stiffness and damping coefficient (the paper: 1 and 0.01).
    x : float
        Stroke scale x_n (the paper: 0.5).

    Returns
    -------
    Absorber
        Mass 1, f = sqrt(k) / (2 pi), zeta = d / (4 pi f), so that k = (2 pi f)^2 m and d = 4 pi zeta f m.
    """
    f = math.sqrt(k) / (2 * math.pi)
    return Absorber(mass=1.0, f=f, zeta=d / (4 * math.pi * f), xi_k=xi_k, xi_d=xi_d, x=x)


def absorber_laws(ctx: Context) -> StageResult:
    """Figs. 3-4: force-stroke loops of the nonlinearly visco-elastic absorber under a prescribed sinusoid.

    Parameters
    ----------
    ctx : Context
        The run's context.

    Returns
    -------
    StageResult
    """
    from ...model.absorber_law import absorber_forces, force_cycle

    s = LAW_SETTINGS
    freq = s["omega"] / (2 * math.pi)
    res = StageResult(notes=[
        f"The paper's settings: k = {s['k']:g}, d = {s['d']:g}, x = {s['x']:g}, stroke delta(t) = A sin(2 pi t) with "
        f"A = {s['amplitude']:g} (circular frequency 2 pi); we add A = "
        + ", ".join(f"{a:g}" for a in LAW_AMPLITUDES if a != s["amplitude"])
        + " to show how the loops change with the stroke. The forces are the generated element forces of the "
          "model (rollerbattery.model.absorber_law), drawn as the restoring force k delta (1 - xi_k e^(-delta^2/x^2)) "
          "+ d (1 - xi_d e^(-delta^2/x^2)) delta'. The paper prints no numbers for these figures: the table of "
          "cycle characteristics has no paper column; the limits of Eqs. 6-7 are checked against their closed forms."])
    # limits of Eqs. 6-7 (paper column: the closed forms of the paper's equations)
    eps, big = 1e-5, 20.0 * s["x"]
    lim_rows = []
    for xk in (-0.9, 0.9):
        a = law_absorber(xk, 0.0)
        sp, _ = absorber_forces(a, np.array([eps, big]), np.zeros(2))
        lim_rows.append(Row(f"small-stroke stiffness, \u03be_k = {xk:+g}: k (1 - \u03be_k)", s["k"] * (1 - xk),
                            -sp[0] / eps, 1e-6))
        lim_rows.append(Row(f"large-stroke stiffness, \u03be_k = {xk:+g}: k", s["k"], -sp[1] / big, 1e-6))
    for xd in (-0.9, 0.9):
        a = law_absorber(0.0, xd)
        _, dm = absorber_forces(a, np.array([0.0, big]), np.ones(2))
        lim_rows.append(Row(f"small-stroke damping, \u03be_d = {xd:+g}: d (1 - \u03be_d)", s["d"] * (1 - xd), -dm[0], 1e-6))
        lim_rows.append(Row(f"large-stroke damping, \u03be_d = {xd:+g}: d", s["d"], -dm[1], 1e-6))
    res.tables.append(Table("Eqs. 6-7: limits of the absorber law", lim_rows, paper_ref=None,
                            note="Paper column: the closed-form limits of the paper's Eqs. 6-7 at strokes 1e-5 and "
                                 f"{big:g} (= 20 x); ours: the model's generated force functions."))
    rows, data = [], {"settings": dict(s), "cycles": []}
    lin_diss = math.pi * s["d"] * s["omega"]  # linear absorber: pi d omega A^2
    for fig, behaviour, xk, xds in LAW_FIGURES:
        panels = []
        for pos, xd in zip(("top", "bottom"), xds):
            cycles = [force_cycle(law_absorber(xk, xd), amp, frequency=freq) for amp in LAW_AMPLITUDES]
            linear = force_cycle(law_absorber(0.0, 0.0), s["amplitude"], frequency=freq)
            panels.append((pos, xd, cycles, linear))
            for c in cycles:
                dct = c.to_dict()
                data["cycles"].append({"figure": fig, "panel": pos, **dct})
                rows.append(Row(f"{fig} ({pos}) \u03be_k = {xk:+g}, \u03be_d = {xd:+g}, A = {c.amplitude:g}: "
                                "energy dissipated per cycle", None, dct["dissipated_per_cycle"],
                                extra={"linear absorber": fmt(lin_diss * c.amplitude ** 2),
                                       "max |force|": fmt(dct["max_force"]),
                                       "secant stiffness": fmt(dct["secant_stiffness"])}))
        path = ctx.figure_path(f"{fig.lower().replace('. ', '')}_absorber_{behaviour}.png")
        _plot_law_figure(panels, xk, path)
        res.figures.append(Figure(ctx.rel(path), (
            f"Paper {fig}: force-displacement cycles of the nonlinearly visco-elastic absorber, {behaviour} case, "
            f"k = {s['k']:g}, d = {s['d']:g}, x = {s['x']:g}, \u03be_k = {xk:+g}; top \u03be_d = {xds[0]:+g}, bottom "
            f"\u03be_d = {xds[1]:+g}. Black: the paper's amplitude A = 1; lighter: A = 0.5, 0.25; grey dashed: the "
            "linear absorber (\u03be = 0) at A = 1. Insets: the damper force alone (pinching for \u03be_d > 0)."), fig))
    path = ctx.figure_path("fig3_fig4_absorber_families.png")
    _plot_law_families(path, freq)
    res.figures.append(Figure(ctx.rel(path), (
        "Supplement to paper Figs. 3-4: families at A = 1. Left: spring force for \u03be_k = "
        + ", ".join(f"{v:+g}" for v in LAW_FAMILY) + " (\u03be_d = 0). Right: damper force for \u03be_d = "
        + ", ".join(f"{v:+g}" for v in LAW_FAMILY) + " (\u03be_k = 0): positive \u03be_d pinches the loop at the "
        "origin, negative \u03be_d widens it there."), "Fig. 3"))
    res.tables.append(Table("Figs. 3-4: cycle characteristics", rows, paper_ref=None,
                            note="Energy dissipated per cycle (-\u222b damper force d\u03b4), beside that of the linear "
                                 "absorber (\u03c0 d \u03c9 A\u00b2); secant stiffness: restoring spring force at the "
                                 "largest stroke over the stroke (k (1 - \u03be_k e^(-A\u00b2/x\u00b2))).",
                            extra_columns=("linear absorber", "max |force|", "secant stiffness")))
    res.data = data
    return res


def _plot_law_figure(panels, xi_k: float, path) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(len(panels), 1, figsize=(5.6, 3.3 * len(panels)), squeeze=False)
    shades = {a: str(0.65 - 0.65 * i / max(1, len(LAW_AMPLITUDES) - 1)) for i, a in enumerate(LAW_AMPLITUDES)}
    for ax, (pos, xi_d, cycles, linear) in zip(axes[:, 0], panels):
        ax.plot(linear.stroke, -linear.force, "--", color="0.6", lw=1.0, label="linear, A = 1")
        for c in cycles:
            ax.plot(c.stroke, -c.force, color=shades[c.amplitude], lw=1.6 if c.amplitude == 1.0 else 1.0,
                    label=f"A = {c.amplitude:g}")
        ax.set_title(f"\u03be_k = {xi_k:+g}, \u03be_d = {xi_d:+g} ({pos})", fontsize=9)
        ax.set_xlabel("displacement \u03b4", fontsize=9)
        ax.set_ylabel("restoring force", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        ins = ax.inset_axes([0.64, 0.08, 0.33, 0.33])
        for c in cycles:
            ins.plot(c.stroke, -c.damper, color=shades[c.amplitude], lw=0.9)
        ins.plot(linear.stroke, -linear.damper, "--", color="0.6", lw=0.7)
        ins.set_title("damper force", fontsize=7)
        ins.tick_params(labelsize=6)
    fig.tight_layout()
    save(fig, path, dpi=100)


def _plot_law_families(path, freq: float) -> None:
    from ...model.absorber_law import force_cycle

    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    cmap = plt.get_cmap("coolwarm")
    for i, v in enumerate(LAW_FAMILY):
        col = cmap(i / (len(LAW_FAMILY) - 1))
        c = force_cycle(law_absorber(v, 0.0), 1.0, frequency=freq)
        a1.plot(c.stroke, -c.spring, color=col, label=f"\u03be_k = {v:+g}")
        c = force_cycle(law_absorber(0.0, v), 1.0, frequency=freq)
        a2.plot(c.stroke, -c.damper, color=col, label=f"\u03be_d = {v:+g}")
    a1.set_title("spring force, \u03be_d = 0", fontsize=9)
    a2.set_title("damper force, \u03be_k = 0", fontsize=9)
    for ax in (a1, a2):
        ax.set_xlabel("displacement \u03b4", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    a1.set_ylabel("restoring force", fontsize=9)
    fig.tight_layout()
    save(fig, path, dpi=100)


__all__ = ["LAW_AMPLITUDES", "LAW_FAMILY", "LAW_FIGURES", "LAW_SETTINGS", "absorber_laws", "law_absorber"]
