"""The design-problem protocol shared by every absorber design, and the DE run of such a problem.

A design problem maps a parameter vector x (shape (d,)) to an absorber table and a population X
(shape (m, d)) to objective values. Three classes implement it:

* :class:`~rollerbattery.design.objectives.LinearAbsorberProblem` -- the battery's linear design
  (Lambda, the paper's Eq. 8; x = [f_1, zeta_1, ...], Table 3);
* :class:`~rollerbattery.design.structure.StructureProblem` -- the linear design of any structure given
  in a TOML file;
* :class:`~rollerbattery.design.nonlinear.NonlinearObjective` -- the nonlinear design on the transit
  (Gamma, the paper's Eq. 9; x in log10 f, log10 zeta, xi_k, xi_d, log10 x per absorber, Table 6).

:func:`run_design` runs :func:`~rollerbattery.design.evolution.evolve` on any of them with validated
:class:`~rollerbattery.design.options.DEOptions`; :func:`check_resume` refuses a checkpoint written for
another problem.
"""

from __future__ import annotations

import math
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np

from .errors import DesignInputError
from .evolution import EvolutionResult, evolve, read_checkpoint
from .options import DEOptions

__all__ = ["DesignProblem", "check_resume", "run_design"]


@runtime_checkable
class DesignProblem(Protocol):
    """What a Differential-Evolution design needs of its problem.

    Attributes
    ----------
    bounds : array_like, shape (d, 2)
        (low, high) of each coordinate of x, in the problem's units (e.g. log10 f for the nonlinear
        design).
    names : sequence of str, length d
        Name of each coordinate of x (stored with the result and the checkpoints).

    Other Parameters
    ----------------
    *args, **kwargs
        None: a protocol is not instantiated (the ``__init__`` is ``typing.Protocol``'s); a class
        implements it by having these attributes and methods, without subclassing it.
    """

    bounds: Any
    names: Sequence[str]

    def evaluate_with_reasons(self, X) -> tuple[np.ndarray, list[str | None] | None]:
        """Objective of each row of a population, and why a row failed.

        Parameters
        ----------
        X : array_like, shape (m, d)
            One parameter vector per row.

        Returns
        -------
        values : ndarray, shape (m,)
            Objective per row; ``inf`` for a failed row (out of range, integration failure).
        reasons : list of (str or None) of length m, or None
            Why each failed row failed (None: no reason given).
        """
        ...

    def absorbers_from_x(self, x) -> dict[str, Any]:
        """The absorber table of one parameter vector.

        Parameters
        ----------
        x : array_like, shape (d,)
            Parameter vector.

        Returns
        -------
        dict
            {absorber name: absorber (an :class:`~rollerbattery.parameters.Absorber` or a dict with
            ``mass``, ``f``, ``zeta``)}.
        """
        ...


def check_resume(problem: DesignProblem, bounds, path) -> None:
    """Refuse a checkpoint written for another problem.

    Re-evaluates the best member of the checkpoint with ``problem`` and compares with its stored
    objective (the checkpoint's bounds and DE settings are checked by
    :func:`~rollerbattery.design.evolution.evolve` itself).

    Parameters
    ----------
    problem : DesignProblem
        The run's problem.
    bounds : array_like, shape (d, 2)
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
    u = np.asarray(state["population"][k], dtype=float)  # scipy's internal form, scaled to [0, 1]
    x = 0.5 * (sb[:, 0] + sb[:, 1]) + (u - 0.5) * np.abs(sb[:, 1] - sb[:, 0])
    v = float(problem.evaluate_with_reasons(x[None, :])[0][0])
    if not (math.isfinite(v) and abs(v - e[k]) <= 1e-9 * abs(e[k])):
        raise DesignInputError(f"cannot resume from {path}: it was written for another problem (its best member has "
                               f"objective {e[k]:.10g} there, {v:.10g} here); check the load, objective, band and "
                               "structure")


def run_design(problem: DesignProblem, options: DEOptions, *, bounds=None, workers=None, progress: bool = False,
               init: np.ndarray | None = None) -> EvolutionResult:
    """Minimize a design problem by Differential Evolution.

    Parameters
    ----------
    problem : DesignProblem
        The problem (its ``evaluate_with_reasons`` is the batched objective, its ``names`` the
        coordinates' names).
    options : DEOptions
        Validated DE settings; with ``options.resume`` the checkpoint is first checked against
        ``problem`` (:func:`check_resume`) and checkpointing continues into it unless
        ``options.checkpoint`` is given.
    bounds : array_like, shape (d, 2), optional
        Bounds of the run (default ``problem.bounds``).
    workers : None, int, map-like or dask Client
        Parallel evaluation of each generation (see :func:`~rollerbattery.design.evolution.evolve`).
    progress : bool
        Progress bar on stderr.
    init : array_like, shape (k, d), optional
        Warm-start rows placed in the initial population.

    Returns
    -------
    EvolutionResult

    Raises
    ------
    DesignInputError
        For a checkpoint of another problem or with other settings.
    """
    b = problem.bounds if bounds is None else bounds
    if options.resume is not None:
        check_resume(problem, b, options.resume)
    try:
        return evolve(problem.evaluate_with_reasons, b, progress=progress, names=problem.names, init=init,
                      workers=workers, **options.evolve_kwargs())
    except ValueError as exc:
        if str(exc).startswith("cannot resume"):
            raise DesignInputError(str(exc)) from None
        raise
