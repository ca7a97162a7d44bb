"""The training loss of SPEC section 5: SmoothL1 on the best mode plus cross-entropy on its
index, over the predicted actors of a batch."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional, Tuple

import torch
import torch.nn.functional as F
from torch import Tensor

from .. import _native
from ..nn.model import Prediction

__all__ = ["LossTerms", "best_mode", "loss_counts", "predicted_actors", "trajectory_loss"]

#: ``actor_kind`` of trajectory actors (their future is given, not predicted; graph-build's
#: ``CoopKind::Trajectory``).
TRAJECTORY_KIND: int = _native.TRAJECTORY_KIND


@dataclass
class LossTerms:
    """``total = pos + cls``; ``actors`` predicted actors and ``steps`` valid steps counted."""

    total: Tensor
    pos: Tensor
    cls: Tensor
    actors: int
    steps: int


def predicted_actors(batch: Mapping[str, Tensor], aoi_only: bool = False) -> Tensor:
    """Boolean [A]: not a trajectory actor, and at least one valid future step; with
    ``aoi_only`` (``--supervise aoi``, a departure from SPEC 5) also the scene's AOI."""
    keep = (batch["actor_kind"] != TRAJECTORY_KIND) & batch["gt_valid"].any(dim=1)
    return keep & batch["actor_is_aoi"] if aoi_only else keep


def best_mode(traj: Tensor, gt: Tensor, valid: Tensor) -> Tensor:
    """Per actor, the mode closest to the ground truth at its last valid future step.

    ``traj`` [A, M, H, 2], ``gt`` [A, H, 2], ``valid`` [A, H] (each actor has >= 1 valid step).
    """
    steps = torch.arange(valid.shape[1], device=valid.device)
    last = torch.where(valid, steps, -1).max(dim=1).values  # [A]
    idx = torch.arange(traj.shape[0], device=traj.device)
    end_pred = traj[idx, :, last]  # [A, M, 2]
    end_gt = gt[idx, last][:, None, :]  # [A, 1, 2]
    return torch.linalg.vector_norm(end_pred - end_gt, dim=2).argmin(dim=1)


def loss_counts(batch: Mapping[str, Tensor], aoi_only: bool = False) -> Tensor:
    """``[valid steps, predicted actors]`` of ``batch`` (float64, on its device): what
    :func:`trajectory_loss` divides by. Under DDP the ranks all-reduce them, so that each rank
    divides by its share of the whole batch's counts (SPEC 5 is per batch, not per rank)."""
    keep = predicted_actors(batch, aoi_only)
    steps = batch["gt_valid"][keep].sum()
    return torch.stack([steps, keep.sum()]).to(torch.float64)


def trajectory_loss(
    pred: Prediction,
    batch: Mapping[str, Tensor],
    totals: Optional[Tuple[float, float]] = None,
    aoi_only: bool = False,
) -> LossTerms:
    """SPEC 5: ``L_pos`` = SmoothL1 (beta 1, summed over x and y) of the best mode over valid
    steps, summed over predicted actors and divided by their valid steps; ``L_cls`` =
    cross-entropy of the logits against the best mode, averaged over predicted actors. A batch
    with no predicted actor gives zero losses (still connected to the graph).

    ``totals`` = (valid steps, predicted actors) to divide by instead of this batch's own: under
    DDP, where the gradients are averaged over ``world`` ranks, each rank passes the whole
    batch's :func:`loss_counts` divided by ``world``; the averaged gradient is then the one of
    the whole batch's loss. ``aoi_only``: see :func:`predicted_actors`."""
    keep = predicted_actors(batch, aoi_only)
    traj, logits = pred.traj[keep], pred.logits[keep]
    gt, valid = batch["gt_future"][keep], batch["gt_valid"][keep]
    n = int(keep.sum())
    if n == 0:
        zero = pred.traj.sum() * 0.0 + pred.logits.sum() * 0.0
        return LossTerms(zero, zero, zero, 0, 0)
    m = best_mode(traj, gt, valid)
    best = traj[torch.arange(n, device=traj.device), m]  # [n, H, 2]
    per_step = F.smooth_l1_loss(best, gt, beta=1.0, reduction="none").sum(dim=2)  # [n, H]
    steps = int(valid.sum())
    step_total, actor_total = (steps, n) if totals is None else totals
    pos = (per_step * valid).sum() / step_total
    cls = F.cross_entropy(logits, m, reduction="sum") / actor_total
    return LossTerms(pos + cls, pos, cls, n, steps)
