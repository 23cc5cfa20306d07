"""Generic Differential-Evolution driver with batched evaluation, parallel workers and checkpoints.

The algorithm itself is scipy's (:class:`scipy.optimize._differentialevolution.DifferentialEvolutionSolver`,
stepped one generation at a time with ``next(solver)``); this module adds what a long design run
needs on top of it:

* ``popsize`` is the *total* number of population members (the paper uses 25), not scipy's
  per-parameter multiplier. The initial population is a Latin hypercube of exactly ``popsize``
  points drawn from the seeded generator and handed to scipy as ``init``.
* The objective is batched: it maps an array ``X`` of shape ``(m, d)`` to ``m`` values. Each
  generation is one batch (scipy's ``vectorized=True``, ``updating='deferred'``), which can be split
  over a process pool, a ``map``-like callable, a :class:`concurrent.futures.Executor` or a
  ``dask.distributed`` client. The split never changes the result.
* Failed candidates (``inf`` or ``nan``; ``nan`` is treated as ``inf``) are penalized, not fatal;
  the objective may return ``(values, reasons)`` and the reasons are kept in the result.
* Every generation is checkpointed atomically (``.npz`` without pickles, or ``.json``) with the full
  solver state, including the random generator, so that a killed run resumed with ``resume=`` ends
  bit-identically to an uninterrupted one.

Checkpoint format. A ``.npz`` checkpoint holds the arrays ``population`` (the solver's internal
form, scaled to [0, 1] per parameter), ``population_energies``, ``history``, ``bounds`` (d, 2),
``sample_index`` (scipy's shuffled sampling index, part of the random state) and two 0-d string
arrays: ``rng_state`` (``numpy.random.Generator.bit_generator.state`` as JSON) and ``meta`` (JSON:
format, generation, nfev, settings, names, failures, wall time). A ``.json`` checkpoint holds the
same keys in one JSON object. Both read with :func:`read_checkpoint` (``np.load(...,
allow_pickle=False)`` for ``.npz``).

This module depends on private scipy API: the ``DifferentialEvolutionSolver`` class and its
attributes ``population``, ``population_energies``, ``random_number_generator``,
``_random_population_index``, ``_calculate_population_energies``, ``_promote_lowest_energy``,
``_scale_parameters`` and ``converged()`` (checked against scipy 1.17).
"""

from __future__ import annotations

import concurrent.futures
import functools
import inspect
import json
import math
import numbers
import os
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from scipy.optimize._differentialevolution import DifferentialEvolutionSolver
from scipy.stats import qmc

from .options import CHECKPOINT_SUFFIXES, DEOptions

__all__ = ["CHECKPOINT_FORMAT", "EvolutionResult", "check_workers", "evolve", "read_checkpoint", "write_checkpoint"]

CHECKPOINT_FORMAT = "rollerbattery.design.evolution/1"
_SETTINGS = ("popsize", "mutation", "recombination", "strategy", "seed")


def check_workers(workers) -> None:
    """Refuse a ``workers`` argument of :func:`evolve` that names no way of evaluating a batch.

    Parameters
    ----------
    workers : None, int, map-like or executor
        ``None``, an int >= 1 or -1 (one process per CPU), a callable ``map(func, iterable)`` or an
        object with a ``.map`` method (an executor, a pool, a ``dask.distributed.Client``).

    Raises
    ------
    ValueError
        For an int other than -1 below 1, e.g. ``workers = 0: must be >= 1 or -1 (one process per CPU)``.
    TypeError
        For anything else that is neither an int nor map-like.
    """
    if workers is None or hasattr(workers, "map") or (callable(workers) and not isinstance(workers, numbers.Integral)):
        return
    if isinstance(workers, numbers.Integral) and not isinstance(workers, bool):
        if int(workers) >= 1 or int(workers) == -1:
            return
        raise ValueError(f"workers = {workers}: must be >= 1 or -1 (one process per CPU)")
    raise TypeError(f"workers = {workers!r}: must be None, an int, a map-like callable or an object with a "
                    f".map method; got {type(workers).__name__}")


# --------------------------------------------------------------------------------------------
# result


def _finite_or_none(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class EvolutionResult:
    """Result of :func:`evolve`.

    Attributes
    ----------
    x : ndarray, shape (d,)
        Best parameter vector found.
    fun : float
        Objective value at ``x``.
    history : ndarray, shape (generations + 1,)
        Best objective value after each generation; ``history[0]`` is the best of the initial
        population. Polishing (``polish=True``) is not part of the history.
    nfev : int
        Number of objective evaluations (population members evaluated, plus any polishing
        evaluations); ``popsize * (generations + 1)`` for an unpolished run.
    generations : int
        Number of generations completed (fewer than requested if ``tol`` stopped the run).
    population : ndarray, shape (popsize, d)
        Final population in parameter units, best member first.
    population_energies : ndarray, shape (popsize,)
        Objective values of ``population`` (``inf`` for penalized failures).
    failures : list of dict
        One record per failed (non-finite) evaluation: ``generation`` (0 = initial population;
        ``"polish"`` for the polishing step), ``member`` (row of that generation's batch, i.e. the
        population index), ``reason`` (the objective's, or ``"objective returned nan"`` /
        ``"objective returned inf"``) and ``x``.
    wall_s : float
        Wall-clock time, s, summed over a run and its resumptions.
    names : tuple of str or None
        Parameter names, if given.
    """

    x: np.ndarray
    fun: float
    history: np.ndarray
    nfev: int
    generations: int
    population: np.ndarray
    population_energies: np.ndarray
    failures: list[dict[str, Any]] = field(default_factory=list)
    wall_s: float = 0.0
    names: tuple[str, ...] | None = None

    @property
    def n_failures(self) -> int:
        return len(self.failures)

    def normalized_history(self) -> np.ndarray:
        """Best objective per generation divided by that of the initial population (paper Fig. 14)."""
        return self.history / self.history[0]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict of all fields; non-finite numbers become ``None``."""
        d: dict[str, Any] = {
            "x": [float(v) for v in self.x],
            "fun": _finite_or_none(self.fun),
            "history": [_finite_or_none(v) for v in self.history],
            "normalized_history": [_finite_or_none(v) for v in self.normalized_history()],
            "nfev": int(self.nfev),
            "generations": int(self.generations),
            "population": [[float(v) for v in row] for row in self.population],
            "population_energies": [_finite_or_none(v) for v in self.population_energies],
            "failures": [dict(f) for f in self.failures],
            "wall_s": float(self.wall_s),
            "names": None if self.names is None else list(self.names),
        }
        if self.names is not None:
            d["x_by_name"] = {n: float(v) for n, v in zip(self.names, self.x)}
        return d


# --------------------------------------------------------------------------------------------
# batched evaluation


def _evaluate_chunk(objective: Callable, X: np.ndarray) -> tuple[np.ndarray, list[str | None] | None]:
    """Call ``objective`` on one chunk; normalize to ``(values (m,), reasons or None)``.

    Module level so that it pickles (process pools, dask).
    """
    X = np.asarray(X, dtype=float)
    m = X.shape[0]
    out = objective(X)
    reasons = None
    if (isinstance(out, tuple) and len(out) == 2
            and (out[1] is None or isinstance(out[1], (list, tuple)))):
        out, reasons = out
    values = np.asarray(out, dtype=float)
    if values.shape != (m,):
        if values.size != m:
            raise ValueError(f"objective returned {values.size} values for a batch of {m} candidates "
                             f"(shape {values.shape}); expected shape ({m},)")
        values = values.reshape(m)
    if reasons is not None:
        reasons = [None if r is None else str(r) for r in reasons]
        if len(reasons) != m:
            raise ValueError(f"objective returned {len(reasons)} reasons for a batch of {m} candidates")
    return values, reasons


def _resolve(r):
    """Result of a future (dask or concurrent.futures), or ``r`` itself."""
    if isinstance(r, tuple):
        return r
    res = getattr(r, "result", None)
    return res() if callable(res) else r


class _Evaluator:
    """The batched function handed to scipy (``vectorized=True``: receives ``x`` of shape (d, S)).

    Splits the batch into chunks, evaluates them through the configured map, concatenates in
    order, turns ``nan`` into ``inf`` and records failures and the evaluation count.
    """

    def __init__(self, objective, workers, failures: list[dict[str, Any]]):
        self.objective = objective
        self.failures = failures
        self.generation = 0
        self.nfev = 0
        self.batch_sizes: list[int] = []
        self._pool = None
        self._n_chunks = 1
        self._map = None
        check_workers(workers)
        if workers is None or (isinstance(workers, (int, np.integer)) and not isinstance(workers, bool)
                               and int(workers) == 1):
            self._map = None
        elif isinstance(workers, (int, np.integer)) and not isinstance(workers, bool):
            n = int(workers)
            if n == -1:
                n = os.cpu_count() or 1
            self._n_chunks = n
            if n > 1:
                self._pool = concurrent.futures.ProcessPoolExecutor(max_workers=n)
                self._map = self._map_executor(self._pool)
        elif hasattr(workers, "map"):
            self._n_chunks = None  # one chunk per member
            self._map = self._map_executor(workers)
        else:  # a map-like callable (check_workers refused anything else)
            self._n_chunks = None
            self._map = lambda func, chunks: [_resolve(r) for r in workers(func, chunks)]

    @staticmethod
    def _map_executor(ex):
        def _map(func, chunks):
            out = ex.map(func, chunks)
            gather = getattr(ex, "gather", None)  # dask.distributed.Client
            if callable(gather):
                out = gather(out)
            return [_resolve(r) for r in out]
        return _map

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        """Values of the rows of ``X`` (m, d), failures penalized as ``inf``."""
        X = np.ascontiguousarray(X, dtype=float)
        m = X.shape[0]
        if self._map is None:
            values, reasons = _evaluate_chunk(self.objective, X)
        else:
            if self._n_chunks is None:
                chunks = [X[i:i + 1] for i in range(m)]
            else:
                chunks = [c for c in np.array_split(X, min(self._n_chunks, m)) if len(c)]
            parts = self._map(functools.partial(_evaluate_chunk, self.objective), chunks)
            if len(parts) != len(chunks):
                raise RuntimeError(f"the workers map returned {len(parts)} results for {len(chunks)} chunks")
            values = np.concatenate([np.asarray(p[0], dtype=float) for p in parts])
            if all(p[1] is None for p in parts):
                reasons = None
            else:
                reasons = []
                for p in parts:
                    reasons.extend(p[1] if p[1] is not None else [None] * len(p[0]))
        self.nfev += m
        self.batch_sizes.append(m)
        bad = ~np.isfinite(values)  # nan, +inf (and -inf) are penalized failures
        gen = self.generation if isinstance(self.generation, str) else int(self.generation)
        for i in np.flatnonzero(bad):
            v = values[i]
            reason = reasons[i] if reasons is not None and reasons[i] is not None else None
            if reason is None:
                reason = "objective returned nan" if np.isnan(v) else f"objective returned {v}"
            self.failures.append({"generation": gen, "member": int(i),
                                  "reason": reason, "x": [float(t) for t in X[i]]})
        values = np.where(bad, np.inf, values)
        return values

    def __call__(self, xT: np.ndarray) -> np.ndarray:
        # scipy's vectorized mode passes (d, S)
        return self.evaluate(np.asarray(xT).T)


# --------------------------------------------------------------------------------------------
# checkpoints


def _json_setting(v):
    if isinstance(v, (tuple, list, np.ndarray)):
        return [float(t) for t in v]
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.floating,)):
        return float(v)
    return v


def _atomic_write(path: Path, write: Callable) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:  # make the rename durable
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass


def _checkpoint_kind(path) -> str:
    suffix = Path(path).suffix.lower()
    if suffix not in CHECKPOINT_SUFFIXES:
        raise ValueError(f"checkpoint path must end in .npz or .json, got {str(path)!r}")
    return suffix[1:]


def write_checkpoint(path, state: dict[str, Any]) -> None:
    """Write a checkpoint ``state`` (as returned by :func:`read_checkpoint`) atomically.

    Parameters
    ----------
    path : str or Path
        Ends in ``.npz`` (numpy arrays, JSON strings, no pickles) or ``.json``.
    state : dict
        Keys ``population``, ``population_energies``, ``history``, ``bounds``, ``sample_index``
        (arrays), ``rng_state`` (JSON str) and ``meta`` (dict).
    """
    kind = _checkpoint_kind(path)
    arrays = {k: np.asarray(state[k]) for k in
              ("population", "population_energies", "history", "bounds", "sample_index")}
    meta = json.dumps(state["meta"])
    if kind == "npz":
        def write(f):
            np.savez(f, rng_state=np.array(state["rng_state"]), meta=np.array(meta), **arrays)
    else:
        doc = {k: v.tolist() for k, v in arrays.items()}
        doc["rng_state"] = state["rng_state"]
        doc["meta"] = state["meta"]

        def write(f):
            f.write(json.dumps(doc).encode())
    _atomic_write(Path(path), write)


def read_checkpoint(path) -> dict[str, Any]:
    """Read a checkpoint written by :func:`evolve`.

    Parameters
    ----------
    path : str or Path
        ``.npz`` (read with ``allow_pickle=False``) or ``.json``.

    Returns
    -------
    dict
        ``population`` (scaled to [0, 1], shape (popsize, d)), ``population_energies``,
        ``history``, ``bounds`` (d, 2), ``sample_index``, ``rng_state`` (JSON str) and ``meta``
        (dict with ``generation``, ``nfev``, ``settings``, ``names``, ``failures``, ``wall_s``).
    """
    kind = _checkpoint_kind(path)
    if kind == "npz":
        with np.load(path, allow_pickle=False) as z:
            state = {k: z[k] for k in z.files}
        state["rng_state"] = str(state["rng_state"][()])
        state["meta"] = json.loads(str(state["meta"][()]))
    else:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        state = {k: np.asarray(doc[k], dtype=float) for k in
                 ("population", "population_energies", "history", "bounds")}
        state["sample_index"] = np.asarray(doc["sample_index"], dtype=np.int64)
        state["rng_state"] = doc["rng_state"]
        state["meta"] = doc["meta"]
    if state["meta"].get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not an evolution checkpoint (format {state['meta'].get('format')!r})")
    return state


# --------------------------------------------------------------------------------------------
# driver


def _make_solver(evaluator, bounds, init, rng, strategy, mutation, recombination, tol):
    kwargs = dict(strategy=strategy, maxiter=np.iinfo(np.int32).max, tol=tol, mutation=mutation,
                  recombination=recombination, polish=False, init=init, updating="deferred",
                  workers=1, vectorized=True, disp=False)
    params = inspect.signature(DifferentialEvolutionSolver.__init__).parameters
    kwargs["rng" if "rng" in params else "seed"] = rng
    return DifferentialEvolutionSolver(evaluator, bounds, **kwargs)


def _lhs(d: int, n: int, rng: np.random.Generator) -> np.ndarray:
    try:
        sampler = qmc.LatinHypercube(d, rng=rng)
    except TypeError:  # scipy < 1.15
        sampler = qmc.LatinHypercube(d, seed=rng)
    return sampler.random(n)


def evolve(objective: Callable, bounds: Sequence[tuple[float, float]], *, popsize: int = 25,
           mutation: float | tuple[float, float] = 0.9, recombination: float = 0.9,
           generations: int = 350, seed: int = 0, strategy: str = "best1bin", workers=None,
           checkpoint=None, resume=None, progress: bool = False, tol: float = 0.0,
           polish: bool = False, names: Sequence[str] | None = None,
           init: np.ndarray | None = None) -> EvolutionResult:
    """Minimize a batched objective by Differential Evolution (scipy's solver, one generation at a time).

    Parameters
    ----------
    objective : callable
        ``objective(X) -> values`` with ``X`` of shape (m, d) and ``values`` of shape (m,). A failed
        candidate may be ``inf`` or ``nan`` (treated as ``inf``, i.e. never selected over a finite
        one). It may instead return ``(values, reasons)`` with ``reasons`` a list of str or None per
        row; the reasons of non-finite rows are recorded in :attr:`EvolutionResult.failures`.
        Must be picklable if ``workers`` is an int > 1 (or a map that crosses processes). Its value
        for a row must not depend on the other rows of the batch.
    bounds : sequence of (low, high)
        One pair per parameter.
    popsize : int, default 25
        Total number of population members (not scipy's per-parameter multiplier); at least 5.
        ``popsize``, ``mutation``, ``recombination``, ``generations``, ``seed``, ``checkpoint`` and
        ``resume`` are validated by :class:`~rollerbattery.design.options.DEOptions`.
    mutation : float or (float, float), default 0.9
        Differential weight F; a pair dithers F per generation, as in scipy.
    recombination : float, default 0.9
        Crossover probability CR.
    generations : int, default 350
        Number of generations after the initial population (the objective is called
        ``generations + 1`` times with the whole population).
    seed : int, default 0
        Seeds one :class:`numpy.random.Generator` that draws the Latin-hypercube initial population
        and then drives scipy's mutation and crossover.
    strategy : str, default "best1bin"
        Any scipy strategy name.
    workers : None, int, map-like or executor, optional
        ``None`` (or 1): the objective gets the whole batch in-process. An int N > 1: the batch is
        split into N contiguous chunks evaluated in a :class:`~concurrent.futures.ProcessPoolExecutor`
        (-1: one per CPU). A callable ``map(func, iterable)`` (e.g. builtin ``map``) or an object with
        a ``.map(func, iterable)`` method (a :class:`~concurrent.futures.Executor`, a
        ``multiprocessing`` pool, a ``dask.distributed.Client`` -- whose futures are gathered): one
        chunk per member. Chunks are concatenated in order, so the result does not depend on
        ``workers``.
    checkpoint : str or Path, optional
        ``.npz`` or ``.json`` file rewritten atomically after every generation (including 0).
    resume : str or Path, optional
        Checkpoint to continue from. Bounds and the settings ``popsize``, ``mutation``,
        ``recombination``, ``strategy`` and ``seed`` must match it (``ValueError`` otherwise);
        ``generations`` may be larger than the checkpoint's. The resumed run ends bit-identical to
        an uninterrupted one. Pass the same path as ``checkpoint`` to keep checkpointing into it.
    progress : bool, default False
        Show a rich progress bar (generation, best objective, ETA) on stderr.
    tol : float, default 0.0
        If > 0, stop early once scipy's convergence test holds
        (std(energies) <= tol * |mean(energies)|; never while a member is ``inf``).
        0 runs all ``generations``.
    polish : bool, default False
        Finish with L-BFGS-B from the best member, within the bounds; kept only if it improves.
    names : sequence of str, optional
        Parameter names, stored in the result and checkpoint.
    init : array_like, shape (k, d), optional
        Warm start: these k <= popsize rows (parameter units, clipped into the bounds) replace the
        first k members of the seeded Latin-hypercube population; the random stream is the same
        as without them. A digest of the rows is part of the settings a resume must match.

    Returns
    -------
    EvolutionResult

    Raises
    ------
    ValueError
        Bad arguments (:class:`~rollerbattery.design.errors.DesignInputError` for the DE settings, naming
        the parameter and its range), an incompatible resume file, or an objective returning the wrong
        shape.
    RuntimeError
        If every member of the initial population fails.
    """
    t0 = time.perf_counter()
    b = np.asarray(bounds, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] < 1:
        raise ValueError(f"bounds must be a sequence of (low, high) pairs; got shape {b.shape}")
    if not np.all(np.isfinite(b)) or np.any(b[:, 0] > b[:, 1]):
        raise ValueError("bounds must be finite with low <= high")
    d = b.shape[0]
    DEOptions(popsize=popsize, generations=generations, mutation=mutation, recombination=recombination,
              seed=seed, checkpoint=checkpoint, resume=resume)  # raises DesignInputError naming the parameter
    check_workers(workers)
    popsize = int(popsize)
    if not isinstance(strategy, str):
        raise TypeError("strategy must be one of scipy's strategy names (a str)")
    generations = int(generations)
    if names is not None:
        names = tuple(str(n) for n in names)
        if len(names) != d:
            raise ValueError(f"{len(names)} names for {d} parameters")
    settings = {"popsize": popsize, "mutation": _json_setting(mutation),
                "recombination": _json_setting(recombination), "strategy": strategy,
                "seed": _json_setting(seed)}
    init_rows = None
    if init is not None:
        init_rows = np.atleast_2d(np.asarray(init, dtype=float))
        if init_rows.ndim != 2 or init_rows.shape[1] != d or not 1 <= init_rows.shape[0] <= popsize:
            raise ValueError(f"init must have shape (k, {d}) with 1 <= k <= popsize = {popsize}; "
                             f"got {init_rows.shape}")
        if not np.all(np.isfinite(init_rows)):
            raise ValueError("init rows must be finite")
        init_rows = np.clip(init_rows, b[:, 0], b[:, 1])
        import hashlib

        settings["init"] = hashlib.sha256(np.ascontiguousarray(init_rows).tobytes()).hexdigest()[:16]

    state = None
    if resume is not None:
        state = read_checkpoint(resume)
        _check_compatible(resume, state, b, settings)

    failures: list[dict[str, Any]] = list(state["meta"]["failures"]) if state else []
    evaluator = _Evaluator(objective, workers, failures)
    bar = None
    try:
        rng = np.random.default_rng(seed)
        init = b[:, 0] + _lhs(d, popsize, rng) * (b[:, 1] - b[:, 0])
        if init_rows is not None:
            init[:len(init_rows)] = init_rows
        solver = _make_solver(evaluator, b, init, rng, strategy, mutation, recombination, tol)
        if solver.num_population_members != popsize:  # pragma: no cover - scipy contract
            raise RuntimeError("scipy did not take the explicit initial population")

        if state is None:
            gen = 0
            wall_prev = 0.0
            evaluator.generation = 0
            solver.population_energies = solver._calculate_population_energies(solver.population)
            if np.all(np.isinf(solver.population_energies)):
                why = sorted({f["reason"] for f in failures})[:5]
                raise RuntimeError(f"all {popsize} members of the initial population failed "
                                   f"(reasons: {why}); check the objective and the bounds")
            solver._promote_lowest_energy()
            history = [float(solver.population_energies[0])]
        else:
            gen = int(state["meta"]["generation"])
            wall_prev = float(state["meta"]["wall_s"])
            evaluator.nfev = int(state["meta"]["nfev"])
            solver.population = np.array(state["population"], dtype=float)
            solver.population_energies = np.array(state["population_energies"], dtype=float)
            solver._random_population_index = np.array(state["sample_index"], dtype=np.int64)
            rng.bit_generator.state = json.loads(state["rng_state"])
            history = [float(v) for v in state["history"]]
            if solver.population.shape != (popsize, d) or len(history) != gen + 1:
                raise ValueError(f"{resume}: inconsistent checkpoint (population {solver.population.shape}, "
                                 f"{len(history)} history entries for generation {gen})")

        def save():
            if checkpoint is None:
                return
            meta = {"format": CHECKPOINT_FORMAT, "generation": gen, "nfev": evaluator.nfev,
                    "settings": settings, "names": None if names is None else list(names),
                    "failures": failures, "wall_s": wall_prev + time.perf_counter() - t0,
                    "scipy_version": _scipy_version()}
            write_checkpoint(checkpoint, {
                "population": solver.population, "population_energies": solver.population_energies,
                "history": np.asarray(history, dtype=float), "bounds": b,
                "sample_index": solver._random_population_index,
                "rng_state": json.dumps(rng.bit_generator.state), "meta": meta})

        save()

        if progress:
            bar = _progress_bar()
            task = bar.add_task("evolution", total=generations, completed=min(gen, generations),
                                best=history[-1])
            bar.start()

        while gen < generations:
            if tol > 0 and solver.converged():
                break
            evaluator.generation = gen + 1
            next(solver)
            gen += 1
            history.append(float(solver.population_energies[0]))
            save()
            if bar is not None:
                bar.update(task, completed=gen, best=history[-1])

        x = np.array(solver.x, dtype=float)
        fun = float(solver.population_energies[0])
        if polish:
            x, fun = _polish(evaluator, x, fun, b)
        return EvolutionResult(
            x=x, fun=fun, history=np.asarray(history, dtype=float), nfev=int(evaluator.nfev),
            generations=gen, population=np.array(solver._scale_parameters(solver.population), dtype=float),
            population_energies=np.array(solver.population_energies, dtype=float),
            failures=list(failures), wall_s=wall_prev + time.perf_counter() - t0, names=names)
    finally:
        if bar is not None:
            bar.stop()
        evaluator.close()


def _check_compatible(path, state, bounds, settings) -> None:
    saved = state["meta"]["settings"]
    diffs = []
    sb = np.asarray(state["bounds"], dtype=float)
    if sb.shape != bounds.shape or not np.array_equal(sb, bounds):
        diffs.append(f"bounds (checkpoint {sb.tolist()}, requested {bounds.tolist()})")
    for k in _SETTINGS + tuple(sorted({"init"} & (set(saved) | set(settings)))):
        if saved.get(k) != settings.get(k):
            diffs.append(f"{k} (checkpoint {saved.get(k)!r}, requested {settings[k]!r})")
    if diffs:
        raise ValueError(f"cannot resume from {path}: it was written with different settings: "
                         + "; ".join(diffs))


def _polish(evaluator: _Evaluator, x: np.ndarray, fun: float, bounds: np.ndarray):
    from scipy.optimize import minimize

    evaluator.generation = "polish"

    def f(z):
        return float(evaluator.evaluate(np.atleast_2d(z))[0])

    try:
        res = minimize(f, x, method="L-BFGS-B", bounds=[tuple(r) for r in bounds])
    except (ValueError, FloatingPointError):
        return x, fun
    if np.isfinite(res.fun) and res.fun < fun:
        return np.clip(np.asarray(res.x, dtype=float), bounds[:, 0], bounds[:, 1]), float(res.fun)
    return x, fun


def _progress_bar():
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)

    return Progress(TextColumn("[bold]DE[/] generation"), MofNCompleteColumn(), BarColumn(),
                    TextColumn("best {task.fields[best]:.6g}"), TimeElapsedColumn(), TextColumn("ETA"),
                    TimeRemainingColumn(), console=Console(file=sys.stderr))


def _scipy_version() -> str:
    import scipy

    return scipy.__version__
