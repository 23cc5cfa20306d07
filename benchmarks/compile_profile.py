"""Where the cold compile goes: numba's compile events of the first transit in a fresh process.

Usage: python benchmarks/compile_profile.py
``benchmarks/run.py`` registers :func:`run` as ``compile_profile``. The process of ``compile_s`` (the ``transit``
benchmark: an empty cache, the paper's battery, one uncontrolled ``simulate_transit``) run again with a listener on
numba's ``numba:compile`` events (``numba.core.event``), which numba emits for every function it compiles, nested
inside the compile of the function that calls it. Figures:

* ``compile_profile_wall_s``: the first transit's wall time, imports excluded;
* ``compile_profile_compile_s``: the sum of the outermost compile events (what numba spent compiling);
* ``compile_profile_functions``: per compiled function (``module:name``; the generated modules by their role,
  ``integrator`` and ``elements``), ``inclusive_s`` (its compile event, the callees it compiled included) and
  ``outermost`` (whether it was compiled from Python, not as a callee), the largest first.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time
from numba.core import event as ev
stack, rec = [], []
class Listener(ev.Listener):
    def on_start(self, event):
        stack.append(time.perf_counter())
    def on_end(self, event):
        t0 = stack.pop()
        d = event.data.get("dispatcher") if isinstance(event.data, dict) else None
        f = getattr(d, "py_func", None)
        rec.append([getattr(f, "__module__", "?"), getattr(f, "__qualname__", str(d)), len(stack) == 0,
                    time.perf_counter() - t0])
ev.register("numba:compile", Listener())
from rollerbattery.parameters import Parameters
from rollerbattery.transit.simulate import simulate_transit
t0 = time.perf_counter()
r = simulate_transit(Parameters(), absorbers="none")
wall = time.perf_counter() - t0
assert r.ok
print(json.dumps({"wall": wall, "events": rec}))
"""


def _role(module: str) -> str:
    """The generated modules' names carry the model's hash: name them by their role."""
    if re.match(r"rollerbattery_integrator_[0-9a-f]+", module):
        return "integrator"
    if re.match(r"rollerbattery_generated_[0-9a-f]+", module):
        return "elements"
    return module


def run() -> dict:
    """Measure the figures listed in the module docstring.

    Returns
    -------
    dict
    """
    with tempfile.TemporaryDirectory(prefix="rb-compile-") as tmp:
        env = dict(os.environ, ROLLERBATTERY_CACHE=tmp, NUMBA_CACHE_DIR=os.path.join(tmp, "numba"))
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"compile_profile: the cold transit failed (exit {out.returncode}):\n{out.stderr[-2000:]}")
    doc = json.loads(out.stdout.strip().splitlines()[-1])
    return {"compile_profile_wall_s": doc["wall"], **aggregate(doc["events"])}


def aggregate(events: list) -> dict:
    """``compile_profile_compile_s`` and ``compile_profile_functions`` of compile events.

    Parameters
    ----------
    events : list of [module, name, outermost, seconds]
        One per compile event, as the child process records them.
    """
    agg: dict[str, dict] = {}
    for module, name, outermost, dt in events:
        key = f"{_role(module)}:{name}"
        row = agg.setdefault(key, {"function": key, "inclusive_s": 0.0, "outermost": False})
        row["inclusive_s"] += dt
        row["outermost"] = row["outermost"] or outermost
    rows = sorted(agg.values(), key=lambda r: -r["inclusive_s"])
    return {"compile_profile_compile_s": sum(dt for _, _, outer, dt in events if outer),
            "compile_profile_functions": rows}


if __name__ == "__main__":
    print(json.dumps(run(), indent=1))
