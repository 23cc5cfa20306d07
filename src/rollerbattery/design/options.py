"""Settings of a Differential-Evolution design run, validated once for every design.

:class:`DEOptions` holds the settings of :func:`~rollerbattery.design.evolution.evolve` that a design
run exposes (population, generations, mutation F, crossover CR, seed, checkpoint and resume files). It
is frozen and validated on construction: a refused value raises
:class:`~rollerbattery.design.errors.DesignInputError` naming the parameter and its allowed range, e.g.
``popsize = 3: must be >= 5``. The linear designs
(:func:`~rollerbattery.design.linear.design_battery`, :func:`~rollerbattery.design.linear.design_structure`)
and the nonlinear design (:func:`~rollerbattery.design.nonlinear.design_nonlinear`) accept one as
``options=``; their keyword arguments ``popsize=``, ``generations=``, ... are laid over it
(:func:`resolve_options`).

The defaults are the paper's: population 25, F = 0.9 (docs/model.md, section "The Differential
Evolution"), CR = 0.9 (not in the paper), 350 generations for the linear design (Table 3) and 500 for
the nonlinear one (Table 6, Fig. 15), and our seed 1.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import DesignInputError

__all__ = ["DE_DEFAULTS", "LINEAR_GENERATIONS", "NONLINEAR_GENERATIONS", "CHECKPOINT_SUFFIXES", "MIN_POPSIZE",
           "DEOptions", "LINEAR_DE", "NONLINEAR_DE", "resolve_options"]

DE_DEFAULTS: dict[str, Any] = {"popsize": 25, "mutation": 0.9, "recombination": 0.9, "seed": 1}
"""The DE settings shared by both design stages: the paper's population (25 members) and mutation
F = 0.9, crossover CR = 0.9 and our seed."""

LINEAR_GENERATIONS = 350
"""Generations of the linear design (paper: "converges ... after only 350 iterations", Table 3)."""

NONLINEAR_GENERATIONS = 500
"""Generations of the nonlinear design (the paper's Fig. 15, Table 6)."""

CHECKPOINT_SUFFIXES: tuple[str, ...] = (".npz", ".json")
"""Allowed suffixes of a checkpoint file (see :mod:`rollerbattery.design.evolution`)."""

MIN_POPSIZE = 5
"""Smallest population: scipy's strategies draw up to five distinct members."""


def _is_integer(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _check_checkpoint(path: Path | None) -> None:
    if path is not None and path.suffix.lower() not in CHECKPOINT_SUFFIXES:
        raise DesignInputError(f"checkpoint = {path}: the file must end in {' or '.join(CHECKPOINT_SUFFIXES)}")


def _check_resume(path: Path | None) -> None:
    # an existing file that is not a checkpoint is refused when it is read (check_resume, evolve)
    if path is not None and not path.is_file():
        raise DesignInputError(f"resume = {path}: no such checkpoint file")


@dataclass(frozen=True)
class DEOptions:
    """Validated settings of a Differential-Evolution run.

    Parameters
    ----------
    popsize : int
        Total number of population members (not scipy's per-parameter multiplier), >= 5.
    generations : int
        Generations after the initial population, >= 0.
    mutation : float or (float, float)
        Differential weight F in (0, 2]; a pair (low, high) with 0 <= low < high <= 2 dithers F per
        generation (as scipy).
    recombination : float
        Crossover probability CR in [0, 1].
    seed : int
        Seed of the run's random generator, >= 0 (same seed, same design).
    checkpoint : str or Path, optional
        Checkpoint file, ``.npz`` or ``.json``, rewritten atomically every generation.
    resume : str or Path, optional
        An existing checkpoint file to continue from (a file that is not one is refused when it is
        read); checkpointing continues into it unless ``checkpoint`` is given.

    Raises
    ------
    DesignInputError
        For a value outside its allowed range; the message names the parameter, e.g.
        ``popsize = 3: must be >= 5``.
    """

    popsize: int = DE_DEFAULTS["popsize"]
    generations: int = LINEAR_GENERATIONS
    mutation: float | tuple[float, float] = DE_DEFAULTS["mutation"]
    recombination: float = DE_DEFAULTS["recombination"]
    seed: int = DE_DEFAULTS["seed"]
    checkpoint: Path | None = None
    resume: Path | None = None

    def __post_init__(self) -> None:
        for name in ("checkpoint", "resume"):
            v = getattr(self, name)
            if v is not None and not isinstance(v, Path):
                object.__setattr__(self, name, Path(v))
        g, n = self.generations, self.popsize
        if not _is_integer(g):
            raise DesignInputError(f"generations = {g!r}: must be an integer >= 0")
        if g < 0:
            raise DesignInputError(f"generations = {g}: must be >= 0")
        if not _is_integer(n):
            raise DesignInputError(f"popsize = {n!r}: must be an integer >= {MIN_POPSIZE}")
        if n < MIN_POPSIZE:
            raise DesignInputError(f"popsize = {n}: must be >= {MIN_POPSIZE}")
        m = self.mutation
        if isinstance(m, (tuple, list)):
            ok = (len(m) == 2 and all(isinstance(v, numbers.Real) and math.isfinite(v) for v in m)
                  and 0 <= m[0] < m[1] <= 2)
            if not ok:
                raise DesignInputError(f"mutation = {tuple(m)}: a dithering pair needs 0 <= low < high <= 2")
        elif not (isinstance(m, numbers.Real) and not isinstance(m, bool) and 0 < m <= 2):
            raise DesignInputError(f"mutation = {m}: allowed range (0, 2]")
        cr = self.recombination
        if not (isinstance(cr, numbers.Real) and not isinstance(cr, bool) and 0 <= cr <= 1):
            raise DesignInputError(f"recombination = {cr}: allowed range [0, 1]")
        s = self.seed
        if not (_is_integer(s) and s >= 0):
            raise DesignInputError(f"seed = {s!r}: must be an integer >= 0")
        _check_checkpoint(self.checkpoint)
        _check_resume(self.resume)

    def evolve_kwargs(self) -> dict[str, Any]:
        """Keyword arguments of :func:`~rollerbattery.design.evolution.evolve` for these settings.

        Returns
        -------
        dict
            ``popsize``, ``generations``, ``mutation``, ``recombination``, ``seed``, ``checkpoint``
            (the ``resume`` file when no checkpoint is given, so that a resumed run keeps checkpointing
            into it) and ``resume``.
        """
        return {"popsize": self.popsize, "generations": self.generations, "mutation": self.mutation,
                "recombination": self.recombination, "seed": self.seed,
                "checkpoint": self.checkpoint if self.checkpoint is not None else self.resume,
                "resume": self.resume}


LINEAR_DE = DEOptions(generations=LINEAR_GENERATIONS)
"""Default settings of the linear designs (paper Table 3)."""

NONLINEAR_DE = DEOptions(generations=NONLINEAR_GENERATIONS)
"""Default settings of the nonlinear design (paper Table 6)."""


def resolve_options(options: DEOptions | None = None, default: DEOptions = LINEAR_DE, **keywords: Any) -> DEOptions:
    """The settings of a run: ``options`` (or ``default``) with the keywords that are not None laid over it.

    Parameters
    ----------
    options : DEOptions, optional
        The caller's settings.
    default : DEOptions
        The stage's defaults (:data:`LINEAR_DE` or :data:`NONLINEAR_DE`), used without ``options``.
    **keywords
        Fields of :class:`DEOptions` (``popsize``, ``generations``, ``mutation``, ``recombination``,
        ``seed``, ``checkpoint``, ``resume``); ``None`` leaves the field as it is.

    Returns
    -------
    DEOptions

    Raises
    ------
    DesignInputError
        For a refused value (see :class:`DEOptions`).
    TypeError
        For an unknown keyword.
    """
    fields = {f.name for f in dataclasses.fields(DEOptions)}
    unknown = sorted(set(keywords) - fields)
    if unknown:
        raise TypeError(f"unknown DE options {', '.join(unknown)}; allowed: {', '.join(sorted(fields))}")
    base = default if options is None else options
    if not isinstance(base, DEOptions):
        raise TypeError(f"options must be a DEOptions, got {type(base).__name__}")
    changes = {k: v for k, v in keywords.items() if v is not None}
    return dataclasses.replace(base, **changes) if changes else base
