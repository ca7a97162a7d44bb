"""Validation during training: K=6 minADE / minFDE / MR and K=1 minFDE of the AOI at the
paper's configurations I (theta 0), III (theta_gt 1, theta_type 1), IV (theta_AOI) and VI
(theta_gt 1, theta_type 1, theta_AOI), all with beta 1, on one fixed subset of validation
scenes, and the gaps III - I and VI - IV of minFDE at K=6 and K=1 (what the cooperative
information buys).

Every configuration is an eval-mode dataset with its own fixed seed, so a validation pass gives
the same graphs whatever the step; the model runs in eval mode under ``torch.no_grad``. With
several ranks each evaluates its share ``r::world`` of the subset and the sums are reduced."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence

import torch

from ..data import ArgoverseDataset
from ..nn.metrics import aoi_errors
from ..nn.model import CoopTrajNet
from .data import TABLE_DRAWS, SceneFolder, eval_batches, to_device
from .ddp import Dist, sum_over_ranks

__all__ = ["VAL_CONFIGS", "Validator", "validation_columns"]

#: The validation seed of each Table I configuration validated.
_VAL_SEEDS = {"I": 1001, "III": 1003, "IV": 1004, "VI": 1006}
#: The paper's table configurations validated: (theta_gt, theta_type, theta_aoi, seed).
VAL_CONFIGS: Dict[str, Dict[str, object]] = {
    name: dict(zip(("theta_gt", "theta_type", "theta_aoi"), TABLE_DRAWS[name]), seed=seed)
    for name, seed in _VAL_SEEDS.items()
}
#: The gaps logged: (name, configuration, minus configuration), of minFDE at K=6 and K=1.
GAPS = tuple(
    (f"gap_{a}_{b}_minFDE{k}", a, b, k) for k in (6, 1) for a, b in (("III", "I"), ("VI", "IV"))
)
_METRICS = ("minADE6", "minFDE6", "MR6", "minFDE1")


def validation_columns() -> List[str]:
    """The log columns a validation pass fills, in order."""
    cols = [f"val_{c}_{m}" for c in VAL_CONFIGS for m in _METRICS]
    return cols + [g[0] for g in GAPS]


@dataclass
class Validator:
    """Evaluates a model on ``indices`` of ``folder`` at :data:`VAL_CONFIGS`."""

    folder: SceneFolder
    indices: Sequence[int]
    batch_size: int
    threads: Optional[int]
    device: str
    dist: Dist

    def __post_init__(self) -> None:
        self.datasets = {
            name: self.folder.dataset(mode="eval", beta=1.0, **cfg)  # type: ignore[arg-type]
            for name, cfg in VAL_CONFIGS.items()
        }
        self.datasets["I"].load_maps()

    def __call__(self, model: CoopTrajNet) -> Dict[str, float]:
        was_training = model.training
        model.eval()
        share = list(self.indices)[self.dist.rank :: self.dist.world]
        out: Dict[str, float] = {}
        try:
            with torch.no_grad():
                for name, ds in self.datasets.items():
                    out.update(self._one(model, name, ds, share))
        finally:
            model.train(was_training)
        for gap, a, b, k in GAPS:
            out[gap] = out[f"val_{a}_minFDE{k}"] - out[f"val_{b}_minFDE{k}"]
        return out

    def _one(
        self, model: CoopTrajNet, name: str, ds: ArgoverseDataset, share: List[int]
    ) -> Dict[str, float]:
        # sums of ade@6, fde@6, miss@6, fde@1 and the number of AOIs, in f64
        sums = torch.zeros(5, dtype=torch.float64, device=self.device)
        for batch in eval_batches(ds, share, self.batch_size, self.threads):
            batch = to_device(batch, self.device)
            pred = model(batch)
            e, one = aoi_errors(pred, batch, 6), aoi_errors(pred, batch, 1)
            sums += torch.stack(
                [
                    e.ade.sum(),
                    e.fde.sum(),
                    e.miss.sum(),
                    one.fde.sum(),
                    torch.tensor(float(e.ade.numel()), device=e.ade.device),
                ]
            ).to(sums)
        sums = sum_over_ranks(sums, self.dist).cpu()
        n = float(sums[4])
        mean = (sums[:4] / n).tolist() if n > 0 else [float("nan")] * 4
        return {f"val_{name}_{m}": v for m, v in zip(_METRICS, mean)}
