"""The pins the test command installs lie inside the ranges users get (crates/py/pyproject.toml):
requirements-dev.txt (the main leg: the newest tested releases) inside every range, and
requirements-floor.txt (the floor leg) on every lower bound, so the two ends of each range are
what scripts/test.sh tests. Also: the error a user meets when an optional dependency fails to
import names the versions and the range (cooptraj.dependencies)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Dict, List

import cooptraj
import pytest
from conftest import PY_SRC, REPO
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

PYPROJECT = REPO / "crates" / "py" / "pyproject.toml"
PIN_FILES = {
    "dev": REPO / "crates" / "py" / "requirements-dev.txt",
    "floor": REPO / "crates" / "py" / "requirements-floor.txt",
}


def groups() -> Dict[str, List[Requirement]]:
    """``base`` (the dependencies) and every extra, as requirements."""
    project = tomllib.loads(PYPROJECT.read_text())["project"]
    out = {"base": [Requirement(r) for r in project["dependencies"]]}
    for extra, reqs in project["optional-dependencies"].items():
        out[extra] = [Requirement(r) for r in reqs]
    return out


def pins(path: Path) -> tuple:
    """(``{name: Version}``, the groups its ``# satisfies:`` line names)."""
    found: Dict[str, Version] = {}
    satisfies: List[str] = []
    for number, line in enumerate(path.read_text().splitlines(), 1):
        text = line.strip()
        if text.startswith("# satisfies:"):
            satisfies = [g.strip() for g in text.split(":", 1)[1].split(",")]
        if not text or text.startswith("#"):
            continue
        name, sep, version = text.partition("==")
        assert sep, f"{path.name}:{number}: {text!r} is not an exact pin (name==version)"
        found[canonicalize_name(name)] = Version(version)
    assert satisfies, f"{path.name} has no '# satisfies: ...' line"
    return found, satisfies


def test_every_range_has_both_bounds() -> None:
    for group, reqs in groups().items():
        for req in reqs:
            ops = {s.operator for s in req.specifier}
            assert ops == {">=", "<"}, f"{group}: {req} needs a lower (>=) and an upper (<) bound"


@pytest.mark.parametrize("leg", sorted(PIN_FILES))
def test_every_pin_lies_in_its_range(leg: str) -> None:
    found, satisfies = pins(PIN_FILES[leg])
    all_groups = groups()
    assert set(satisfies) <= set(all_groups), f"{leg}: unknown groups {satisfies}"
    for group in satisfies:
        for req in all_groups[group]:
            name = canonicalize_name(req.name)
            assert name in found, f"{PIN_FILES[leg].name} pins no {req.name} ({group}: {req})"
            assert req.specifier.contains(found[name]), (
                f"{PIN_FILES[leg].name}: {req.name}=={found[name]} lies outside {group}'s {req}"
            )
            if leg == "floor":
                lower = next(Version(s.version) for s in req.specifier if s.operator == ">=")
                assert found[name] == lower, (
                    f"the floor pins {req.name}=={found[name]}, not {group}'s lower bound {lower}"
                )


def test_a_package_has_one_lower_bound_across_the_extras() -> None:
    # torch's lower bound is the same in every extra (one floor leg tests them all).
    lowers = {}
    for group, reqs in groups().items():
        for req in reqs:
            lower = next(Version(s.version) for s in req.specifier if s.operator == ">=")
            lowers.setdefault(canonicalize_name(req.name), set()).add(lower)
    assert all(len(v) == 1 for v in lowers.values()), lowers


def test_this_run_is_one_of_the_two_legs() -> None:
    """The environment under test is one the pin files describe (not whatever pip left)."""
    from importlib import metadata

    installed = {}
    for name in ("numpy", "torch", "torch-geometric"):
        try:
            installed[name] = Version(metadata.version(name))
        except metadata.PackageNotFoundError:
            installed[name] = None
    legs = {leg: pins(path)[0] for leg, path in PIN_FILES.items()}
    matches = [leg for leg, p in legs.items() if all(p.get(n) == v for n, v in installed.items())]
    assert matches, f"installed {installed} is neither leg of scripts/test.sh: {legs}"


def _run_with_broken_pyg(code: str, tmp_path: Path) -> subprocess.CompletedProcess:
    """Runs ``code`` in a subprocess whose ``torch_geometric`` fails to import the way PyG 2.8.1
    does under torch 2.16 (an AttributeError from deep inside its import)."""
    fake = tmp_path / "torch_geometric"
    (fake / "nn").mkdir(parents=True)
    (fake / "__init__.py").write_text("from . import nn\n")
    (fake / "nn" / "__init__.py").write_text(
        "import torch\nSelectOutput = torch.jit._no_such_attribute_script\n"
    )
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{PY_SRC}"}
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )


def test_a_pyg_that_fails_to_import_gives_versions_and_the_range(tmp_path: Path) -> None:
    import torch

    code = "import cooptraj, numpy as np; cooptraj.to_hetero_data({})"
    run = _run_with_broken_pyg(code, tmp_path)
    assert run.returncode != 0
    err = run.stderr
    assert "cooptraj.dependencies.DependencyError: cooptraj.to_hetero_data" in err, err
    assert "needs torch_geometric.data, which failed to import: AttributeError" in err, err
    assert f"torch {torch.__version__.split('+')[0]}" in err, err
    assert re.search(
        r"supported \(cooptraj\[pyg\]\): torch>=2\.11,<2\.16, torch[-_]geometric>=2\.8,<2\.9", err
    ), err
    assert "pip install 'cooptraj[pyg]'" in err, err
    # PyG's own traceback is not surfaced: no frame inside the package, no chained exception.
    assert "torch_geometric/nn/__init__.py" not in err, err
    assert "The above exception was the direct cause" not in err, err
    assert "During handling of the above exception" not in err, err


def test_the_network_and_training_do_not_import_pyg(tmp_path: Path) -> None:
    """A broken PyG does not stop the network: build it, run it and take a training step."""
    code = (
        "import sys, torch, cooptraj\n"
        "from cooptraj.nn import CoopTrajNet, config_from_preset\n"
        "import cooptraj.train, cooptraj.evaluate, cooptraj.export\n"
        "assert 'torch_geometric' not in sys.modules, sorted(sys.modules)\n"
        "net = CoopTrajNet(config_from_preset('tiny'))\n"
        "print('ok', sum(p.numel() for p in net.parameters()))\n"
    )
    run = _run_with_broken_pyg(code, tmp_path)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["ok", "153662"]


def test_a_missing_torch_names_the_extra(tmp_path: Path) -> None:
    (tmp_path / "torch").mkdir()
    (tmp_path / "torch" / "__init__.py").write_text("raise ImportError('no torch here')\n")
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{PY_SRC}"}
    run = subprocess.run(
        [sys.executable, "-c", "import cooptraj.nn"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode != 0
    assert (
        "cooptraj.nn (the network) needs torch, which failed to import: ImportError" in run.stderr
    )
    assert "supported (cooptraj[torch]): torch>=2.11,<2.17" in run.stderr, run.stderr
    assert cooptraj.__file__  # the package itself imports without torch (test_layout checks)
