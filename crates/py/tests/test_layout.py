"""The layout: no import circle between the package's modules, nor between its stage packages
(data, nn, train, export, evaluate), nor between the modules of a Rust crate
(``tools/module_cycles.py``); no module over 450 lines; and ``import cooptraj`` without torch.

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
from conftest import PY_SRC, REPO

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


def stage_graph(graph: Dict[str, Set[str]]) -> Dict[str, Set[str]]:
    """``graph`` with each module merged into its stage: ``cooptraj.<stage>`` for a module of a
    subpackage, else the module itself; the root ``cooptraj`` (the namespace) is left out."""

    def stage(name: str) -> str:
        parts = name.split(".")
        return ".".join(parts[:2])

    out: Dict[str, Set[str]] = {}
    for name, targets in graph.items():
        if name == "cooptraj":
            continue
        edges = out.setdefault(stage(name), set())
        edges.update(stage(t) for t in targets if t != "cooptraj" and stage(t) != stage(name))
    return out


def test_no_circle_between_stage_packages() -> None:
    stages = stage_graph(import_graph())
    assert {"cooptraj.data", "cooptraj.nn", "cooptraj.train", "cooptraj.export"} <= set(stages)
    assert "cooptraj.nn" in stages["cooptraj.train"]
    # The merge finds a circle that runs through submodules (a.x -> b.y -> a.z).
    merged = stage_graph({"cooptraj.a.x": {"cooptraj.b.y"}, "cooptraj.b.y": {"cooptraj.a.z"}})
    assert find_circle(merged) == ["cooptraj.a", "cooptraj.b", "cooptraj.a"]
    circle = find_circle(stages)
    assert not circle, " -> ".join(circle)


def test_no_import_circle_in_the_rust_crates(tmp_path: Path) -> None:
    tool = REPO / "tools" / "module_cycles.py"
    crates = sorted(str(p) for p in (REPO / "crates").glob("*/src")) + [str(REPO / "src")]
    assert len(crates) >= 6
    run = subprocess.run([sys.executable, str(tool), *crates], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    # The tool sees a circle: two sibling modules that name each other (one through `super::`,
    # one through `crate::`), and not one through a comment or the unit tests.
    src = tmp_path / "src"
    (src / "graph").mkdir(parents=True)
    (src / "lib.rs").write_text("pub mod graph;\npub mod map;\n")
    (src / "map.rs").write_text("// crate::graph::lanes in a comment\npub struct LaneMap;\n")
    (src / "graph" / "mod.rs").write_text("pub mod lanes;\npub mod left_right;\n")
    (src / "graph" / "lanes.rs").write_text("use super::left_right::side_edges;\n")
    (src / "graph" / "left_right.rs").write_text(
        "use crate::map::LaneMap;\npub fn side_edges() {}\n"
        "#[cfg(test)]\nmod tests { use crate::graph::lanes::x; }\n"
    )
    run = subprocess.run([sys.executable, str(tool), str(src)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout
    (src / "graph" / "left_right.rs").write_text("use crate::graph::lanes::cropped_index;\n")
    run = subprocess.run([sys.executable, str(tool), str(src)], capture_output=True, text=True)
    assert run.returncode == 1
    assert run.stdout.strip() == f"{src}: graph::lanes <-> graph::left_right", run.stdout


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
