"""scripts/gpu_check.sh, the CUDA check prepared for a GPU machine, as CI can run it: --dry-run
installs the wheel with pip --no-index into a folder of its own and runs every step on the CPU
(parity of the fast forms with plain, fast and plain training interleaved, the trainer and the
evaluation as commands), ending with one `gpu_check` line per figure."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Dict, List

import pytest
from conftest import REPO

SCRIPT = REPO / "scripts" / "gpu_check.sh"


@pytest.fixture(scope="module")
def wheel_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """$COOPTRAJ_WHEEL_DIR (scripts/test.sh builds the wheel once), else built here."""
    if "COOPTRAJ_WHEEL_DIR" in os.environ:
        return Path(os.environ["COOPTRAJ_WHEEL_DIR"]).resolve()
    out = tmp_path_factory.mktemp("wheels")
    run = _run(["--build-wheel", "--wheel-dir", str(out)], timeout=1800)
    assert run.returncode == 0, run.stderr
    assert "needs glibc >= 2." in run.stdout, run.stdout
    return out


def _run(args: List[str], timeout: int = 900) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHON": sys.executable}
    env.pop("PYTHONPATH", None)
    return subprocess.run(
        ["bash", str(SCRIPT), *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _figures(stdout: str) -> List[Dict[str, str]]:
    out = []
    for line in stdout.splitlines():
        assert line.startswith("gpu_check "), f"not a figure line: {line!r}"
        name, *pairs = line.split(" ", 2)[1:]
        values: Dict[str, str] = {"figure": name}
        rest = pairs[0] if pairs else ""
        while rest:
            key, _, rest = rest.partition("=")
            if rest.startswith('"'):
                value, _, rest = rest[1:].partition('"')
            else:
                value, _, rest = rest.partition(" ")
            values[key.strip()] = value
            rest = rest.strip()
        out.append(values)
    return out


def test_the_dry_run_runs_every_step_and_reports_each_figure(wheel_dir: Path) -> None:
    run = _run(["--dry-run", "--wheel-dir", str(wheel_dir)])
    assert run.returncode == 0, run.stdout + run.stderr
    figures = _figures(run.stdout)
    names = [f["figure"] for f in figures]
    assert names == [
        "gpu",
        "parity",
        "parity",
        "train",
        "train",
        "train_speedup",
        "train_cli",
        "evaluate",
    ], names
    assert [f["impl"] for f in figures if f["figure"] == "parity"] == ["fast", "fast-torch"]
    for f in figures[1:3]:
        assert float(f["loss_rel"]) <= 1e-5 and float(f["grad_rel_norm_max"]) <= 1e-3, f
    train = {f["impl"]: f for f in figures if f["figure"] == "train"}
    assert int(train["fast"]["steps"]) == 4 and int(train["plain"]["steps"]) == 2
    assert all(train[k]["preset"] == "paper" and train[k]["device"] == "cpu" for k in train)
    for f in figures[3:]:
        for key in ("samples_per_s", "fast_over_plain", "seconds", "minFDE6_I", "last_loss"):
            if key in f:
                assert math.isfinite(float(f[key])) and float(f[key]) > 0, f
    assert figures[-1]["scenes"] == "4"


def test_a_missing_wheel_is_named(tmp_path: Path) -> None:
    run = _run(["--dry-run", "--wheel-dir", str(tmp_path)])
    assert run.returncode == 1
    assert f"expected one cooptraj wheel in {tmp_path}, found 0" in run.stderr
    assert "--build-wheel" in run.stderr


def test_unknown_arguments_are_refused() -> None:
    run = _run(["--steps", "3"])
    assert run.returncode == 2 and "unknown argument --steps" in run.stderr


def test_without_cuda_the_real_check_says_so(wheel_dir: Path) -> None:
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA: the real check would run")
    run = _run(["--wheel-dir", str(wheel_dir)])
    assert run.returncode == 1
    assert "sees no CUDA device (use --dry-run on a CPU)" in run.stderr
