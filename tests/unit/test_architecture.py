"""The import graph of the package: no cycles, and nothing below the command line imports it.

The graph is built from the source with ``ast``: every ``import`` and ``from ... import`` anywhere in a
module (inside functions too, i.e. lazy imports count), relative imports resolved. ``from pkg import
name`` counts as an import of ``pkg`` and, when ``pkg.name`` is a module, of ``pkg.name``.
"""

from __future__ import annotations

import ast
import itertools
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
PACKAGE = "rollerbattery"


def module_name(path: Path, root: Path) -> str:
    """Dotted name of a module file under ``root`` (a package's ``__init__.py`` is the package)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def import_graph(root: Path = SRC, package: str = PACKAGE) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (anywhere in its source)."""
    files = {module_name(p, root): p for p in (root / package).rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        pkg = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")
                    base = base[: len(base) - node.level + 1]
                    root_name = ".".join(base + ([node.module] if node.module else []))
                else:
                    root_name = node.module or ""
                targets = [root_name] + [f"{root_name}.{a.name}" for a in node.names]
            else:
                continue
            graph[mod].update(t for t in targets if t in files and t != mod)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(graph) + 100))
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    counter = itertools.count()
    out: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = next(counter)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def test_graph_sees_lazy_and_relative_imports(tmp_path):
    """The graph can fail: a lazy relative import that closes a loop is a cycle."""
    pkg = tmp_path / "probe"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..a import x\n")
    (pkg / "c.py").write_text("import probe.a\n")
    g = import_graph(tmp_path, "probe")
    assert g["probe.a"] == {"probe.sub", "probe.sub.b"} and g["probe.sub.b"] == {"probe.a"}
    assert g["probe.c"] == {"probe.a"}
    assert cycles(g) == [["probe.a", "probe.sub.b"]]


def test_no_import_cycles():
    found = cycles(import_graph())
    assert not found, "import cycles (lazy imports included):\n  " + "\n  ".join(" <-> ".join(c) for c in found)


def test_only_the_command_line_imports_it():
    graph = import_graph()
    cli = f"{PACKAGE}.cli"
    assert cli in graph, "the command line is a package rollerbattery.cli"
    def in_cli(m: str) -> bool:
        return m == cli or m.startswith(cli + ".")

    bad = sorted(m for m, deps in graph.items() if not in_cli(m) and any(in_cli(d) for d in deps))
    assert not bad, f"modules below the command line import it: {bad}"


@pytest.mark.parametrize("layer", ["study", "design"])
def test_library_layers_do_not_import_typer(layer):
    """The study and design libraries validate and raise; only the command line speaks typer."""
    for path in (SRC / PACKAGE / layer).rglob("*.py"):
        names = {a.name for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
                 if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module for n in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
                  if isinstance(n, ast.ImportFrom) and n.module}
        assert not any(x == "typer" or x.startswith("typer.") for x in names), path
