"""Vehicle transit: our compiled integrator beside the naive baseline, in one run.

Usage: python benchmarks/transit.py [--skip-baseline]
``benchmarks/run.py`` registers :func:`run` as ``transit``. Figures:

* ``compile_s``: a fresh process with an empty cache, the paper's battery: the package ships the derivation of
  its generated module (docs/model.md, "Where the mechanics live"), so this is numba's compilation of the element
  functions, kernels and integrator, and one transit (the symbolic derivation a battery of another topology
  adds: ``compile_8r_s`` of the ``scaling`` benchmark); ``warm_start_s``: a fresh
  process with the cache filled (what every later command pays); ``cache_mb``: the cache's size.
* ``transit_ms``: one warm uncontrolled transit at v_T = 0.025 on one core, the batch member kernel
  (integration, 20 samples per unit time, accelerations of the 15 points, Gamma, Mean/Max);
  best of 20. ``transit_result_ms``: the same through :func:`simulate_transit` with the full
  :class:`TransitResult` (strokes, forces, cabin angles).
* ``baseline_transit_ms``: ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-9) with a plain
  NumPy right-hand side of the same model: the generated element functions run as Python
  (``.py_func``), dense assembly and ``numpy.linalg.solve``; one run. ``speedup`` = baseline /
  ``transit_ms``.
* ``batch25_s``: 25 nonlinear designs (the paper's Table 6 design perturbed by +/-10 %) through
  :class:`TransitBatch` on all cores; best of 3.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

COLD = """
import time
t0 = time.perf_counter()
from rollerbattery.parameters import Parameters
from rollerbattery.transit.simulate import simulate_transit
r = simulate_transit(Parameters(), absorbers="none")
assert r.ok
print(time.perf_counter() - t0)
"""


def _fresh_process(cache: str) -> float:
    env = dict(os.environ, ROLLERBATTERY_CACHE=cache, NUMBA_CACHE_DIR=os.path.join(cache, "numba"))
    out = subprocess.run([sys.executable, "-c", COLD], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def numpy_rhs(equations):
    """A plain NumPy y' = g(t, y) of the transit equations (no numba): the baseline's right-hand side."""
    gen = equations.kernels
    sysm = equations.system
    be, ve = gen.battery_eval.py_func, gen.vehicle_eval.py_func
    A = sysm.A_battery
    n = sysm.n
    M_lin, K_lin, D = sysm.M_lin, sysm.K_lin, sysm.D
    pb, pv = sysm.p_battery, sysm.p_vehicle
    iu, iw = sysm.index("u_cab"), sysm.index("w_cab")
    nodes = sysm.nodes
    v = equations.speed
    nu = A.shape[0]

    def g(t, y):
        q, qd = y[:n], y[n:]
        h, hd, hdd = equations.grip(t)
        u, ud = A @ q, A @ qd
        Mu = np.zeros((nu, nu))
        fu = np.zeros(nu)
        be(u, ud, h, hd, hdd, pb, Mu, fu)
        M = A.T @ Mu @ A + M_lin
        F = -A.T @ fu - K_lin @ q - D * qd
        e = equations.segment(t)
        Av = np.zeros((4, n))
        for k, node in ((0, e), (1, e + 1)):
            if equations.node_dof[node] >= 0:
                Av[k, equations.node_dof[node]] = 1.0
        Av[2, iu] = Av[3, iw] = 1.0
        he = nodes[e + 1] - nodes[e]
        xT = nodes[0] + v * t
        w = np.array([(nodes[e + 1] - xT) / he, (xT - nodes[e]) / he])
        wd = np.array([-v / he, v / he])
        Mv = np.zeros((4, 4))
        fv = np.zeros(4)
        ve(Av @ q, Av @ qd, w, wd, np.zeros(2), pv, Mv, fv)
        M += Av.T @ Mv @ Av
        F -= Av.T @ fv
        return np.concatenate([qd, np.linalg.solve(M, F)])

    return g


def table6_batch(batch, size: int = 25) -> np.ndarray:
    """The designs of ``batch25_s``: the paper's Table 6 design (the absorbers of ``batch``) with every parameter
    scaled by a factor uniform in [0.9, 1.1] (seed 0), the exponents xi_k, xi_d kept inside (-1, 1); shape
    (size, n_parameters)."""
    row = batch.design_row(batch.prep.system.params.absorbers)
    rng = np.random.default_rng(0)
    X = np.repeat(row[None], size, axis=0) * (1 + 0.1 * rng.uniform(-1, 1, (size, row.size)))
    X[:, 2::5] = np.clip(X[:, 2::5], -0.99, 0.99)
    X[:, 3::5] = np.clip(X[:, 3::5], -0.99, 0.99)
    return X


def run(skip_baseline: bool = False) -> dict:
    """Measure the figures listed in the module docstring.

    Parameters
    ----------
    skip_baseline : bool
        Skip the slow solve_ivp baseline.

    Returns
    -------
    dict
    """
    from scipy.integrate import solve_ivp

    from rollerbattery.model.derive import cache_dir
    from rollerbattery.model.system import System
    from rollerbattery.model.transit_equations import TransitEquations
    from rollerbattery.parameters import Parameters
    from rollerbattery.transit.batch import TransitBatch
    from rollerbattery.transit.simulate import simulate_transit

    fig: dict = {}
    tmp = tempfile.mkdtemp(prefix="rb-cold-")
    try:
        fig["compile_s"] = _fresh_process(tmp)
        fig["warm_start_s"] = _fresh_process(tmp)
        fig["cache_mb"] = sum(f.stat().st_size for f in Path(tmp).rglob("*") if f.is_file()) / 1e6
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    fig["cache_dir"] = str(cache_dir())

    p = Parameters()
    bare = TransitBatch(p.with_absorbers("none"))
    X0 = np.zeros((1, 0))
    bare.evaluate(X0, threads=1)
    ts = []
    for _ in range(20):
        t0 = time.perf_counter()
        r = bare.evaluate(X0, threads=1)
        ts.append(time.perf_counter() - t0)
    fig["transit_ms"] = 1e3 * min(ts)
    fig["transit_ms_median"] = 1e3 * float(np.median(ts))
    fig["transit_nfev"] = int(r.nfev[0])
    fig["transit_gamma"] = float(r.gamma[0])
    ts = []
    for _ in range(5):
        t0 = time.perf_counter()
        res = simulate_transit(p, absorbers="none")
        ts.append(time.perf_counter() - t0)
    fig["transit_result_ms"] = 1e3 * min(ts)
    fig["transit_steps"] = res.counts["n_accepted"]

    nl = TransitBatch(p.with_absorbers("paper-nonlinear"))
    X = table6_batch(nl)
    nl.evaluate(X[:2])
    ts = []
    for _ in range(3):
        b = nl.evaluate(X)
        ts.append(b.wall_s)
    fig["batch25_s"] = min(ts)
    fig["batch25_failed"] = int((b.status != 0).sum())
    fig["batch_threads"] = os.cpu_count()

    if not skip_baseline:
        eq = TransitEquations(System(p.with_absorbers("none"), vehicle=True))
        g = numpy_rhs(eq)
        n = eq.system.n
        t0 = time.perf_counter()
        sol = solve_ivp(g, (0.0, eq.grip.duration), np.zeros(2 * n), method="RK45", rtol=1e-6, atol=1e-9,
                        t_eval=res.time)
        fig["baseline_transit_ms"] = 1e3 * (time.perf_counter() - t0)
        fig["baseline_nfev"] = int(sol.nfev)
        fig["baseline_success"] = bool(sol.success)
        # same answer? accelerations of the 15 points at the samples
        from rollerbattery.model.system import POINTS

        names = eq.point_names
        idx = [names.index(pt) for pt in POINTS]
        amax = np.zeros(len(POINTS))
        for tt, y in zip(sol.t, sol.y.T):
            qdd = eq.accel(tt, y[:n], y[n:])
            amax = np.maximum(amax, np.linalg.norm(eq.points(tt, y[:n], y[n:], qdd)[idx, 2, :], axis=-1))
        fig["baseline_max_rel_diff"] = float(np.abs(amax / res.max - 1).max())
        fig["speedup"] = fig["baseline_transit_ms"] / fig["transit_ms"]
    return fig


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-baseline", action="store_true")
    a = ap.parse_args()
    print(json.dumps(run(a.skip_baseline), indent=1))
