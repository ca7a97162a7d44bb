"""The evaluation metrics of SPEC 7 (minADE, minFDE, MR, brier-minFDE of the AOI) against
hand-computed values."""

from __future__ import annotations

import pytest
import torch
from conftest import one_actor
from cooptraj.nn.metrics import aoi_errors, summarise


def test_metrics_hand_computed() -> None:
    # Two modes, H = 2; gt (0,0) -> (0,4). Mode 0 (p = 0.75): (0,1), (0,1): FDE 3, ADE 2.
    # Mode 1 (p = 0.25): (0,0), (0,3.5): FDE 0.5, ADE 0.25.
    gt = torch.tensor([[[0.0, 0.0], [0.0, 4.0]]])
    valid = torch.ones(1, 2, dtype=torch.bool)
    traj = torch.tensor([[[[0.0, 1.0], [0.0, 1.0]], [[0.0, 0.0], [0.0, 3.5]]]])
    logits = torch.log(torch.tensor([[0.75, 0.25]]))
    pred, batch = one_actor(traj, logits, gt, valid)
    k1 = summarise(aoi_errors(pred, batch, 1))
    assert k1 == pytest.approx({"minADE": 2.0, "minFDE": 3.0, "MR": 1.0, "brier_minFDE": 3.0})
    k2 = summarise(aoi_errors(pred, batch, 2))
    # brier: 0.5 + (1 - 0.25)^2 = 1.0625
    assert k2 == pytest.approx({"minADE": 0.25, "minFDE": 0.5, "MR": 0.0, "brier_minFDE": 1.0625})
