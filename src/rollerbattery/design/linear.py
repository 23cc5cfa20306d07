"""Linear absorber design runs: the battery (paper Tables 3-5, Fig. 14) and any linear structure.

:func:`design_battery` and :func:`design_structure` set up the batched problem
(:class:`~rollerbattery.design.objectives.LinearAbsorberProblem` or
:class:`~rollerbattery.design.structure.StructureProblem`), run
:func:`~rollerbattery.design.evolution.evolve` on it and return a :class:`LinearDesign` holding the
tuning, the objective of the design, of the uncontrolled system and (battery only) of the paper's
Table 3 design evaluated in our model.

Battery bounds (:func:`battery_bounds`, defaults :data:`F_BOUNDS`, :data:`ZETA_BOUNDS`): MODEL_NOTES
section 5 item 22, f in [0.05, 0.19] for the A absorbers, [0.05, 0.33] for B (widened from 0.19 so
that Table 3's nonsymmetric B2 = 0.321 lies inside), [0.25, 0.33] for C; zeta in [0.003, 0.07] for
all. Any of them can be replaced per absorber (``bounds`` of :func:`design_battery`, a mapping or a
TOML file read by :func:`read_bounds`, the ``--bounds`` option of ``design-linear``). The frequency
band of the objective (Eq. 8) is ``band`` / ``n_freqs`` (default 0.02..0.40, 1001 points, see
:func:`~rollerbattery.linear.frc.frequency_grid`); the DE, the paper's Table 3 design and the
uncontrolled battery are all evaluated on that one grid.

Bounds file (``--bounds FILE.toml``): one table per absorber whose range changes, each key optional::

    [A1]
    f = [0.05, 0.19]      # cycles per unit time, 0 < low < high < 100
    zeta = [0.003, 0.07]  # fraction, 0 <= low < high < 10
    [C]
    f = [0.25, 0.33]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from os import PathLike
from typing import Any, Sequence

import numpy as np

from ..linear.frc import FrequencyBandError, frequency_grid
from ..parameters import ABSORBER_NAMES, ParameterError, Parameters, absorbers_to_toml, preset, read_toml
from .evolution import EvolutionResult, evolve, read_checkpoint
from .objectives import LinearAbsorberProblem

BATTERY_LOADS: tuple[str, ...] = ("skew", "nonsym")
PAPER_PRESET = {"skew": "paper-linear-skew", "nonsym": "paper-linear-nonsym"}
"""The paper's Table 3 design for each load case (an absorber preset name)."""

F_BOUNDS = {"A": (0.05, 0.19), "B": (0.05, 0.33), "C": (0.25, 0.33)}
"""Default f bounds per absorber family (first letter), cycles per unit time (MODEL_NOTES section 5
item 22, B widened to 0.33)."""
ZETA_BOUNDS = (0.003, 0.07)
"""Default zeta bounds of every absorber, a fraction (MODEL_NOTES section 5 item 22)."""

BOUND_KEYS: tuple[str, ...] = ("f", "zeta")
"""Keys of a per-absorber bounds entry."""

_LIMITS = {"f": (True, 100.0, "0 < low < high < 100 (cycles per unit time)"),
           "zeta": (False, 10.0, "0 <= low < high < 10 (a fraction)")}
"""Per key: strict lower limit 0?, upper limit, requirement text; the ranges of
:class:`~rollerbattery.parameters.Absorber` f and zeta, which every DE member must satisfy."""

DE_DEFAULTS: dict[str, Any] = {"popsize": 25, "mutation": 0.9, "recombination": 0.9, "generations": 350, "seed": 1}
"""The paper's DE settings (population 25, mutation 0.9, 350 generations), CR = 0.9 and our seed."""


def default_bounds(absorbers: Sequence[str] = ABSORBER_NAMES) -> dict[str, dict[str, tuple[float, float]]]:
    """The default DE bounds {name: {"f": (lo, hi), "zeta": (lo, hi)}} (MODEL_NOTES section 5 item 22).

    Parameters
    ----------
    absorbers : sequence of str
        Absorber sites (A1..A4, B1, B2, C).

    Returns
    -------
    dict of str to dict
        f in cycles per unit time, zeta a fraction.
    """
    return {a: {"f": F_BOUNDS[a[0]], "zeta": ZETA_BOUNDS} for a in absorbers}


def _check_range(label: str, key: str, value) -> tuple[float, float]:
    strict, top, text = _LIMITS[key]
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise DesignInputError(f"{label} = {value!r}: need [low, high], two numbers with {text}") from None
    ok = math.isfinite(lo) and math.isfinite(hi) and (lo > 0 if strict else lo >= 0) and lo < hi < top
    if not ok:
        raise DesignInputError(f"{label} = [{lo:g}, {hi:g}]: need {text}")
    return lo, hi


def check_bounds(bounds, absorbers: Sequence[str] = ABSORBER_NAMES, *, source: str | None = None
                 ) -> dict[str, dict[str, tuple[float, float]]]:
    """Validate per-absorber bounds and lay them over the defaults.

    Parameters
    ----------
    bounds : mapping or None
        {name: {"f": (lo, hi), "zeta": (lo, hi)}}, each absorber and key optional; ``None``: the
        defaults.
    absorbers : sequence of str
        The problem's absorbers (the names allowed in ``bounds``).
    source : str, optional
        A file name: messages then read ``FILE: [A1] f = ...`` instead of ``bounds['A1']['f'] = ...``.

    Returns
    -------
    dict of str to dict
        Complete bounds {name: {"f": (lo, hi), "zeta": (lo, hi)}} for every absorber of ``absorbers``.

    Raises
    ------
    DesignInputError
        For an unknown absorber or key, or a range outside 0 < f_lo < f_hi < 100,
        0 <= zeta_lo < zeta_hi < 10 (the limits of an Absorber); the message names the entry.
    """
    out = default_bounds(absorbers)
    if bounds is None:
        return out
    if not isinstance(bounds, Mapping):
        raise DesignInputError(f"bounds = {bounds!r}: need a mapping {{absorber: {{'f': (lo, hi), 'zeta': (lo, hi)}}}} "
                               "or a TOML file")
    for name, entry in bounds.items():
        where = f"{source}: [{name}]" if source else f"bounds[{name!r}]"
        if name not in absorbers:
            raise DesignInputError(f"{where}: unknown absorber; allowed: {', '.join(absorbers)}")
        if not isinstance(entry, Mapping):
            raise DesignInputError(f"{where} = {entry!r}: need a table with keys {' and/or '.join(BOUND_KEYS)}")
        for key, value in entry.items():
            label = f"{source}: [{name}] {key}" if source else f"bounds[{name!r}][{key!r}]"
            if key not in BOUND_KEYS:
                raise DesignInputError(f"{label}: unknown key; allowed: {', '.join(BOUND_KEYS)}")
            out[name][key] = _check_range(label, key, value)
    return out


def read_bounds(path) -> dict[str, dict[str, tuple[float, float]]]:
    """Read a bounds file (format in the module docstring), validated; absorbers absent keep the defaults.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    dict of str to dict
        Complete bounds {name: {"f": (lo, hi), "zeta": (lo, hi)}} for the seven absorbers.

    Raises
    ------
    DesignInputError
        If the file cannot be read, is not TOML, or an entry is refused (the message names the file,
        the table and the key).
    """
    try:
        doc = read_toml(path)
    except ParameterError as exc:
        raise DesignInputError(str(exc).replace("parameter file", "bounds file")) from None
    return check_bounds(doc, ABSORBER_NAMES, source=str(path))


def battery_bounds(absorbers: Sequence[str] = ABSORBER_NAMES, bounds=None) -> list[tuple[float, float]]:
    """DE bounds [(f_lo, f_hi), (zeta_lo, zeta_hi)] per absorber, in the order of x.

    Parameters
    ----------
    absorbers : sequence of str
        Absorber sites (A1..A4, B1, B2, C).
    bounds : mapping, str or Path, optional
        Per-absorber replacements of the defaults (see :func:`check_bounds`) or a bounds file
        (:func:`read_bounds`); default: :data:`F_BOUNDS` and :data:`ZETA_BOUNDS`.

    Returns
    -------
    list of (float, float)
        Length 2 len(absorbers); f in cycles per unit time, zeta a fraction.

    Raises
    ------
    DesignInputError
        For refused bounds (see :func:`check_bounds`).
    """
    absorbers = tuple(absorbers)
    if isinstance(bounds, (str, PathLike)):
        table = read_bounds(bounds)
        extra = [a for a in table if a not in absorbers and table[a] != default_bounds((a,))[a]]
        table = {a: table[a] for a in absorbers}
        if extra:
            raise DesignInputError(f"{bounds}: bounds given for {', '.join(extra)}, which the problem does not have "
                                   f"(its absorbers: {', '.join(absorbers)})")
    else:
        table = check_bounds(bounds, absorbers)
    out: list[tuple[float, float]] = []
    for a in absorbers:
        out += [table[a]["f"], table[a]["zeta"]]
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
    band : (float, float, int) or None
        Battery: the grid (f0, f1, n_freqs) of the objective (Eq. 8), cycles per unit time; None for
        a structure (its file holds the band).
    bounds : dict or None
        Battery: the DE bounds {name: {"f": (lo, hi), "zeta": (lo, hi)}}; None for a structure.
    """

    absorbers: dict[str, dict[str, float]]
    objective: float
    objective_uncontrolled: float
    objective_paper: float | None
    evolution: EvolutionResult
    kind: str
    load: str | None = None
    band: tuple[float, float, int] | None = None
    bounds: dict[str, dict[str, tuple[float, float]]] | None = None

    def to_json_dict(self) -> dict[str, Any]:
        """The CLI's JSON: ``absorbers{NAME: {f, zeta}}``, ``objective``, ``objective_uncontrolled``,
        ``objective_paper``, ``generations``, ``wall_s`` (DE wall time summed over resumptions, s);
        for the battery also ``band`` [f0, f1], ``n_freqs`` and ``bounds{NAME: {f: [lo, hi], zeta: [lo, hi]}}``.
        Non-finite numbers become ``None``."""
        def num(v):
            return None if v is None or not math.isfinite(v) else float(v)
        d = {"absorbers": {n: {"f": float(a["f"]), "zeta": float(a["zeta"])} for n, a in self.absorbers.items()},
             "objective": num(self.objective), "objective_uncontrolled": num(self.objective_uncontrolled),
             "objective_paper": num(self.objective_paper), "generations": int(self.evolution.generations),
             "wall_s": float(self.evolution.wall_s)}
        if self.band is not None:
            d["band"], d["n_freqs"] = [float(self.band[0]), float(self.band[1])], int(self.band[2])
        if self.bounds is not None:
            d["bounds"] = {n: {k: [float(v) for v in r] for k, r in b.items()} for n, b in self.bounds.items()}
        return d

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
                         f"objective {e[k]:.10g} there, {v:.10g} here); check the load, objective, band and structure")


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
                    freqs=None, *, band=None, n_freqs: int | None = None) -> LinearAbsorberProblem:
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
        Explicit frequency grid (exclusive with ``band`` / ``n_freqs``).
    band : (float, float), optional
        Band (f0, f1) of Eq. 8, 0 < f0 < f1, cycles per unit time (default 0.02..0.40).
    n_freqs : int, optional
        Points of the uniform grid on ``band``, 2..200000 (default 1001).

    Returns
    -------
    LinearAbsorberProblem

    Raises
    ------
    DesignInputError
        For a bad band or count (the message names it and the allowed range).
    """
    if load not in BATTERY_LOADS:
        raise ValueError(f"unknown load {load!r}; allowed: {', '.join(BATTERY_LOADS)}")
    try:
        return LinearAbsorberProblem(Parameters() if params is None else params, load, kind=kind, freqs=freqs,
                                     band=band, n_freqs=n_freqs)
    except FrequencyBandError as exc:
        raise DesignInputError(str(exc)) from None


def _problem_grid(prob: LinearAbsorberProblem, band, n_freqs) -> None:
    """Refuse a prebuilt problem whose grid is not the one of ``band`` / ``n_freqs`` (when given)."""
    if band is None and n_freqs is None:
        return
    try:
        grid = frequency_grid(band, n_freqs)
    except FrequencyBandError as exc:
        raise DesignInputError(str(exc)) from None
    if grid.shape != prob.freqs.shape or not np.array_equal(grid, prob.freqs):
        f = prob.freqs
        raise DesignInputError(f"band = ({grid[0]:g}, {grid[-1]:g}), n_freqs = {grid.size}: the given problem's "
                               f"grid is [{f[0]:g}, {f[-1]:g}] with {f.size} points; build it with the same band")


def design_battery(load: str = "skew", kind: str = "area", params: Parameters | None = None, *,
                   popsize: int = 25, mutation: float = 0.9, recombination: float = 0.9, generations: int = 350,
                   seed: int = 1, workers=None, checkpoint=None, resume=None, progress: bool = False,
                   problem: LinearAbsorberProblem | None = None, band=None, n_freqs: int | None = None,
                   bounds=None) -> LinearDesign:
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
        A prebuilt problem (must match ``load``, ``kind`` and ``params``; with ``band`` /
        ``n_freqs`` given, its grid must be theirs).
    band : (float, float), optional
        Band (f0, f1) of the objective (Eq. 8), 0 < f0 < f1, cycles per unit time (default
        0.02..0.40). The DE, the paper's Table 3 design (``objective_paper``) and the uncontrolled
        battery (``objective_uncontrolled``) are all evaluated on this one grid.
    n_freqs : int, optional
        Points of the grid on ``band``, 2..200000 (default 1001).
    bounds : mapping, str or Path, optional
        DE bounds replacing the defaults per absorber, {name: {"f": (lo, hi), "zeta": (lo, hi)}}
        (each absorber and key optional; f in cycles per unit time, 0 < lo < hi < 100; zeta a
        fraction, 0 <= lo < hi < 10), or a bounds TOML file (module docstring). Default: MODEL_NOTES
        section 5 item 22 (:data:`F_BOUNDS`, :data:`ZETA_BOUNDS`).

    Returns
    -------
    LinearDesign
        With ``band`` (f0, f1, n_freqs) and ``bounds`` of the run.

    Raises
    ------
    DesignInputError
        For refused band, bounds or checkpoint (before any DE generation); the message names the
        parameter and the allowed range.
    """
    if problem is None:
        prob = battery_problem(load, kind, params, band=band, n_freqs=n_freqs)
    else:
        prob = problem
        _problem_grid(prob, band, n_freqs)
    bounds_list = battery_bounds(prob.absorbers, bounds)
    evo = _run(prob, bounds_list, param_names(prob.absorbers), popsize=popsize, mutation=mutation,
               recombination=recombination, generations=generations, seed=seed, workers=workers,
               checkpoint=checkpoint, resume=resume, progress=progress)
    table = prob.absorbers_from_x(evo.x)
    paper = prob.evaluate(prob.x_from_absorbers(preset(PAPER_PRESET[load])))
    used = {a: {"f": bounds_list[2 * i], "zeta": bounds_list[2 * i + 1]} for i, a in enumerate(prob.absorbers)}
    return LinearDesign(absorbers={n: {"mass": a.mass, "f": a.f, "zeta": a.zeta} for n, a in table.items()},
                        objective=float(evo.fun), objective_uncontrolled=prob.uncontrolled_objective(),
                        objective_paper=paper, evolution=evo, kind=kind, load=load,
                        band=(float(prob.freqs[0]), float(prob.freqs[-1]), int(prob.freqs.size)), bounds=used)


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


__all__ = ["DesignInputError", "BATTERY_LOADS", "BOUND_KEYS", "PAPER_PRESET", "DE_DEFAULTS", "F_BOUNDS", "ZETA_BOUNDS",
           "battery_bounds", "check_bounds", "default_bounds", "read_bounds", "param_names", "LinearDesign",
           "check_resume", "battery_problem", "design_battery", "design_structure", "paper_table3"]
