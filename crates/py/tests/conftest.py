"""Shared fixtures: the bundled real scenes (tests/fixtures) and the CLI binary."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[3]
FIXTURES = REPO / "tests" / "fixtures"
SCENES = FIXTURES / "argoverse1" / "forecasting"
MAPS = FIXTURES / "argoverse1" / "map_files"


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `cooptraj` binary: $COOPTRAJ_CLI, else built with cargo (debug)."""
    if "COOPTRAJ_CLI" in os.environ:
        return Path(os.environ["COOPTRAJ_CLI"])
    subprocess.run(["cargo", "build", "--locked", "-q", "--bin", "cooptraj"], cwd=REPO, check=True)
    return REPO / "target" / "debug" / "cooptraj"
