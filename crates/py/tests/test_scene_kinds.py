"""``tools/scene_kinds.py``: the AOI's groups on hand-made tracks, and the report on hand-made
files."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO

sys.path.insert(0, str(REPO / "tools"))  # scene_kinds reads tracks with coop_signal's reader
TOOL = REPO / "tools" / "scene_kinds.py"
spec = importlib.util.spec_from_file_location("scene_kinds", TOOL)
assert spec is not None and spec.loader is not None
scene_kinds = importlib.util.module_from_spec(spec)
spec.loader.exec_module(scene_kinds)

T = np.arange(50, dtype=float)


def _speeds(per_step: np.ndarray, heading_deg: np.ndarray | float = 0.0) -> np.ndarray:
    """Positions of a track that moves ``per_step[t]`` metres from step t - 1 to t."""
    h = np.radians(np.broadcast_to(heading_deg, per_step.shape))
    steps = np.stack([per_step * np.cos(h), per_step * np.sin(h)], axis=1)
    steps[0] = 0.0
    return np.cumsum(steps, axis=0)


def test_speed_and_manoeuvre_groups_follow_the_stated_thresholds() -> None:
    steady = _speeds(np.full(50, 1.2))  # 12 m/s throughout
    assert scene_kinds.kinds_of(steady) == {
        "speed": "fast",
        "manoeuvre": "steady",
        "history": "clean",
    }
    urban = _speeds(np.full(50, 0.8))  # 8 m/s
    assert scene_kinds.kinds_of(urban)["speed"] == "urban"
    braking = _speeds(np.where(T < 20, 0.8, 0.4))  # 8 -> 4 m/s: ratio 0.5 < 0.6
    assert scene_kinds.kinds_of(braking)["manoeuvre"] == "brakes"
    stopping = _speeds(np.where(T < 20, 0.8, 0.0))
    assert scene_kinds.kinds_of(stopping)["manoeuvre"] == "stops"
    starting = _speeds(np.where(T < 20, 0.0, 0.5))
    assert scene_kinds.kinds_of(starting) == {
        "speed": "standing",
        "manoeuvre": "starts",
        "history": "stale",  # a standing track repeats its position exactly
    }
    turning = _speeds(np.full(50, 0.8), np.where(T < 20, 0.0, 90.0))
    assert scene_kinds.kinds_of(turning)["manoeuvre"] == "turns"
    bending = _speeds(np.full(50, 0.8), np.where(T < 20, 0.0, 25.0))  # under 30 degrees
    assert scene_kinds.kinds_of(bending)["manoeuvre"] == "steady"


def test_a_stale_repeat_in_the_history_only_counts() -> None:
    track = _speeds(np.full(50, 0.8))
    future_repeat = track.copy()
    future_repeat[30] = future_repeat[29]
    assert scene_kinds.kinds_of(future_repeat)["history"] == "clean"
    history_repeat = track.copy()
    history_repeat[12] = history_repeat[11]
    assert scene_kinds.kinds_of(history_repeat)["history"] == "stale"


def test_the_report_pairs_each_group_and_lists_the_worst(tmp_path: Path) -> None:
    errors = {
        "a": {"model6": 5.0, "model1": 6.0, "lane6": 1.0, "lane1": 2.0},
        "b": {"model6": 3.0, "model1": 4.0, "lane6": 2.0, "lane1": 2.0},
        "c": {"model6": 9.0, "model1": 9.0, "lane6": 9.0, "lane1": 9.0},
    }
    kinds = {
        "a": {"speed": "fast", "manoeuvre": "steady", "history": "clean"},
        "b": {"speed": "fast", "manoeuvre": "steady", "history": "clean"},
        "c": {"speed": "slow", "manoeuvre": "turns", "history": "stale"},
    }
    text = scene_kinds.report(errors, kinds, "I", 2)
    half = 1.96 * math.sqrt(((4 - 2.5) ** 2 + (1 - 2.5) ** 2) / 1) / math.sqrt(2)  # gaps 4, 1
    assert f"| fast | 2 | 4.00 | 1.50 | +2.50 ± {half:.2f} | 5.00 | 2.00 | +3.00 ± 1.96 |" in text
    assert "| slow | 1 | 9.00 | 9.00 | - |" in text  # one scene gives no interval
    worst = text.split("worst scenes")[1]
    assert worst.index("| c |") < worst.index("| a |") and "| b |" not in worst


def test_a_missing_column_or_scene_is_an_error_naming_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    per_scene = tmp_path / "per_scene.csv"
    per_scene.write_text("scene,I minFDE@6,I minFDE@1\n1,1.0,2.0\n")
    assert scene_kinds.main([str(per_scene), "--scenes", str(tmp_path)]) == 1
    assert "no column 'lane-follower minFDE@6'" in capsys.readouterr().err
    per_scene.write_text(
        "scene,I minFDE@6,I minFDE@1,lane-follower minFDE@6,lane-follower minFDE@1\n"
        "1,1.0,2.0,1.0,2.0\n"
    )
    assert scene_kinds.main([str(per_scene), "--scenes", str(tmp_path)]) == 1
    assert f"{tmp_path / '1.csv'}: no such scene" in capsys.readouterr().err


def test_a_real_scene_is_read_and_grouped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    per_scene = tmp_path / "per_scene.csv"
    per_scene.write_text(
        "scene,I minFDE@6,I minFDE@1,lane-follower minFDE@6,lane-follower minFDE@1\n"
        "2645,3.0,4.0,1.0,2.0\n"
    )
    scenes = REPO / "tests" / "fixtures" / "argoverse1" / "forecasting"
    out = tmp_path / "kinds.md"
    assert scene_kinds.main([str(per_scene), "--scenes", str(scenes), "--out", str(out)]) == 0
    assert out.read_text() == capsys.readouterr().out
    assert "| 2645 | 3.00 | 1.00 | 4.00 | 2.00 |" in out.read_text()
