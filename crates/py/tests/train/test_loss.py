"""The training loss of SPEC 5 against hand-computed values, and its batch counts under DDP:
each rank dividing by its share of the whole batch's counts gives the whole batch's gradient."""

from __future__ import annotations

import math

import cooptraj
import pytest
import torch
from conftest import MAPS, SCENES, one_actor
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.train.loss import best_mode, loss_counts, predicted_actors, trajectory_loss


def test_loss_hand_computed() -> None:
    # One actor, 2 modes, H = 3. gt = (1,0), (2,0), (3,0); step 3 unobserved, so the last valid
    # step is 2. Mode 0 ends at (2, 0.5) (0.5 m off), mode 1 at (2, 3) (3 m off): m* = 0.
    gt = torch.tensor([[[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]])
    valid = torch.tensor([[True, True, False]])
    traj = torch.tensor(
        [[[[1.0, 2.0], [2.0, 0.5], [9.0, 9.0]], [[1.0, 0.0], [2.0, 3.0], [3.0, 0.0]]]]
    )
    logits = torch.tensor([[0.0, math.log(3.0)]])
    pred, batch = one_actor(traj, logits, gt, valid)
    assert best_mode(traj, gt, valid).tolist() == [0]
    terms = trajectory_loss(pred, batch)
    # SmoothL1 on mode 0: step 1 (0, 2): 0 + (2 - 0.5) = 1.5; step 2 (0, 0.5): 0.5 * 0.25 =
    # 0.125; over 2 valid steps: 0.8125. CE: -log(1 / (1 + 3)) = log 4.
    assert terms.pos.item() == pytest.approx(0.8125)
    assert terms.cls.item() == pytest.approx(math.log(4.0))
    assert (terms.actors, terms.steps) == (1, 2)
    # A trajectory actor carries no loss.
    batch["actor_kind"][0] = 2
    assert trajectory_loss(pred, batch).actors == 0


def test_rank_shares_of_the_batch_counts_give_the_whole_batchs_gradient() -> None:
    # DDP averages gradients over ranks. With each rank dividing by its share of the whole
    # batch's counts (loss_counts all-reduced, / world), the averaged gradient is that of the
    # SPEC 5 loss of the whole batch; dividing by each rank's own counts is not (the scenes
    # differ in valid steps). Two "ranks" here: the first 2 and the last 3 real scenes.
    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset("tiny"))
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train", seed=1)
    parts = [cooptraj.to_torch(ds.batch(idx)) for idx in ([0, 1], [2, 3, 4])]
    whole = cooptraj.to_torch(ds.batch([0, 1, 2, 3, 4]))

    def grads(loss: torch.Tensor) -> torch.Tensor:
        model.zero_grad()
        loss.backward()
        return torch.cat(
            [
                torch.zeros(p.numel()) if p.grad is None else p.grad.flatten()
                for p in model.parameters()
            ]
        )

    want = grads(trajectory_loss(model(whole), whole).total)
    counts = sum(loss_counts(b) for b in parts) / 2
    totals = (float(counts[0]), float(counts[1]))
    ranks = [grads(trajectory_loss(model(b), b, totals).total) for b in parts]
    assert torch.allclose((ranks[0] + ranks[1]) / 2, want, rtol=1e-4, atol=1e-6)
    own = [grads(trajectory_loss(model(b), b).total) for b in parts]
    assert not torch.allclose((own[0] + own[1]) / 2, want, rtol=1e-3, atol=1e-5)


def test_aoi_only_is_the_loss_of_the_aoi_alone() -> None:
    # ``aoi_only`` equals the plain SPEC 5 loss of the same batch with every other actor's
    # future marked unobserved (so it is not predicted): same total, actors and steps.
    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset("tiny"))
    ds = cooptraj.ArgoverseDataset(
        SCENES, MAPS, mode="eval", seed=1, theta_gt=0.5, theta_type=0.5
    )  # the AOI transmits nothing, some others do
    batch = cooptraj.to_torch(ds.batch([0, 1, 2]))
    pred = model(batch)
    aoi = batch["actor_is_aoi"]
    assert int(aoi.sum()) == 3 and int(predicted_actors(batch).sum()) > 3
    masked = dict(batch, gt_valid=batch["gt_valid"] & aoi[:, None])
    want = trajectory_loss(pred, masked)
    got = trajectory_loss(pred, batch, aoi_only=True)
    assert (
        (got.actors, got.steps) == (want.actors, want.steps) == (3, int(masked["gt_valid"].sum()))
    )
    assert torch.equal(got.total, want.total)
    assert loss_counts(batch, aoi_only=True).tolist() == [float(got.steps), 3.0]
    assert not torch.equal(trajectory_loss(pred, batch).total, got.total)
