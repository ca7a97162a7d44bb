"""``tools/pathway.py``: paired gaps, intervals and the verdict on hand-made per-scene tables;
``tools/pathway_ablation.py``: what its cut removes, and only that."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from typing import List

from conftest import REPO

TOOL = REPO / "tools" / "pathway.py"
spec = importlib.util.spec_from_file_location("pathway", TOOL)
assert spec is not None and spec.loader is not None
pathway = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pathway)


def _write(path: Path, rows: List[List[float]]) -> Path:
    """Rows of (I, II, III) minFDE, used for both K = 6 and K = 1."""
    head = ["scene"] + [f"{c} minFDE@{k}" for c in ("I", "II", "III") for k in (6, 1)]
    lines = [",".join(head)]
    for n, (i, ii, iii) in enumerate(rows):
        lines.append(",".join([f"{n:05d}"] + [f"{v:.6f}" for v in (i, i, ii, ii, iii, iii)]))
    path.write_text("\n".join(lines) + "\n")
    return path


def test_paired_gap_and_interval_by_hand() -> None:
    import numpy as np

    a, b = np.array([1.0, 2.0, 4.0]), np.array([2.0, 2.0, 2.0])
    mean, half = pathway.paired(a, b)
    # d = (-1, 0, 2): mean 1/3, sample std sqrt(((4/3)^2 + (1/3)^2 + (5/3)^2) / 2) = sqrt(7/3)
    assert math.isclose(mean, 1 / 3)
    assert math.isclose(half, 1.96 * math.sqrt(7 / 3) / math.sqrt(3))


def test_the_verdict_holds_only_when_every_condition_does(tmp_path: Path) -> None:
    # III 20 % below I on every scene (with a little spread), II equal to I: holds.
    good = [[2.0 + 0.1 * k, 2.0 + 0.1 * k, 1.6 + 0.08 * k + 0.001 * (k % 2)] for k in range(10)]
    out = tmp_path / "pathway.md"
    assert pathway.main([str(_write(tmp_path / "a.csv", good)), "--out", str(out)]) == 0
    assert "holds." in out.read_text() and "10 scenes" in out.read_text()
    # Only 10 % below I: does not hold.
    weak = [[2.0, 2.0, 1.8 + 0.001 * k] for k in range(10)]
    assert pathway.main([str(_write(tmp_path / "b.csv", weak))]) == 1
    # 20 % below I but not below II: does not hold.
    not_ii = [[2.0, 1.5, 1.6 + 0.001 * k] for k in range(10)]
    assert pathway.main([str(_write(tmp_path / "c.csv", not_ii))]) == 1


def test_the_ablation_cuts_only_the_trajectory_pathway() -> None:
    import cooptraj
    import torch
    from cooptraj import _native

    tool = REPO / "tools" / "pathway_ablation.py"
    ablation_spec = importlib.util.spec_from_file_location("ablation", tool)
    assert ablation_spec is not None and ablation_spec.loader is not None
    ablation = importlib.util.module_from_spec(ablation_spec)
    ablation_spec.loader.exec_module(ablation)
    ds = cooptraj.SyntheticDataset(
        scenes=2, generator_seed=5, family="leader-event", mode="eval", theta_gt=1.0, theta_type=1.0
    )
    b = cooptraj.to_torch(ds.batch([0, 1]))
    cut = ablation.cut_trajectories(b)
    traj = b["actor_kind"] == _native.TRAJECTORY_KIND
    assert traj.any() and (~traj).any()
    now = _native.NOW_STEP
    assert torch.equal(cut["actor_seq"][~traj], b["actor_seq"][~traj])
    assert torch.equal(cut["actor_seq"][traj, :, : now + 1], b["actor_seq"][traj, :, : now + 1])
    assert b["actor_seq"][traj, :, now + 1 :].abs().sum() > 0
    assert cut["actor_seq"][traj, :, now + 1 :].abs().sum() == 0
    assert b["edge_t2a"].shape[1] > 0 and cut["edge_t2a"].shape == (2, 0)
    assert cut["edge_t2l"].shape == (2, 0) and cut["edge_t2l_attr"].shape[0] == 0
    assert torch.equal(cut["edge_a2a"], b["edge_a2a"])
