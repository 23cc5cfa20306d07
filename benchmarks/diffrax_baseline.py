"""Baseline (c) of "Speed at equal accuracy": diffrax (JAX, CPU) with ``jit``, and ``vmap`` for the batch of 25.

Usage: python benchmarks/diffrax_baseline.py [--runs N]
``benchmarks/run.py`` registers :func:`run` as ``diffrax``. Optional: it needs ``pip install "jax[cpu]" diffrax``
(not a dependency of the package); without them it returns ``diffrax_available: false`` and the reason.

The right-hand side is the same model as the solve_ivp baselines of ``benchmarks/accuracy.py``, assembled as the
NumPy one of ``benchmarks/transit.py``: the generated element functions (``battery_eval``, ``vehicle_eval``) run
unchanged, their ``math`` calls resolved to ``jax.numpy`` and their output arrays recorded, so JAX traces the
model's own expressions; the grip separations are the grip law's exact cubic on each breakpoint interval (taken
from the compiled law), selected by ``searchsorted``. ``diffrax_rhs_max_rel_diff`` is its largest difference from
the compiled right-hand side (``TransitEquations.rhs``) at random states and times. Solved over the whole window
with ``SaveAt(ts=samples)``, as the (b) baselines (a user's call: no breakpoints given), explicit Tsit5 with
diffrax's PID controller (atol = 1e-3 rtol), float64, on the uncontrolled transit at v_T = 0.025; errors against
the tight reference of ``benchmarks/accuracy.py`` (the largest relative error of the 15 peaks, and Γ's).

* ``diffrax_compile_s``: the first call (tracing and XLA compilation), once;
* ``diffrax_transit_ms``, ``diffrax_peak_err``, ``diffrax_gamma_err``, ``diffrax_steps``: at rtol 1e-3 (scipy's
  default; diffrax has none), median of ``runs``;
* ``diffrax_matched_rtol`` and ``diffrax_matched_ms`` (median of ``runs``), ``diffrax_matched_peak_err``: at the
  largest rtol whose peak error is at most ours (the 8-step bisection of ``benchmarks/accuracy.py``);
* ``speedup_vs_diffrax_matched``: diffrax_matched_ms / ours (the batch member kernel, median of ``runs``, timed in
  the same run, interleaved);
* ``diffrax_batch25_s``: the 25 designs of ``batch25_s`` (Table 6 ± 10 %) as one ``vmap`` of the solve at the
  matched rtol, median of 3, against ``diffrax_ours_batch25_s`` (our batch, 2 threads, median of 3, same run).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import types
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accuracy  # noqa: E402  (the reference, metrics, errors and bisection of the (a), (b) baselines)
import transit as transit_bench  # noqa: E402  (the designs of batch25_s)

RATIO_DEFAULT_RTOL = 1e-3


class _Recorder:
    """Stands for an output array of a generated element function: records ``out[i, j] = value`` (reads give 0
    where nothing was written, as the zeroed arrays the compiled callers pass)."""

    def __init__(self, shape):
        self.shape = shape
        self.values = {}

    def __setitem__(self, key, value):
        if any(isinstance(k, slice) for k in (key if isinstance(key, tuple) else (key,))):
            if not (isinstance(value, float) and value == 0.0):  # the generated code only clears with slices
                raise TypeError(f"unexpected slice assignment {key!r} = {value!r}")
            self.values.clear()
            return
        self.values[key] = value

    def __getitem__(self, key):
        return self.values.get(key, 0.0)

    def array(self, jnp):
        idx = np.ndindex(*self.shape)
        flat = [jnp.asarray(self.values.get(k if len(self.shape) > 1 else k[0], 0.0)) for k in idx]
        return jnp.stack(flat).reshape(self.shape)


def _jax_element(dispatcher, jnp, shapes):
    """The generated element function ``dispatcher`` traced by JAX: (u, ud, w, wd, wdd, p) -> (M, f)."""
    shim = types.SimpleNamespace(cos=jnp.cos, sin=jnp.sin, exp=jnp.exp, sqrt=jnp.sqrt, pi=math.pi)
    py = dispatcher.py_func
    g = dict(py.__globals__, math=shim)
    fn = types.FunctionType(py.__code__, g, py.__name__, py.__defaults__, py.__closure__)

    def call(u, ud, w, wd, wdd, p):
        M, f = _Recorder(shapes[0]), _Recorder(shapes[1])
        fn(u, ud, w, wd, wdd, p, M, f)
        return M.array(jnp), f.array(jnp)

    return call


def _grip_cubics(eq, bp):
    """Per breakpoint interval k: its midpoint tm[k] and the exact cubic of each roller's separation about it,
    C[k] = (h, h', h'', h''') at tm (the law is cubic within each interval; the third derivative from h'' at the
    quarter points)."""
    K = len(bp) - 1
    nr = eq.grip.arrival.size
    tm = 0.5 * (bp[:-1] + bp[1:])
    C = np.zeros((K, 4, nr))
    for k in range(K):
        a, b = bp[k], bp[k + 1]
        h, hd, hdd = eq.grip(tm[k])
        t1, t2 = a + 0.25 * (b - a), a + 0.75 * (b - a)
        j = (eq.grip(t2)[2] - eq.grip(t1)[2]) / (t2 - t1)
        C[k] = h, hd, hdd, j
    return tm, C


def jax_rhs(eq):
    """The transit's y' = g(t, y, pb) in JAX (module docstring) and its constant data."""
    import jax.numpy as jnp

    sysm = eq.system
    gen = eq.kernels
    A = np.asarray(sysm.A_battery, dtype=float)
    nu, n = A.shape
    be = _jax_element(gen.battery_eval, jnp, ((nu, nu), (nu,)))
    ve = _jax_element(gen.vehicle_eval, jnp, ((4, 4), (4,)))
    bp = np.asarray(eq.breakpoints, dtype=float)
    tm, C = _grip_cubics(eq, bp)
    nodes = np.asarray(sysm.nodes, dtype=float)
    iu, iw = sysm.index("u_cab"), sysm.index("w_cab")
    segs = np.array([eq.segment(t) for t in tm])
    Av = np.zeros((len(tm), 4, n))
    for k, e in enumerate(segs):
        for r, node in ((0, e), (1, e + 1)):
            if eq.node_dof[node] >= 0:
                Av[k, r, eq.node_dof[node]] = 1.0
        Av[k, 2, iu] = Av[k, 3, iw] = 1.0
    he = nodes[segs + 1] - nodes[segs]
    xa, xb = nodes[segs], nodes[segs + 1]
    v = float(eq.speed)
    cj = {name: jnp.asarray(x) for name, x in dict(A=A, M_lin=sysm.M_lin, K_lin=sysm.K_lin, D=sysm.D, pv=sysm.p_vehicle,
                                                     bp=bp, tm=tm, C=C, Av=Av, he=he, xa=xa, xb=xb).items()}
    x0 = float(nodes[0])

    def g(t, y, pb):
        k = jnp.clip(jnp.searchsorted(cj["bp"], t, side="right") - 1, 0, len(tm) - 1)
        s = t - cj["tm"][k]
        c = cj["C"][k]
        h = c[0] + s * (c[1] + s * (c[2] / 2 + s * c[3] / 6))
        hd = c[1] + s * (c[2] + s * c[3] / 2)
        hdd = c[2] + s * c[3]
        q, qd = y[:n], y[n:]
        Mu, fu = be(cj["A"] @ q, cj["A"] @ qd, h, hd, hdd, pb)
        M = cj["A"].T @ Mu @ cj["A"] + cj["M_lin"]
        F = -cj["A"].T @ fu - cj["K_lin"] @ q - cj["D"] * qd
        av = cj["Av"][k]
        xT = x0 + v * t
        w = jnp.stack([(cj["xb"][k] - xT) / cj["he"][k], (xT - cj["xa"][k]) / cj["he"][k]])
        wd = jnp.stack([-v / cj["he"][k], v / cj["he"][k]])
        Mv, fv = ve(av @ q, av @ qd, w, wd, jnp.zeros(2), cj["pv"])
        M = M + av.T @ Mv @ av
        F = F - av.T @ fv
        return jnp.concatenate([qd, jnp.linalg.solve(M, F)])

    return g


def rhs_rel_diff(eq, g=None, samples: int = 20, seed: int = 0) -> float:
    """Largest difference of the JAX right-hand side ``g`` (default :func:`jax_rhs`) from the compiled one
    (``TransitEquations.rhs``), relative to the compiled one's largest entry, at ``samples`` random times in the
    window and states of size 1e-3 (x64 must be enabled)."""
    import jax
    import jax.numpy as jnp

    gj = jax.jit(jax_rhs(eq) if g is None else g)
    gc = eq.rhs()
    pb = jnp.asarray(eq.system.p_battery)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        t = rng.uniform(0.0, eq.grip.duration)
        y = 1e-3 * rng.standard_normal(2 * eq.system.n)
        a, b = np.asarray(gj(t, jnp.asarray(y), pb)), gc(t, y)
        worst = max(worst, float(np.max(np.abs(a - b)) / np.max(np.abs(b))))
    return worst


def _solver(g, t_out, n, max_steps=1_000_000):
    """jit-compiled solve(pb, rtol) -> (ys (n_samples, 2n), steps, result code), Tsit5 + PID over the window."""
    import diffrax
    import equinox as eqx
    import jax
    import jax.numpy as jnp

    ts = jnp.asarray(t_out)
    term = diffrax.ODETerm(lambda t, y, pb: g(t, y, pb))

    @eqx.filter_jit
    def solve(pb, rtol):
        sol = diffrax.diffeqsolve(term, diffrax.Tsit5(), 0.0, float(t_out[-1]), None, jnp.zeros(2 * n), pb,
                                  saveat=diffrax.SaveAt(ts=ts),
                                  stepsize_controller=diffrax.PIDController(rtol=rtol, atol=1e-3 * rtol),
                                  max_steps=max_steps, throw=False)
        return sol.ys, sol.stats["num_steps"], jnp.where(sol.result == diffrax.RESULTS.successful, 0, 1)

    def run(pb, rtol):
        ys, steps, res = solve(pb, jnp.asarray(rtol))
        ys = jax.block_until_ready(ys)
        return np.asarray(ys), int(steps), int(res)

    return solve, run


def run(runs: int = 5) -> dict:
    """Measure the figures listed in the module docstring.

    Parameters
    ----------
    runs : int
        Timed runs per configuration (the median is reported).

    Returns
    -------
    dict
    """
    try:
        import diffrax  # noqa: F401
        import jax
    except ImportError as exc:
        return {"diffrax_available": False, "diffrax_reason": f"{exc} (pip install 'jax[cpu]' diffrax)"}
    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    from rollerbattery.transit.batch import TransitBatch

    fig: dict = {"diffrax_available": True, "diffrax_version": __import__("diffrax").__version__,
                 "jax_version": jax.__version__}
    p, prep = accuracy._prepared("none")
    eq = prep.equations
    t_out = prep.t_out
    n = eq.system.n
    ref = accuracy.reference("none")
    g = jax_rhs(eq)
    pb0 = jnp.asarray(eq.system.p_battery)

    worst = rhs_rel_diff(eq, g)  # the same model
    fig["diffrax_rhs_max_rel_diff"] = worst
    if not worst < 1e-9:
        raise RuntimeError(f"the JAX right-hand side differs from the compiled one by {worst:.3g}")

    solve, solve_np = _solver(g, t_out, n)
    t0 = time.perf_counter()
    solve_np(pb0, RATIO_DEFAULT_RTOL)
    fig["diffrax_compile_s"] = time.perf_counter() - t0

    def errors(rtol):
        """(peak_err, gamma_err, steps, ok) at rtol, as ``accuracy._baseline_error``."""
        ys, steps, res = solve_np(pb0, rtol)
        if res != 0 or not np.isfinite(ys).all():
            return math.inf, math.inf, steps, False
        mx, gamma = accuracy._metrics(eq, t_out, ys)
        pe, ge = accuracy._errors(mx, gamma, ref)
        return pe, ge, steps, True

    pe, ge, steps, ok = errors(RATIO_DEFAULT_RTOL)
    fig.update(diffrax_peak_err=pe, diffrax_gamma_err=ge, diffrax_steps=steps, diffrax_success=ok)

    # ours, as in benchmarks/accuracy.py: the batch member kernel on one thread
    bare = TransitBatch(p, accuracy.SPEED)
    X0 = np.zeros((1, 0))
    r = bare.evaluate(X0, threads=1)
    target = accuracy._errors(r.max[0], float(r.gamma[0]), ref)[0]
    fig["diffrax_ours_peak_err"] = target

    m = accuracy.matched_rtol(errors, target)  # the bisection of the (b) baselines
    rtol_m = m["rtol"]
    fig.update(diffrax_matched_rtol=rtol_m, diffrax_matched_peak_err=m["peak_err"],
               diffrax_matched_gamma_err=m["gamma_err"], diffrax_matched_steps=m["nfev"],
               diffrax_bisection=[[float(r), float(e)] for r, e in m["trials"]])

    t_def, t_m, t_ours = [], [], []
    for _ in range(runs):  # interleaved
        t0 = time.perf_counter()
        solve_np(pb0, RATIO_DEFAULT_RTOL)
        t_def.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        solve_np(pb0, rtol_m)
        t_m.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        bare.evaluate(X0, threads=1)
        t_ours.append(time.perf_counter() - t0)
    fig["diffrax_transit_ms"] = 1e3 * float(np.median(t_def))
    fig["diffrax_matched_ms"] = 1e3 * float(np.median(t_m))
    fig["diffrax_ours_transit_ms"] = 1e3 * float(np.median(t_ours))
    fig["speedup_vs_diffrax_matched"] = fig["diffrax_matched_ms"] / fig["diffrax_ours_transit_ms"]

    # the batch of 25 (Table 6 +/- 10 %), as benchmarks/transit.py's batch25_s
    nl = TransitBatch(p.with_absorbers("paper-nonlinear"))
    X = transit_bench.table6_batch(nl)
    P, reasons = nl.parameter_vectors(X)
    fig["diffrax_batch25_invalid"] = sum(r_ is not None for r_ in reasons)
    eqn = nl.prep.equations
    gn = jax_rhs(eqn)
    solve_n, _ = _solver(gn, nl.prep.t_out, eqn.system.n)
    vsolve = jax.jit(jax.vmap(lambda pb, rt: solve_n(pb, rt), in_axes=(0, None)))
    Pj = jnp.asarray(P)
    t0 = time.perf_counter()
    out = vsolve(Pj, jnp.asarray(rtol_m))
    jax.block_until_ready(out[0])
    fig["diffrax_batch25_compile_s"] = time.perf_counter() - t0
    fig["diffrax_batch25_failed"] = int(np.count_nonzero(np.asarray(out[2]) != 0))
    tb, to = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        jax.block_until_ready(vsolve(Pj, jnp.asarray(rtol_m))[0])
        tb.append(time.perf_counter() - t0)
        to.append(nl.evaluate(X).wall_s)
    fig["diffrax_batch25_s"] = float(np.median(tb))
    fig["diffrax_ours_batch25_s"] = float(np.median(to))
    fig["speedup_vs_diffrax_batch25"] = fig["diffrax_batch25_s"] / fig["diffrax_ours_batch25_s"]
    return fig


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    print(json.dumps(run(a.runs), indent=1))
