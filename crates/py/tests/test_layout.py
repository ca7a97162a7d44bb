"""The package's layout: no import circle between its modules, no module over 450 lines, and
``import cooptraj`` without torch.

The import graph has one node per module of the imported ``cooptraj`` source (a package is its
``__init__.py``; the compiled ``cooptraj._native`` is a node without imports) and one edge per
import statement anywhere in a module (top level, function bodies, ``TYPE_CHECKING`` blocks),
to the module it names: ``from P import n`` goes to the module ``P.n`` where there is one, else
to ``P``. Python runs ``P/__init__.py`` before any ``P.m``, but that is no edge: a package's
``__init__`` re-exporting its own submodules is no circle. An import of the package ``P``
itself is an edge to its ``__init__``, so it closes a circle only where that ``__init__``
imports back into the importer."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path
from typing import Dict, List, Set

import cooptraj
from conftest import PY_SRC

PACKAGE = Path(cooptraj.__file__).resolve().parent
MAX_LINES = 450


def package_modules() -> Dict[str, Path]:
    """Every module of the package source: dotted name -> file."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = ["cooptraj", *path.relative_to(PACKAGE).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path, known: Set[str]) -> Set[str]:
    """The package modules that the module ``name`` (at ``path``) imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for a in node.names:
                sub = f"{source}.{a.name}"
                targets.add(sub if sub in known else source)
    ours = {t for t in targets if t == "cooptraj" or t.startswith("cooptraj.")}
    unknown = ours - known
    assert not unknown, f"{path}: imports {sorted(unknown)}, which are not modules"
    return ours


def import_graph() -> Dict[str, Set[str]]:
    modules = package_modules()
    known = set(modules) | {"cooptraj._native"}
    graph = {name: imports_of(name, path, known) for name, path in modules.items()}
    graph["cooptraj._native"] = set()
    return graph


def find_circle(graph: Dict[str, Set[str]]) -> List[str]:
    """One circle of ``graph`` as its modules in import order (first repeated last), or []."""
    done: Set[str] = set()
    path: List[str] = []

    def visit(node: str) -> List[str]:
        if node in path:
            return path[path.index(node) :] + [node]
        if node in done:
            return []
        path.append(node)
        for target in sorted(graph[node]):
            circle = visit(target)
            if circle:
                return circle
        path.pop()
        done.add(node)
        return []

    for node in sorted(graph):
        circle = visit(node)
        if circle:
            return circle
    return []


def test_the_graph_is_read() -> None:
    graph = import_graph()
    assert len(graph) > 30
    assert "cooptraj.data.tensors" in graph["cooptraj.data.pyg"]
    assert "cooptraj.data.pyg" in graph["cooptraj.data"]  # to_hetero_data's import on first call
    assert find_circle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_no_import_circle() -> None:
    circle = find_circle(import_graph())
    assert not circle, " -> ".join(circle)


def test_no_module_over_the_line_limit() -> None:
    long = {
        str(path.relative_to(PACKAGE)): n
        for path in package_modules().values()
        if (n := len(path.read_text().splitlines())) > MAX_LINES
    }
    assert not long, f"over {MAX_LINES} lines: {long}"


def test_import_cooptraj_does_not_import_torch() -> None:
    code = "import cooptraj, sys; print(sorted({'torch', 'torch_geometric'} & set(sys.modules)))"
    env = {**os.environ, "PYTHONPATH": str(PY_SRC)}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]", run.stdout
