"""Running a model over the scenes of one evaluation setting: per-scene AOI errors at K = 6 and
K = 1 (:func:`cooptraj.nn.metrics.aoi_errors`) and the Table I metric columns."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Dict, List, Optional, Sequence

import numpy as np
import torch

from ..data import to_torch
from ..nn.metrics import AoiErrors, aoi_errors, summarise
from ..nn.model import CoopTrajNet
from .configs import METRIC_COLUMNS, DataSource, EvalConfig

if TYPE_CHECKING:  # pragma: no cover
    from tqdm import tqdm

__all__ = ["METRIC_COLUMNS", "ConfigResult", "evaluate_config", "batches_of"]


@dataclass
class ConfigResult:
    """The errors of one setting: ``k6`` and ``k1`` per counted scene (an AOI with all 30
    future steps observed), ``scene_names`` of those scenes, and ``scenes`` (how many scenes were
    run, counted or not)."""

    config: EvalConfig
    k6: AoiErrors
    k1: AoiErrors
    scene_names: List[str]
    scenes: int

    @property
    def counted(self) -> int:
        """Scenes whose AOI entered the metrics."""
        return len(self.scene_names)

    def metrics(self) -> Dict[str, float]:
        """The Table I columns (:data:`METRIC_COLUMNS`); MR as a fraction."""
        s6, s1 = summarise(self.k6), summarise(self.k1)
        return {
            "minADE@6": s6["minADE"],
            "minFDE@6": s6["minFDE"],
            "MR@6": s6["MR"],
            "brier-minFDE@6": s6["brier_minFDE"],
            "minADE@1": s1["minADE"],
            "minFDE@1": s1["minFDE"],
            "MR@1": s1["MR"],
        }


def batches_of(indices: Sequence[int], batch_size: int) -> List[List[int]]:
    """``indices`` cut into consecutive batches of at most ``batch_size``."""
    return [list(indices[i : i + batch_size]) for i in range(0, len(indices), batch_size)]


def _cat(parts: List[AoiErrors]) -> AoiErrors:
    return AoiErrors(
        *(torch.cat([getattr(p, f) for p in parts]) for f in ("ade", "fde", "miss", "brier_fde"))
    )


@torch.no_grad()
def evaluate_config(
    model: CoopTrajNet,
    source: DataSource,
    config: EvalConfig,
    *,
    seed: int,
    batch_size: int,
    threads: int,
    device: str = "cpu",
    progress: "Optional[tqdm]" = None,
) -> ConfigResult:
    """Runs ``model`` (in eval mode, on ``device``, where its parameters are) on every scene of
    ``source`` under ``config``, in index order, batch by batch; ``progress`` advances by one per
    batch."""
    model.eval()
    dataset = source.dataset(config, seed)
    indices = source.indices(dataset)
    k6: List[AoiErrors] = []
    k1: List[AoiErrors] = []
    names: List[str] = []
    for idx in batches_of(indices, batch_size):
        arrays = dataset.batch(idx, threads)
        batch = to_torch(arrays, device)
        pred = model(batch)
        k6.append(aoi_errors(pred, batch, 6))
        k1.append(aoi_errors(pred, batch, 1))
        first = np.asarray(arrays["actor_ptr"][:-1])
        counted = np.asarray(arrays["gt_valid"])[first].all(axis=1)
        names += [str(n) for n, c in zip(arrays["scene_names"], counted) if c]
        if progress is not None:
            progress.update(1)
    if not k6:
        empty = AoiErrors(*(torch.zeros(0) for _ in range(4)))
        k6, k1 = [empty], [empty]
    return ConfigResult(config, _cat(k6), _cat(k1), names, len(indices))
