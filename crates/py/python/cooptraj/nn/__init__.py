"""The network of SPEC section 4 in PyTorch + PyG: configuration, layers and the model; and the
AOI metrics of SPEC section 7 (:mod:`.metrics`), which training validation and evaluation share."""

from .config import (
    ARCHITECTURE_RANGES,
    FUSION_MODULES,
    MODULE_ORDER,
    PRESETS,
    ModelConfig,
    config_from_preset,
)
from .model import CoopTrajNet, Prediction, count_parameters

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
