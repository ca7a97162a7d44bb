"""Import circles between the modules of a Rust crate (the crate root aside: it is the crate's
namespace, which every module names).

A module imports another when its code (comments and `#[cfg(test)] mod tests` left out) names a
path into it: `crate::a::b`, `super::x`, `self::x`, or `x::...` for a child module `x`. Run it on a
crate's `src/` folder; it prints each circle and exits 1 if there is one.

    python3 tools/module_cycles.py crates/graph-build/src
"""

import re
import sys
from pathlib import Path
from typing import Dict, List, Set, Tuple

Module = Tuple[str, ...]

_PATH = re.compile(r"\b((?:crate|super|self|[a-z_][a-z0-9_]*)(?:::[A-Za-z_][A-Za-z0-9_]*)+)")


def module_of(src: Path, file: Path) -> Module:
    """The module path of a source file: `a/b.rs` and `a/b/mod.rs` are `(a, b)`; the root `()`."""
    parts = list(file.relative_to(src).with_suffix("").parts)
    if parts[-1] in ("mod", "lib", "main"):
        parts.pop()
    return tuple(parts)


def code_of(text: str) -> str:
    """The text without comments, string literals and the unit-test module."""
    text = re.sub(r"#\[cfg\(test\)\]\s*mod tests \{.*", "", text, flags=re.S)
    text = re.sub(r'r#*"(?:.|\n)*?"#*', '""', text)
    text = re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)
    return re.sub(r"//[^\n]*", "", text)


def imports(src: Path) -> Dict[Module, Set[Module]]:
    """Every module of the crate in `src`, with the modules it names (not itself or the root)."""
    files = {module_of(src, f): f for f in sorted(src.rglob("*.rs"))}
    edges: Dict[Module, Set[Module]] = {m: set() for m in files}
    for m, f in files.items():
        for path in _PATH.findall(code_of(f.read_text())):
            parts = path.split("::")
            if parts[0] == "crate":
                base: List[str] = []
                parts = parts[1:]
            elif parts[0] in ("super", "self"):
                base = list(m)
                while parts and parts[0] in ("super", "self"):
                    base = base[:-1] if parts[0] == "super" else base
                    parts = parts[1:]
            elif (*m, parts[0]) in files:
                base = list(m)
            else:
                continue  # another crate, or a type's associated item
            target = next(
                (t for k in range(len(parts), 0, -1) if (t := (*base, *parts[:k])) in files),
                tuple(base),
            )
            if target not in ((), m):
                edges[m].add(target)
    return edges


def cycles(edges: Dict[Module, Set[Module]]) -> List[List[Module]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: Dict[Module, int] = {}
    low: Dict[Module, int] = {}
    stack: List[Module] = []
    on_stack: Set[Module] = set()
    found: List[List[Module]] = []

    def visit(v: Module) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def main(argv: List[str]) -> int:
    status = 0
    for src in argv:
        for component in cycles(imports(Path(src))):
            print(f"{src}: " + " <-> ".join("::".join(m) for m in component))
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
