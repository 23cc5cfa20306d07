"""From kinematics and energies to equations of motion, linearization and compiled code.

For an :class:`~rollerbattery.model.elements.Element` with Lagrangian L = T - V,
T = 1/2 sum m |dr/dt|^2 and dr/dt = (dr/du) u' + (dr/dw) w', Lagrange's equations read

    M(u, w) u'' + f(u, u', w, w', w'') = 0,
    M = d2L/du'2,
    f = (dp/du) u' + (dp/dw) w' + (dp/dw') w'' - dL/du - Q,   p = dL/du'.

Alongside these the module derives the energy function E = u'.p - L with the explicit time
derivative of L (dE/dt = -dL/dt|explicit + u'.Q), the positions, velocities and accelerations of
the named points, and the linearization (M0, G0 = df/du', K0 = df/du, B0 = df/dw) at
u = u' = w = 0. Everything is generated into one Python module of numba-compiled functions
(``*_eval``, ``*_energy``, ``*_points``, ``*_forces``) plus numpy functions for the linearization; the module
is cached on disk, keyed by a hash of the element definitions, so the symbolic work runs once.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.util
import inspect
import os
import py_compile
import sys
import tempfile
from pathlib import Path
from types import ModuleType

from typing import TYPE_CHECKING

from . import contracts as _contracts
from . import elements as _elements

if TYPE_CHECKING:  # sympy is imported where the derivation runs: loading a cached model never needs it
    import sympy as sp

GENERATOR_VERSION = "5"


# -- symbolic derivation -----------------------------------------------------------------------
def lagrangian(el: _elements.Element) -> tuple[sp.Expr, sp.Expr]:
    """Kinetic and potential energy (T, V) of an element.

    Parameters
    ----------
    el : Element
        the element
    """
    import sympy as sp

    u, ud, w, wd = el.coords, el.rates, el.inputs, el.input_rates
    T = sp.Integer(0)
    for m, r in el.masses:
        v = r.jacobian(u) * sp.Matrix(ud) + (r.jacobian(w) * sp.Matrix(wd) if w else sp.zeros(2, 1))
        T += sp.Rational(1, 2) * m * (v.T * v)[0]
    for J, angle in el.inertias:  # rotational inertia of a rigid body about its hinge
        T += sp.Rational(1, 2) * J * sum(sp.diff(angle, a) * b for a, b in zip(u, ud)) ** 2
    return T, el.V


def equations(el: _elements.Element) -> dict[str, sp.Matrix | sp.Expr]:
    """Mass matrix, force vector, energy function and explicit-time power of an element.

    Parameters
    ----------
    el : Element
        the element
    """
    import sympy as sp

    u, ud, w, wd, wdd = el.coords, el.rates, el.inputs, el.input_rates, el.input_accels
    T, V = lagrangian(el)
    L = T - V
    p = sp.Matrix([sp.diff(L, s) for s in ud])
    M = p.jacobian(ud)
    f = p.jacobian(u) * sp.Matrix(ud) - sp.Matrix([sp.diff(L, s) for s in u]) - el.Q
    Lt = sp.Integer(0)
    if w:
        f += p.jacobian(w) * sp.Matrix(wd) + p.jacobian(wd) * sp.Matrix(wdd)
        Lt = sum(sp.diff(L, a) * b for a, b in zip(w, wd)) + sum(sp.diff(L, a) * b for a, b in zip(wd, wdd))
    E = (sp.Matrix(ud).T * p)[0] - L
    Pnc = (sp.Matrix(ud).T * el.Q)[0]
    return {"M": M, "f": f, "E": E, "Lt": Lt, "Pnc": Pnc, "T": T, "V": V}


def point_kinematics(el: _elements.Element) -> dict[str, tuple[sp.Matrix, sp.Matrix, sp.Matrix]]:
    """Position, velocity and acceleration of each named point, as 2-vectors.

    Parameters
    ----------
    el : Element
        the element
    """
    import sympy as sp

    u, ud, w, wd, wdd = el.coords, el.rates, el.inputs, el.input_rates, el.input_accels
    udd = [sp.Symbol(f"{s.name}_dd", real=True) for s in u]

    def ddt(expr: sp.Matrix) -> sp.Matrix:
        out = expr.jacobian(u) * sp.Matrix(ud) + expr.jacobian(ud) * sp.Matrix(udd)
        if w:
            out += expr.jacobian(w) * sp.Matrix(wd) + expr.jacobian(wd) * sp.Matrix(wdd)
        return out

    out = {}
    for name, r in el.points.items():
        v = ddt(r)
        out[name] = (r, v, ddt(v))
    return out


def linearization(el: _elements.Element, eqs: dict) -> dict[str, sp.Matrix]:
    """M0, G0 = df/du', K0 = df/du, B0 = df/dw at u = u' = w = w' = w'' = 0, and point Jacobians.

    T is a quadratic form in the velocities (u', w'), so at rest with w' = w'' = 0 every kinetic
    term of df/du, df/du' and df/dw vanishes: K0 = d2V/du2 - dQ/du, G0 = -dQ/du',
    B0 = d2V/du dw. (The tests check these against finite differences of the full f.)

    Parameters
    ----------
    el : Element
        the element
    eqs : dict
        its equations, from :func:`equations`
    """
    import sympy as sp

    u, ud = el.coords, el.rates
    zero = {s: 0 for s in list(u) + list(ud) + el.inputs + el.input_rates + el.input_accels}
    V, Q = eqs["V"], el.Q
    gradV = sp.Matrix([sp.diff(V, s) for s in u])
    M0 = eqs["M"].xreplace(zero)
    K0 = (gradV.jacobian(u) - Q.jacobian(u)).xreplace(zero)
    G0 = (-Q.jacobian(ud)).xreplace(zero)
    B0 = gradV.jacobian(el.inputs).xreplace(zero) if el.inputs else sp.zeros(len(u), 0)
    J0 = {name: r.jacobian(u).xreplace(zero) for name, r in el.points.items()}
    return {"M0": M0, "G0": G0, "K0": K0, "B0": B0, "J0": J0}


# -- code generation --------------------------------------------------------------------------
def _printer():
    """The code printer of the generated module: sympy's Python printer with small integer powers as products."""
    from sympy.printing.pycode import PythonCodePrinter

    class _Printer(PythonCodePrinter):
        def __init__(self) -> None:
            super().__init__({"fully_qualified_modules": True, "standard": "python3"})

        def _print_Pow(self, expr, rational=False):  # small integer powers as products: faster in numba
            b, e = expr.as_base_exp()
            if e.is_Integer and 1 < int(e) <= 4:
                s = self._print(b)
                s = s if b.is_Symbol else f"({s})"
                return "(" + "*".join([s] * int(e)) + ")"
            if e.is_Integer and -4 <= int(e) < 0:
                return f"1.0/({self._print(b ** (-e))})"
            return super()._print_Pow(expr, rational=rational)

    return _Printer()


def _emit(lines: list[str], outputs: list[tuple[str, sp.Expr]], indent: str = "    ") -> None:
    import sympy as sp

    printer = _printer()
    exprs = [e for _, e in outputs]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_x"), optimizations="basic")
    for s, e in reps:
        lines.append(f"{indent}{s} = {printer.doprint(e)}")
    for (target, _), e in zip(outputs, reduced):
        lines.append(f"{indent}{target} = {printer.doprint(e)}")


def _unpack(lines: list[str], names: list[sp.Symbol], array: str) -> None:
    for i, s in enumerate(names):
        lines.append(f"    {s.name} = {array}[{i}]")


def _generate_element(el: _elements.Element) -> str:
    import sympy as sp

    eqs = equations(el)
    kin = point_kinematics(el)
    lin = linearization(el, eqs)
    n = len(el.coords)
    L: list[str] = []
    args = "u, ud, w, wd, wdd, p"

    def head(fn: str, extra: str = "") -> None:
        L.append("")
        # _nrt=False: the element functions only read and write the arrays they are given, so they are compiled
        # without reference counting (an atomic increment and decrement per array argument at every call)
        L.append("@numba.njit(cache=True, fastmath=False, _nrt=False)")
        L.append(f"def {el.name}_{fn}({args}{extra}):")
        _unpack(L, el.coords, "u")
        _unpack(L, el.rates, "ud")
        _unpack(L, el.inputs, "w")
        _unpack(L, el.input_rates, "wd")
        _unpack(L, el.input_accels, "wdd")
        _unpack(L, el.params, "p")

    # mass matrix and forces: M u'' + f = 0
    head("eval", ", M, f")
    outs = []
    for i in range(n):
        for j in range(i, n):
            if eqs["M"][i, j] != 0:
                outs.append((f"M[{i}, {j}]", eqs["M"][i, j]))
    for i in range(n):
        outs.append((f"f[{i}]", eqs["f"][i]))
    L.append("    M[:, :] = 0.0")
    _emit(L, outs)
    L.append(f"    for i in range({n}):")
    L.append(f"        for j in range(i + 1, {n}):")
    L.append("            M[j, i] = M[i, j]")

    head("energy")
    _emit(L, [("E", eqs["E"]), ("Lt", eqs["Lt"]), ("Pnc", eqs["Pnc"]), ("T", eqs["T"]), ("V", eqs["V"])])
    L.append("    return E, Lt, Pnc, T, V")

    udd = [sp.Symbol(f"{s.name}_dd", real=True) for s in el.coords]
    head("points", ", udd, out")
    _unpack(L, udd, "udd")
    outs = []
    for k, (name, (r, v, a)) in enumerate(kin.items()):
        for c in range(2):
            outs += [(f"out[{k}, 0, {c}]", r[c]), (f"out[{k}, 1, {c}]", v[c]), (f"out[{k}, 2, {c}]", a[c])]
    _emit(L, outs)

    if el.forces:
        head("forces", ", out")
        _emit(L, [(f"out[{k}]", e) for k, e in enumerate(el.forces.values())])

    if el.contacts:  # contact stretches e_i and their gradients de_i/du (unilateral contact)
        head("contact", ", e, G")
        outs = []
        for i, ex in enumerate(el.contacts.values()):
            outs.append((f"e[{i}]", ex))
            outs += [(f"G[{i}, {j}]", sp.diff(ex, s)) for j, s in enumerate(el.coords) if sp.diff(ex, s) != 0]
        L.append("    G[:, :] = 0.0")
        _emit(L, outs)

    # linearization (numpy; evaluated once per parameter set)
    L.append("")
    L.append(f"def {el.name}_linear(p):")
    _unpack(L, el.params, "p")
    npts = len(el.points)
    nw = len(el.inputs)
    L.append(f"    M0 = np.zeros(({n}, {n})); G0 = np.zeros(({n}, {n})); K0 = np.zeros(({n}, {n}))")
    L.append(f"    B0 = np.zeros(({n}, {nw})); J0 = np.zeros(({npts}, 2, {n}))")
    outs = []
    for name in ("M0", "G0", "K0"):
        mat = lin[name]
        outs += [(f"{name}[{i}, {j}]", mat[i, j]) for i in range(n) for j in range(n) if mat[i, j] != 0]
    outs += [(f"B0[{i}, {j}]", lin["B0"][i, j]) for i in range(n) for j in range(nw) if lin["B0"][i, j] != 0]
    for k, J in enumerate(lin["J0"].values()):
        outs += [(f"J0[{k}, {c}, {j}]", J[c, j]) for c in range(2) for j in range(n) if J[c, j] != 0]
    _emit(L, outs)
    L.append("    return M0, G0, K0, B0, J0")

    L.append("")
    L.append(f"{el.name.upper()}_COORDS = {tuple(s.name for s in el.coords)!r}")
    L.append(f"{el.name.upper()}_INPUTS = {tuple(s.name for s in el.inputs)!r}")
    L.append(f"{el.name.upper()}_PARAMS = {tuple(s.name for s in el.params)!r}")
    L.append(f"{el.name.upper()}_POINTS = {tuple(el.points)!r}")
    L.append(f"{el.name.upper()}_FORCES = {tuple(el.forces)!r}")
    L.append(f"{el.name.upper()}_CONTACTS = {tuple(el.contacts)!r}")
    return "\n".join(L)


def _model_hash() -> str:
    """Hash of everything the generated module is made from, but the sympy that prints it."""
    h = hashlib.sha256()
    h.update(inspect.getsource(_elements).encode())
    h.update(inspect.getsource(_contracts).encode())  # the kernels' argument types
    h.update(inspect.getsource(sys.modules[__name__]).encode())
    h.update(_kernels_template().encode())
    # the kernels call grip.separation and system.gather: numba's cache of this module does not see their changes
    for dep in ("grip.py", "system.py"):
        h.update((Path(__file__).parent / dep).read_bytes())
    h.update(GENERATOR_VERSION.encode())
    return h.hexdigest()[:16]


def _source_hash() -> str:
    """:func:`_model_hash` and the sympy version: the key of a module this installation derives itself."""
    return hashlib.sha256((_model_hash() + importlib.metadata.version("sympy")).encode()).hexdigest()[:16]


SHIPPED_DIR = Path(__file__).parent.parent / "data" / "generated"


def shipped_path(tree=None) -> Path:
    """Where the package ships the derived part of a topology's generated module (it may not exist).

    The file holds :func:`generate_elements`; the module is it with the transit kernels appended, as
    :func:`generate_source`. The name is keyed by :func:`_model_hash` and
    :meth:`~rollerbattery.battery.BatteryTree.signature`, so a change of the model's definition never meets a
    stale shipped module; the sympy version is not part of the key: the shipped text is one derivation, the
    same on every installation.

    Parameters
    ----------
    tree : BatteryTree, optional
        the battery (default: the paper's)
    """
    tree = _default_tree() if tree is None else tree
    key = hashlib.sha256((_model_hash() + tree.signature()).encode()).hexdigest()[:16]
    return SHIPPED_DIR / f"rb_elements_{key}.py"


def cache_dir() -> Path:
    """Where generated code lives: ``$ROLLERBATTERY_CACHE`` or ``~/.cache/rollerbattery``."""
    base = os.environ.get("ROLLERBATTERY_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "rollerbattery"
    )
    return Path(base)


def generate_source(tree=None) -> str:
    """The full generated module (all elements) as Python source.

    Parameters
    ----------
    tree : BatteryTree, optional
        the battery (default: the paper's)
    """
    return generate_elements(tree) + _kernels_section()


def generate_elements(tree=None) -> str:
    """The derived part of the generated module: the element functions and the battery's names, as Python source.

    :func:`generate_source` appends the transit kernels (``_kernels_template.py``, verbatim) to it.

    Parameters
    ----------
    tree : BatteryTree, optional
        the battery (default: the paper's)
    """
    tree = _default_tree() if tree is None else tree
    import sympy

    parts = [
        f"# Generated by rollerbattery.model.derive from rollerbattery.model.elements with sympy {sympy.__version__}."
        " Do not edit.",
        "import math",
        "import numba",
        "import numpy as np",
    ]
    parts.append(_generate_element(_elements.battery(tree)))
    parts.append(_generate_element(_elements.vehicle()))
    parts.append("")
    parts.append(f"N_ROLLERS = {len(tree.roller_names)}")
    parts.append(f"BATTERY_ROLLERS = {tree.roller_names!r}")
    parts.append(f"BATTERY_SITES = {tree.balancer_names!r}")
    parts.append(f"BATTERY_ANGLES = {tuple(f'theta_{b}' for b in tree.balancer_names)!r}")
    parts.append(f"BATTERY_KIND = {tree.kind!r}")
    parts.append(f"BATTERY_SIGN = {float(tree.sign)!r}")
    return "\n".join(parts) + "\n"


def _kernels_section() -> str:
    marker = "# ---- transit kernels: rollerbattery/model/_kernels_template.py, verbatim ----"
    return f"\n{marker}\n{_kernels_template()}\n"


def _default_tree():
    from ..parameters import Parameters  # the paper's battery

    return Parameters().tree


def _kernels_template() -> str:
    return (Path(__file__).parent / "_kernels_template.py").read_text()


_MODULES: dict[str, ModuleType] = {}


def import_cached_module(name: str, source, prefix: str) -> ModuleType:
    """Write ``source`` once into the cache directory as ``<prefix>_<name>.py`` and import it.

    Parameters
    ----------
    name : str
        Key of the module (a hash of what it was generated from); the file name and the module
        name contain it, so a change of the source never meets a stale numba cache.
    source : callable
        Returns the module's source text; called only when the file is missing.
    prefix : str
        File name prefix (``rb_generated``, ``rb_integrator``).

    Returns
    -------
    module
    """
    d = cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    path = d / f"{prefix}_{name}.py"
    if not path.exists():
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(source())
        os.replace(tmp, path)  # atomic: concurrent workers never see half a file
    pyc = importlib.util.cache_from_source(str(path))
    if not os.path.exists(pyc):  # bytecode even where PYTHONDONTWRITEBYTECODE is set: a warm start never recompiles
        py_compile.compile(str(path), cfile=pyc, doraise=True)
    modname = f"rollerbattery_{prefix.removeprefix('rb_')}_{name}"
    spec = importlib.util.spec_from_file_location(modname, path)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)
    return mod


def generated(tree=None) -> ModuleType:
    """Import (generating and caching on first use) the compiled element functions of a battery.

    The module is keyed by the hash of the element definitions and of the tree's topology
    (:meth:`rollerbattery.battery.BatteryTree.signature`): batteries that differ only in their numbers
    share it.

    Parameters
    ----------
    tree : BatteryTree, optional
        the battery (default: the paper's)
    """
    tree = _default_tree() if tree is None else tree
    key = tree.signature()
    mod = _MODULES.get(key)
    if mod is None:
        shipped = shipped_path(tree)
        if shipped.is_file():  # the package's own derivation of this topology: no sympy at run time
            name = hashlib.sha256(shipped.name.encode()).hexdigest()[:16]
            source = lambda: shipped.read_text() + _kernels_section()  # noqa: E731
        else:
            name = hashlib.sha256((_source_hash() + key).encode()).hexdigest()[:16]
            source = lambda: generate_source(tree)  # noqa: E731
        mod = _MODULES[key] = import_cached_module(name, source, "rb_generated")
    return mod


def write_shipped(tree=None) -> Path:
    """Derive a topology's element functions and write them where the package ships them (:func:`shipped_path`).

    Parameters
    ----------
    tree : BatteryTree, optional
        the battery (default: the paper's)

    Returns
    -------
    Path
        the written file
    """
    path = shipped_path(tree)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(generate_elements(tree))
    return path
