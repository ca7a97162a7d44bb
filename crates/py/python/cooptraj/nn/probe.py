"""What the parity checks of the Rust engine need from the PyTorch side: every module's output
of one forward pass (:func:`module_outputs`), and a scene with its lanes taken out
(:func:`without_lanes`), the zero-lane case of the engine's tests."""

from __future__ import annotations

from typing import Any, Dict, Mapping

import numpy as np
import torch
from torch import Tensor

from .model import CoopTrajNet, Prediction

__all__ = ["TRACED", "module_outputs", "without_lanes"]

#: The modules whose outputs :func:`module_outputs` records, in forward order; those the model
#: lacks are skipped. The names are the Rust engine's trace names (``Model::predict_traced``).
TRACED = (
    "tcn",
    "lane_enc",
    "mapnet",
    "path_enc",
    "l2p",
    "p2p",
    "p2a",
    "a2l",
    "l2l",
    "t2l",
    "l2a",
    "a2a",
    "t2a",
    "head",
)


def module_outputs(
    model: CoopTrajNet, batch: Mapping[str, Tensor]
) -> "tuple[Prediction, Dict[str, Tensor]]":
    """The prediction of ``model`` on ``batch`` (no gradients) and each traced module's output:
    ``tcn`` [A, d, 50], node features [N, d] after each block, ``head`` [A, M * H * 2 + M]."""
    outputs: Dict[str, Tensor] = {}
    hooks = []
    for name in TRACED:
        module = getattr(model, name, None)
        if module is None:
            continue

        def hook(_m: Any, _i: Any, out: Tensor, name: str = name) -> None:
            outputs[name] = out.detach().clone()

        hooks.append(module.register_forward_hook(hook))
    try:
        with torch.no_grad():
            pred = model(batch)
    finally:
        for h in hooks:
            h.remove()
    return pred, outputs


def without_lanes(sample: Mapping[str, Any]) -> Dict[str, Any]:
    """``sample`` (a graph dict of ``docs/graph-format.md``) with no lane node: the lane arrays
    emptied, and every edge set touching lanes (lane relations, L2P, A2L, T2L, L2A) empty."""
    out = dict(sample)
    for name, value in sample.items():
        if name.startswith("lane_") and isinstance(value, np.ndarray):
            if name[5:].startswith(("pre", "suc", "left", "right")):
                out[name] = np.zeros((2, 0), dtype=np.int64)
            else:
                out[name] = value[:0]
    for kind in ("l2p", "a2l", "t2l", "l2a"):
        out[f"edge_{kind}"] = np.zeros((2, 0), dtype=np.int64)
        out[f"edge_{kind}_attr"] = sample[f"edge_{kind}_attr"][:0]
    return out
