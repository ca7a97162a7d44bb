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


# An exact tie, the same case as infer::metrics' `exact_ties_break_like_python`: six modes, each
# the truth shifted by OFFSETS[m] metres at every step, with probabilities PROBS (0.2 four times,
# 0.1 twice). Ties in probability keep the lower mode index first, ties in final error the more
# probable (earlier kept) mode. Hand-computed minFDE and brier-minFDE for K = 1..6.
OFFSETS = [2.0, 1.0, 3.0, 1.0, 4.0, 5.0]
PROBS = [0.1, 0.2, 0.2, 0.2, 0.2, 0.1]
# kept order: 1, 2, 3, 4 (0.2 each), then 0, 5 (0.1 each)
TIE_EXPECTED = {
    1: (1.0, 1.0 + 0.0**2),  # mode 1 alone
    2: (1.0, 1.0 + 0.5**2),  # modes 1, 2: mode 1, p = 0.2 / 0.4
    3: (1.0, 1.0 + (1 - 1 / 3) ** 2),  # modes 1-3: modes 1 and 3 tie at 1 m; mode 1 first
    6: (1.0, 1.0 + 0.8**2),  # all: mode 1 (p 0.2) before mode 3 (0.2) by index
}


@pytest.mark.parametrize("k", sorted(TIE_EXPECTED))
def test_exact_ties_break_by_the_lower_mode_index(k: int) -> None:
    h = 30
    gt = torch.stack([torch.arange(1, h + 1.0), torch.zeros(h)], dim=1)[None]
    traj = torch.stack([gt[0] + torch.tensor([0.0, dy]) for dy in OFFSETS])[None]
    logits = torch.log(torch.tensor([PROBS]))
    assert len(set(torch.softmax(logits, 1)[0, 1:5].tolist())) == 1  # an exact tie
    pred, batch = one_actor(traj, logits, gt, torch.ones(1, h, dtype=torch.bool))
    got = summarise(aoi_errors(pred, batch, k))
    fde, brier = TIE_EXPECTED[k]
    assert got["minFDE"] == pytest.approx(fde) and got["minADE"] == pytest.approx(fde)
    assert got["brier_minFDE"] == pytest.approx(brier, rel=1e-6)
