"""The animation stage: a GIF of the transit, uncontrolled beside controlled (:mod:`rollerbattery.report.animation`)."""

from __future__ import annotations

from ..animation import animate_transits
from ..runner import Context
from ..tables import Figure, StageResult
from .transit import transit


def animation(ctx: Context) -> StageResult:
    """A GIF of the transit: battery, cable, beam and cabin, uncontrolled beside controlled (Table 6 design).

    Parameters
    ----------
    ctx : Context
        The run's context (the transits are those of the transit stages).

    Returns
    -------
    StageResult
    """
    p0 = ctx.params.with_absorbers(None)
    p1 = ctx.params.with_absorbers("paper-nonlinear")
    path = ctx.figure_path("transit_animation.gif")
    info = animate_transits([("without absorbers", transit(p0), p0),
                             ("with the paper's Table 6 nonlinear absorbers", transit(p1), p1)],
                            path, n_frames=ctx.budget.animation_frames)
    s = info["scale"]
    res = StageResult(notes=[
        f"{info['frames']} frames at {info['fps']} frames per second over the transit window "
        f"[{info['times'][0]:g}, {info['times'][1]:.1f}], {info['size_px'][0]} x {info['size_px'][1]} pixels, "
        f"{info['bytes'] / 1e6:.2f} MB. Every displacement is magnified x{s:g}, the absorber strokes (mass "
        f"relative to its site) x{info['stroke_scale']:g}, the same in both panels; the beam is drawn "
        "schematically above C (its deflection is vertical), the cable through the sheave centres (no sheave "
        "radius is given), the absorber masses above their sites, the cabin's hanger shortened (0.35 instead of "
        "1.2). The paper has no animation."])
    res.figures.append(Figure(ctx.rel(path), (
        f"Animation of the vehicle transit at v_T = {ctx.params.transit.speed:g}, displacements magnified x{s:g}: "
        "without absorbers (left) and with the paper's Table 6 nonlinear absorbers (right). The grip lifts each "
        "sheave off the cable as it passes; the cabin hangs below the grip."), None))
    res.data = info
    return res


__all__ = ["animation"]
