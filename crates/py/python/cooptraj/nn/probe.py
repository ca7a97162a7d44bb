"""What the parity checks of the Rust engine need from the PyTorch side: a network with every
parameter random (:func:`random_model`), every module's output of one forward pass
(:func:`module_outputs`), and a scene with its lanes taken out (:func:`without_lanes`), the
zero-lane case of the engine's tests."""

from __future__ import annotations

import dataclasses
from typing import Any, Dict, Mapping, Union

import numpy as np
import torch
from torch import Tensor, nn

from .config import ModelConfig, config_from_preset
from .layers import set_impl
from .model import CoopTrajNet, Prediction

__all__ = ["TRACED", "module_outputs", "random_model", "randomise_parameters", "without_lanes"]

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


def randomise_parameters(model: nn.Module) -> None:
    """Makes every parameter of ``model`` random (from torch's generator), so that a parity check
    sees each one: those a module initialises to constants are redrawn, GroupNorm weights from
    U(0.5, 1.5) and every other one-dimensional parameter (GroupNorm and layer biases, among
    them GATv2's output bias, which is zero-initialised) from N(0, 0.1^2). The parameters of
    two or more dimensions (weight matrices, convolution kernels, GATv2's ``att``) keep the
    random draw of their module's initialisation; one that is constant raises ``ValueError``."""
    norm_weights = {
        id(m.weight) for m in model.modules() if isinstance(m, nn.GroupNorm) and m.affine
    }
    with torch.no_grad():
        for name, p in model.named_parameters():
            if p.dim() == 1:
                if id(p) in norm_weights:
                    p.copy_(torch.rand_like(p) + 0.5)
                else:
                    p.copy_(0.1 * torch.randn_like(p))
            elif p.numel() > 1 and bool((p == p.flatten()[0]).all()):
                raise ValueError(f"{name} {tuple(p.shape)} is initialised to a constant")


def random_model(preset: Union[str, ModelConfig], seed: int, baseline: bool = False) -> CoopTrajNet:
    """The network of ``preset`` (a preset's name or a configuration; the Baseline with
    ``baseline``) initialised from ``seed`` with :func:`randomise_parameters`, in eval mode and
    the reference form (``"plain"``)."""
    torch.manual_seed(seed)
    if isinstance(preset, str):
        config = config_from_preset(preset, baseline=baseline)
    else:
        config = dataclasses.replace(preset, baseline=baseline or preset.baseline)
    model = CoopTrajNet(config).eval()
    randomise_parameters(model)
    set_impl(model, "plain")
    return model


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
