"""Linear absorber design runs: the battery (paper Tables 3-5, Fig. 14) and any linear structure.

:func:`design_battery` and :func:`design_structure` set up the batched problem
(:class:`~rollerbattery.design.objectives.LinearAbsorberProblem` or
:class:`~rollerbattery.design.structure.StructureProblem`), run
:func:`~rollerbattery.design.evolution.evolve` on it and return a :class:`LinearDesign` holding the
tuning, the objective of the design, of the uncontrolled system and (battery only) of the paper's
Table 3 design evaluated in our model.

Battery bounds (:func:`battery_bounds`): MODEL_NOTES section 5 item 22, f in [0.05, 0.19] for the
A absorbers, [0.05, 0.33] for B (widened from 0.19 so that Table 3's nonsymmetric B2 = 0.321 lies
inside), [0.25, 0.33] for C; zeta in [0.003, 0.07] for all.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..parameters import ABSORBER_NAMES, Parameters, absorbers_to_toml, preset
from .evolution import EvolutionResult, evolve, read_checkpoint
from .objectives import LinearAbsorberProblem

BATTERY_LOADS: tuple[str, ...] = ("skew", "nonsym")
PAPER_PRESET = {"skew": "paper-linear-skew", "nonsym": "paper-linear-nonsym"}
"""The paper's Table 3 design for each load case (an absorber preset name)."""

F_BOUNDS = {"A": (0.05, 0.19), "B": (0.05, 0.33), "C": (0.25, 0.33)}
ZETA_BOUNDS = (0.003, 0.07)

DE_DEFAULTS: dict[str, Any] = {"popsize": 25, "mutation": 0.9, "recombination": 0.9, "generations": 350, "seed": 1}
"""The paper's DE settings (population 25, mutation 0.9, 350 generations), CR = 0.9 and our seed."""


def battery_bounds(absorbers: Sequence[str] = ABSORBER_NAMES) -> list[tuple[float, float]]:
    """DE bounds [(f_lo, f_hi), (zeta_lo, zeta_hi)] per absorber, in the order of x.

    Parameters
    ----------
    absorbers : sequence of str
        Absorber sites (A1..A4, B1, B2, C).

    Returns
    -------
    list of (float, float)
        Length 2 len(absorbers); f in cycles per unit time, zeta a fraction.
    """
    out: list[tuple[float, float]] = []
    for a in absorbers:
        out += [F_BOUNDS[a[0]], ZETA_BOUNDS]
    return out


def param_names(absorbers: Sequence[str]) -> list[str]:
    """Names ``f_<a>``, ``zeta_<a>`` of the parameter vector for absorbers ``absorbers``.

    Parameters
    ----------
    absorbers : sequence of str
        Absorber names, in the order of the parameter vector.

    Returns
    -------
    list of str
    """
    return [f"{k}_{a}" for a in absorbers for k in ("f", "zeta")]


@dataclass(frozen=True)
class LinearDesign:
    """Result of a linear absorber design.

    Attributes
    ----------
    absorbers : dict
        {name: {"mass", "f", "zeta"}}: f in cycles per unit time, zeta a fraction.
    objective : float
        Objective of the design.
    objective_uncontrolled : float
        Objective of the system without absorbers.
    objective_paper : float or None
        Battery: objective of the paper's Table 3 design for the load case, in our model;
        ``None`` for a structure.
    evolution : EvolutionResult
        The DE run (history = best objective per generation, Fig. 14).
    kind : str
        Objective kind (area, peak, h2).
    load : str or None
        Battery load case, or None for a structure.
    """

    absorbers: dict[str, dict[str, float]]
    objective: float
    objective_uncontrolled: float
    objective_paper: float | None
    evolution: EvolutionResult
    kind: str
    load: str | None = None

    def to_json_dict(self) -> dict[str, Any]:
        """The CLI's JSON: ``absorbers{NAME: {f, zeta}}``, ``objective``, ``objective_uncontrolled``,
        ``objective_paper``, ``generations``, ``wall_s`` (DE wall time summed over resumptions, s).
        Non-finite numbers become ``None``."""
        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)
        return {"absorbers": {n: {"f": float(a["f"]), "zeta": float(a["zeta"])} for n, a in self.absorbers.items()},
                "objective": num(self.objective), "objective_uncontrolled": num(self.objective_uncontrolled),
                "objective_paper": num(self.objective_paper), "generations": int(self.evolution.generations),
                "wall_s": float(self.evolution.wall_s)}

    def to_toml(self) -> str:
        """Design file: ``[absorbers.<name>]`` tables (for the battery, read by ``--absorbers FILE.toml``)."""
        if self.load is not None:
            from ..parameters import Absorber

            return absorbers_to_toml({n: Absorber(mass=a["mass"], f=a["f"], zeta=a["zeta"])
                                      for n, a in self.absorbers.items()})
        from .structure import design_to_toml

        return design_to_toml(self.absorbers)


class DesignInputError(ValueError):
    """A design run was refused before it started (e.g. a checkpoint of another problem)."""


def check_resume(problem, bounds, path) -> None:
    """Refuse a checkpoint written for another problem.

    Re-evaluates the best member of the checkpoint with ``problem`` and compares with its stored
    objective (the checkpoint's bounds and DE settings are checked by :func:`evolve` itself).

    Parameters
    ----------
    problem : LinearAbsorberProblem or StructureProblem
        Has ``evaluate_batch``.
    bounds : sequence of (float, float)
        The run's bounds.
    path : str or Path
        The checkpoint.

    Raises
    ------
    DesignInputError
        If the file is not a checkpoint, has other bounds, or its best member's objective differs
        (relative 1e-9) from the problem's.
    """
    try:
        state = read_checkpoint(path)
    except (OSError, ValueError, KeyError) as exc:
        raise DesignInputError(f"cannot resume from {path}: not a readable checkpoint ({exc})") from None
    b = np.asarray(bounds, dtype=float)
    sb = np.asarray(state["bounds"], dtype=float)
    if sb.shape != b.shape:
        raise DesignInputError(f"cannot resume from {path}: it has {sb.shape[0]} parameters, this problem {b.shape[0]}")
    e = np.asarray(state["population_energies"], dtype=float)
    k = int(np.argmin(e))
    if not math.isfinite(e[k]):
        return
    x = 0.5 * (sb[:, 0] + sb[:, 1]) + (np.asarray(state["population"][k], dtype=float) - 0.5) * np.abs(sb[:, 1] - sb[:, 0])
    v = float(problem.evaluate_batch(x[None, :])[0])
    if not (math.isfinite(v) and abs(v - e[k]) <= 1e-9 * abs(e[k])):
        raise DesignInputError(f"cannot resume from {path}: it was written for another problem (its best member has "
                         f"objective {e[k]:.10g} there, {v:.10g} here); check the load, objective and structure")


def _run(problem, bounds, names, *, popsize, mutation, recombination, generations, seed, workers, checkpoint,
         resume, progress) -> EvolutionResult:
    if resume is not None:
        check_resume(problem, bounds, resume)
        if checkpoint is None:
            checkpoint = resume
    try:
        return evolve(problem.evaluate_batch, bounds, popsize=popsize, mutation=mutation,
                      recombination=recombination, generations=generations, seed=seed, workers=workers,
                      checkpoint=checkpoint, resume=resume, progress=progress, names=names)
    except ValueError as exc:
        if str(exc).startswith("cannot resume"):
            raise DesignInputError(str(exc)) from None
        raise


def battery_problem(load: str = "skew", kind: str = "area", params: Parameters | None = None,
                    freqs=None) -> LinearAbsorberProblem:
    """The battery's design problem: all seven absorbers, the paper's acceleration objective.

    Parameters
    ----------
    load : {"skew", "nonsym"}
        Roller-force distribution (paper Section LinOpt).
    kind : {"area", "peak", "h2"}
        Objective (``area`` is the paper's Lambda, Eq. 8).
    params : Parameters, optional
        Model parameters (default: the defaults; absorber masses from its table or Table 2).
    freqs : array_like, shape (n_freqs,), optional
        Frequency grid (default 0.02..0.40, 1001 points).

    Returns
    -------
    LinearAbsorberProblem
    """
    if load not in BATTERY_LOADS:
        raise ValueError(f"unknown load {load!r}; allowed: {', '.join(BATTERY_LOADS)}")
    return LinearAbsorberProblem(Parameters() if params is None else params, load, kind=kind, freqs=freqs)


def design_battery(load: str = "skew", kind: str = "area", params: Parameters | None = None, *,
                   popsize: int = 25, mutation: float = 0.9, recombination: float = 0.9, generations: int = 350,
                   seed: int = 1, workers=None, checkpoint=None, resume=None, progress: bool = False,
                   problem: LinearAbsorberProblem | None = None) -> LinearDesign:
    """Tune the battery's seven linear absorbers by Differential Evolution (paper Table 3).

    Parameters
    ----------
    load : {"skew", "nonsym"}
        Load case.
    kind : {"area", "peak", "h2"}
        Objective on the acceleration FRCs of the fifteen points.
    params : Parameters, optional
        Model parameters.
    popsize, mutation, recombination, generations, seed
        DE settings (see :func:`~rollerbattery.design.evolution.evolve`); the defaults are the
        paper's (25, 0.9, CR 0.9, 350) and seed 1.
    workers : None, int, map-like or dask Client
        Parallel evaluation of each generation (see ``evolve``).
    checkpoint : str or Path, optional
        Checkpoint file (.npz or .json), rewritten every generation.
    resume : str or Path, optional
        Checkpoint to continue from (checkpointing continues into it unless ``checkpoint`` is given).
    progress : bool
        Show a progress bar on stderr.
    problem : LinearAbsorberProblem, optional
        A prebuilt problem (must match ``load``, ``kind`` and ``params``).

    Returns
    -------
    LinearDesign
    """
    prob = battery_problem(load, kind, params) if problem is None else problem
    bounds = battery_bounds(prob.absorbers)
    evo = _run(prob, bounds, param_names(prob.absorbers), popsize=popsize, mutation=mutation,
               recombination=recombination, generations=generations, seed=seed, workers=workers,
               checkpoint=checkpoint, resume=resume, progress=progress)
    table = prob.absorbers_from_x(evo.x)
    paper = prob.evaluate(prob.x_from_absorbers(preset(PAPER_PRESET[load])))
    return LinearDesign(absorbers={n: {"mass": a.mass, "f": a.f, "zeta": a.zeta} for n, a in table.items()},
                        objective=float(evo.fun), objective_uncontrolled=prob.uncontrolled_objective(),
                        objective_paper=paper, evolution=evo, kind=kind, load=load)


def design_structure(structure, kind: str | None = None, *, popsize: int = 25, mutation: float = 0.9,
                     recombination: float = 0.9, generations: int = 350, seed: int = 1, workers=None,
                     checkpoint=None, resume=None, progress: bool = False) -> LinearDesign:
    """Tune the absorbers of a linear structure (TOML file or StructureSpec) by Differential Evolution.

    Parameters
    ----------
    structure : str, Path, StructureSpec or StructureProblem
        The structure.
    kind : {"area", "peak", "h2"}, optional
        Objective; default the file's.
    popsize, mutation, recombination, generations, seed, workers, checkpoint, resume, progress
        As for :func:`design_battery`.

    Returns
    -------
    LinearDesign
        ``objective_paper`` is None.
    """
    from .structure import StructureProblem

    prob = structure if isinstance(structure, StructureProblem) else StructureProblem(structure, kind=kind)
    evo = _run(prob, prob.bounds, param_names(prob.names), popsize=popsize, mutation=mutation,
               recombination=recombination, generations=generations, seed=seed, workers=workers,
               checkpoint=checkpoint, resume=resume, progress=progress)
    return LinearDesign(absorbers=prob.absorbers_from_x(evo.x), objective=float(evo.fun),
                        objective_uncontrolled=prob.uncontrolled_objective(), objective_paper=None,
                        evolution=evo, kind=prob.kind, load=None)


def paper_table3(load: str) -> dict[str, dict[str, float]]:
    """The paper's Table 3 tuning for a load case: {name: {"f", "zeta"}} (zeta a fraction).

    Parameters
    ----------
    load : {"skew", "nonsym"}
        The load case.

    Returns
    -------
    dict of str to dict
    """
    return {n: {"f": a.f, "zeta": a.zeta} for n, a in preset(PAPER_PRESET[load]).items()}


__all__ = ["DesignInputError", "BATTERY_LOADS", "PAPER_PRESET", "DE_DEFAULTS", "battery_bounds", "param_names", "LinearDesign",
           "check_resume", "battery_problem", "design_battery", "design_structure", "paper_table3"]
