"""`_native.pyi` matches the built module: the same names, classes and members."""

from __future__ import annotations

import ast
from pathlib import Path

import cooptraj._native as native

STUB = Path(cooptraj_path := __import__("cooptraj").__file__).with_name("_native.pyi")


def test_stub_matches_module() -> None:
    tree = ast.parse(STUB.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
            assert hasattr(native, node.name), node.name
        if isinstance(node, ast.ClassDef):
            cls = getattr(native, node.name)
            for item in node.body:
                member = (
                    item.name
                    if isinstance(item, ast.FunctionDef)
                    else getattr(getattr(item, "target", None), "id", None)
                )
                if member:
                    assert hasattr(cls, member), f"{node.name}.{member}"
        if isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
            assert hasattr(native, node.target.id)
    public = {n for n in dir(native) if not n.startswith("_")} | {"__version__"}
    assert public <= names | {"__version__"}, public - names
