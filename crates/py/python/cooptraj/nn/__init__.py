"""The network of SPEC section 4 in plain PyTorch (its GATv2 is :mod:`.gatv2`, not PyG's):
configuration, layers and the model; and the AOI metrics of SPEC section 7 (:mod:`.metrics`),
which training validation and evaluation share."""

from ..dependencies import import_optional

import_optional("torch", "torch", "cooptraj.nn (the network)")

from .config import (  # noqa: E402 (after the torch check)
    ARCHITECTURE_RANGES,
    FUSION_MODULES,
    MODULE_ORDER,
    PRESETS,
    ModelConfig,
    config_from_preset,
)
from .model import CoopTrajNet, Prediction, count_parameters  # noqa: E402

__all__ = [
    "ARCHITECTURE_RANGES",
    "FUSION_MODULES",
    "MODULE_ORDER",
    "PRESETS",
    "CoopTrajNet",
    "ModelConfig",
    "Prediction",
    "config_from_preset",
    "count_parameters",
]
