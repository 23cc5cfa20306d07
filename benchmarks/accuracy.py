"""Transit speed at equal accuracy: our integrator against what a user would pick, one tight reference.

Usage: python benchmarks/accuracy.py [--runs N] [--skip-numpy]
``benchmarks/run.py`` registers :func:`run` as ``accuracy``. One uncontrolled transit at v_T = 0.025
(and, for the errors, the paper's Table 3 nonsym and Table 6 designs):

* **Reference.** The same model integrated by ``scipy.integrate.solve_ivp`` DOP853 at rtol 1e-10,
  atol 1e-13, piecewise between the breakpoints of the transit (node passages and grip phases, where
  h'' jumps), on the compiled right-hand side; computed once per design and cached (npz) under
  ``$ROLLERBATTERY_CACHE/reference``. Errors are against it: ``*_peak_err`` is the largest relative
  error of the 15 peaks Max(|a|), ``*_gamma_err`` the relative error of Gamma (Eq. 9), both from the
  same sample times (20 per unit time).
* **Ours.** ``TransitBatch`` member kernel (integration, samples, Gamma, Mean, Max), default solver.
* **(a) naive:** ``solve_ivp`` RK45 on a plain NumPy right-hand side (``benchmarks/transit.py``).
* **(b) compiled:** ``solve_ivp`` RK45 and DOP853 on our compiled right-hand side
  (``TransitEquations.rhs``), over the whole window with ``t_eval``, as a user would call it.

Each configuration is timed as the median of ``runs`` runs, interleaved (ours, (b), (a) in turn). For
(b) the rtol at which its peak error equals ours is found by bisection on log10(rtol) (atol =
rtol * 1e-3), and timed there: ``baseline_compiled_matched_ms``; the headline
``speedup_vs_compiled_matched`` = that / ours. (a) uses the same algorithm on the same equations, so its
error at a tolerance is (b)'s: it is timed at scipy's default and at (b)'s matched rtol.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import statistics
import time
from pathlib import Path

import numpy as np

DESIGNS = ("none", "paper-linear-nonsym", "paper-nonlinear")
SPEED = 0.025
REF_RTOL, REF_ATOL = 1e-10, 1e-13


def _prepared(spec: str):
    """Parameters and the prepared transit (equations, sample times) of one design at v_T = 0.025."""
    from rollerbattery.parameters import Parameters
    from rollerbattery.transit.prepare import prepare

    p = Parameters().with_absorbers(spec)
    return p, prepare(p, SPEED)


def _metrics(eq, t: np.ndarray, Y: np.ndarray) -> tuple[np.ndarray, float]:
    """Max(|a|) of the 15 points and Gamma from states Y (n_samples, 2n) at times t."""
    from rollerbattery.model.system import POINTS
    from rollerbattery.transit.result import metrics

    n = eq.system.n
    names = list(eq.point_names)
    idx = [names.index(pt) for pt in POINTS]
    amag = np.empty((len(t), len(POINTS)))
    for k, (tt, y) in enumerate(zip(t, Y)):
        qdd = eq.accel(tt, y[:n], y[n:])
        amag[k] = np.linalg.norm(eq.points(tt, y[:n], y[n:], qdd)[idx, 2, :], axis=-1)
    _, mx, gamma = metrics(t, amag)
    return mx, gamma


def reference(spec: str) -> dict:
    """The tight reference of one design (cached): ``time``, ``max`` (15,), ``gamma``, ``nfev``, ``wall_s``."""
    from scipy.integrate import solve_ivp

    from rollerbattery.model.derive import cache_dir

    p, prep = _prepared(spec)
    eq = prep.equations
    key = hashlib.sha256(f"{p.model_dump_json()}|{SPEED}|{REF_RTOL}|{REF_ATOL}|DOP853|piecewise".encode()).hexdigest()[:16]
    path = Path(cache_dir()) / "reference" / f"transit_{spec}_{key}.npz"
    if path.is_file():
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    t_out = prep.t_out
    g = eq.rhs()
    n = eq.system.n
    bp = np.asarray(eq.breakpoints)
    y = np.zeros(2 * n)
    Y = np.empty((len(t_out), 2 * n))
    nfev = 0
    t0 = time.perf_counter()
    for j, (a, b) in enumerate(zip(bp[:-1], bp[1:])):
        last = j == len(bp) - 2
        sel = np.flatnonzero((t_out >= a) & ((t_out <= b) if last else (t_out < b)))
        sol = solve_ivp(g, (a, b), y, method="DOP853", rtol=REF_RTOL, atol=REF_ATOL, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"reference of {spec}: {sol.message} on [{a}, {b}]")
        nfev += sol.nfev
        if sel.size:
            Y[sel] = sol.sol(t_out[sel]).T
        y = sol.y[:, -1]
    wall = time.perf_counter() - t0
    mx, gamma = _metrics(eq, t_out, Y)
    out = {"time": t_out, "max": mx, "gamma": np.float64(gamma), "nfev": np.int64(nfev), "wall_s": np.float64(wall)}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, **out)
    os.replace(tmp, path)
    return out


def reference_check(spec: str = "none") -> dict:
    """How converged the reference is: the same design at rtol 1e-12, atol 1e-15 against the cached one."""
    global REF_RTOL, REF_ATOL
    r1 = reference(spec)
    saved = REF_RTOL, REF_ATOL
    REF_RTOL, REF_ATOL = 1e-12, 1e-15
    try:
        r2 = reference(spec)
    finally:
        REF_RTOL, REF_ATOL = saved
    return {"reference_check_peak_rel_diff": float(np.max(np.abs(r1["max"] / r2["max"] - 1))),
            "reference_check_gamma_rel_diff": float(abs(r1["gamma"] / r2["gamma"] - 1)),
            "reference_check_nfev": int(r2["nfev"])}


def _errors(mx: np.ndarray, gamma: float, ref: dict) -> tuple[float, float]:
    return float(np.max(np.abs(mx / ref["max"] - 1))), float(abs(gamma / float(ref["gamma"]) - 1))


def _solve_ivp_run(g, eq, t_out, method: str, rtol: float, atol: float):
    from scipy.integrate import solve_ivp

    n = eq.system.n
    t0 = time.perf_counter()
    sol = solve_ivp(g, (0.0, float(t_out[-1])), np.zeros(2 * n), method=method, rtol=rtol, atol=atol, t_eval=t_out)
    wall = time.perf_counter() - t0
    return sol, wall


def _baseline_error(eq, g, t_out, method, rtol, atol, ref) -> tuple[float, float, int, bool]:
    sol, _ = _solve_ivp_run(g, eq, t_out, method, rtol, atol)
    if not sol.success or sol.y.shape[1] != len(t_out):
        return math.inf, math.inf, int(sol.nfev), False
    mx, gamma = _metrics(eq, t_out, sol.y.T)
    pe, ge = _errors(mx, gamma, ref)
    return pe, ge, int(sol.nfev), True


def matched_rtol(error_at, target: float, lo: float = 1e-11, hi: float = 1e-2, iterations: int = 8) -> dict:
    """Largest rtol whose peak error is at most ``target``, by bisection in log10 rtol.

    Parameters
    ----------
    error_at : callable
        rtol -> (peak_err, gamma_err, nfev, ok) of a baseline solved at that rtol (and atol = 1e-3 rtol), e.g.
        :func:`_baseline_error`.
    target : float
        The peak error to match (ours).

    Returns
    -------
    dict
        ``rtol``, ``peak_err``, ``gamma_err``, ``nfev`` at the matched tolerance, and ``trials``
        (every (rtol, peak_err) tried).
    """
    trials = []
    best = None
    a, b = math.log10(lo), math.log10(hi)
    for _ in range(iterations):
        m = 0.5 * (a + b)
        r = 10.0 ** m
        pe, ge, nf, ok = error_at(r)
        trials.append((r, pe))
        if ok and pe <= target:
            best = {"rtol": r, "peak_err": pe, "gamma_err": ge, "nfev": nf}
            a = m
        else:
            b = m
    if best is None:
        r = lo
        pe, ge, nf, ok = error_at(r)
        trials.append((r, pe))
        best = {"rtol": r, "peak_err": pe, "gamma_err": ge, "nfev": nf}
    best["trials"] = trials
    return best


def run(runs: int = 5, skip_numpy: bool = False) -> dict:
    """Measure the figures listed in the module docstring.

    Parameters
    ----------
    runs : int
        Timed runs per configuration (the median is reported; at least 5 for the published figures).
    skip_numpy : bool
        Skip the naive baseline (a), about 15 s per run.

    Returns
    -------
    dict
        ``transit_peak_err``, ``transit_gamma_err`` (ours, uncontrolled) and per design
        ``accuracy_<design>_peak_err`` / ``_gamma_err``; ``accuracy_transit_ms`` (ours, median);
        ``baseline_compiled_transit_ms``, ``baseline_compiled_peak_err``, ``baseline_compiled_gamma_err``
        (RK45, compiled right-hand side, scipy's default rtol 1e-3, atol 1e-6); the same for DOP853
        (``baseline_compiled_dop853_*``); ``baseline_compiled_matched_rtol`` / ``_matched_ms`` /
        ``_matched_peak_err`` (RK45 at our peak error) and ``speedup_vs_compiled_matched``; for DOP853
        ``baseline_compiled_dop853_matched_*`` and ``speedup_vs_compiled_dop853_matched``; for (a)
        ``baseline_numpy_transit_ms`` / ``_peak_err`` (default tolerance) and
        ``baseline_numpy_matched_ms`` (at the RK45 matched rtol); ``reference_*`` (cost of the
        reference); ``accuracy_runs``.
    """
    from transit import numpy_rhs

    from rollerbattery.parameters import Parameters
    from rollerbattery.transit.batch import TransitBatch

    fig: dict = {"accuracy_runs": runs}
    refs = {d: reference(d) for d in DESIGNS}
    fig["reference_method"] = f"DOP853 rtol {REF_RTOL:g} atol {REF_ATOL:g}, piecewise between breakpoints"
    fig["reference_nfev"] = int(refs["none"]["nfev"])
    fig["reference_wall_s"] = float(refs["none"]["wall_s"])
    fig.update(reference_check())

    # ours: accuracy of every design, time of the uncontrolled one
    for d in DESIGNS:
        p = Parameters().with_absorbers(d)
        batch = TransitBatch(p, SPEED)
        X = batch.design_row(p.absorbers)[None] if p.absorbers else np.zeros((1, 0))
        r = batch.evaluate(X, threads=1)
        pe, ge = _errors(r.max[0], float(r.gamma[0]), refs[d])
        fig[f"accuracy_{d}_peak_err"], fig[f"accuracy_{d}_gamma_err"] = pe, ge
    fig["transit_peak_err"] = fig["accuracy_none_peak_err"]
    fig["transit_gamma_err"] = fig["accuracy_none_gamma_err"]
    ours = TransitBatch(Parameters().with_absorbers("none"), SPEED)
    X0 = np.zeros((1, 0))
    ours.evaluate(X0, threads=1)

    eq = _prepared("none")[1].equations
    t_out = refs["none"]["time"]
    g = eq.rhs()
    ref = refs["none"]
    target = fig["transit_peak_err"]
    for method, key in (("RK45", "baseline_compiled"), ("DOP853", "baseline_compiled_dop853")):
        pe, ge, nf, ok = _baseline_error(eq, g, t_out, method, 1e-3, 1e-6, ref)
        fig[f"{key}_peak_err"], fig[f"{key}_gamma_err"], fig[f"{key}_nfev"] = pe, ge, nf
        fig[f"{key}_success"] = ok
        m = matched_rtol(lambda r: _baseline_error(eq, g, t_out, method, r, 1e-3 * r, ref), target)
        fig[f"{key}_matched_rtol"] = m["rtol"]
        fig[f"{key}_matched_peak_err"] = m["peak_err"]
        fig[f"{key}_matched_gamma_err"] = m["gamma_err"]
        fig[f"{key}_matched_nfev"] = m["nfev"]
        fig[f"{key}_bisection"] = [[float(r), float(e)] for r, e in m["trials"]]

    gn = None if skip_numpy else numpy_rhs(eq)
    times: dict[str, list[float]] = {k: [] for k in ("ours", "rk45", "rk45_matched", "dop853", "dop853_matched",
                                                     "numpy", "numpy_matched")}
    for _ in range(runs):  # interleaved
        t0 = time.perf_counter()
        ours.evaluate(X0, threads=1)
        times["ours"].append(time.perf_counter() - t0)
        r_rk, r_dp = fig["baseline_compiled_matched_rtol"], fig["baseline_compiled_dop853_matched_rtol"]
        for label, method, rtol, atol in (("rk45", "RK45", 1e-3, 1e-6), ("rk45_matched", "RK45", r_rk, 1e-3 * r_rk),
                                          ("dop853", "DOP853", 1e-3, 1e-6),
                                          ("dop853_matched", "DOP853", r_dp, 1e-3 * r_dp)):
            times[label].append(_solve_ivp_run(g, eq, t_out, method, rtol, atol)[1])
        if gn is not None:
            times["numpy"].append(_solve_ivp_run(gn, eq, t_out, "RK45", 1e-3, 1e-6)[1])
            r = fig["baseline_compiled_matched_rtol"]
            times["numpy_matched"].append(_solve_ivp_run(gn, eq, t_out, "RK45", r, 1e-3 * r)[1])
    med = {k: 1e3 * statistics.median(v) for k, v in times.items() if v}
    fig["accuracy_transit_ms"] = med["ours"]
    fig["baseline_compiled_transit_ms"] = med["rk45"]
    fig["baseline_compiled_matched_ms"] = med["rk45_matched"]
    fig["baseline_compiled_dop853_transit_ms"] = med["dop853"]
    fig["baseline_compiled_dop853_matched_ms"] = med["dop853_matched"]
    fig["speedup_vs_compiled_matched"] = med["rk45_matched"] / med["ours"]
    fig["speedup_vs_compiled_dop853_matched"] = med["dop853_matched"] / med["ours"]
    if gn is not None:
        fig["baseline_numpy_transit_ms"] = med["numpy"]
        fig["baseline_numpy_peak_err"] = fig["baseline_compiled_peak_err"]
        fig["baseline_numpy_matched_ms"] = med["numpy_matched"]
        fig["speedup_vs_numpy_matched"] = med["numpy_matched"] / med["ours"]
    return fig


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--skip-numpy", action="store_true")
    ap.add_argument("--check-reference", action="store_true", help="only compare the reference with rtol 1e-12")
    a = ap.parse_args()
    print(json.dumps(reference_check() if a.check_reference else run(a.runs, a.skip_numpy), indent=1))
