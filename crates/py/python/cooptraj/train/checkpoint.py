"""Training checkpoints: one ``torch.save`` file holding the model, optimiser, scheduler, step,
RNG states and both configurations, written atomically. :func:`load_model` reads the model out
of a checkpoint for evaluation and export."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Tuple, Union

import torch

from ..nn.config import ModelConfig
from ..nn.model import CoopTrajNet

__all__ = [
    "CHECKPOINT_FORMAT",
    "CheckpointError",
    "checkpoint_model_config",
    "load_checkpoint",
    "load_model",
    "save_checkpoint",
]

#: Bumped when the layout of the file changes.
CHECKPOINT_FORMAT = "cooptraj-checkpoint-1"

PathLike = Union[str, "os.PathLike[str]"]


class CheckpointError(ValueError):
    """A checkpoint that is missing, of another format, or does not fit the model asked for."""


def save_checkpoint(path: PathLike, state: Mapping[str, Any]) -> None:
    """Writes ``state`` (which must hold ``model_config``, a :class:`ModelConfig` dict, and
    ``model``, a state dict) with the format tag, to a temporary file renamed into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    torch.save({"format": CHECKPOINT_FORMAT, **state}, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: PathLike, map_location: Optional[str] = "cpu") -> Dict[str, Any]:
    """Reads a checkpoint written by :func:`save_checkpoint`; errors name the file."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        state = torch.load(path, map_location=map_location, weights_only=False)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file
        raise CheckpointError(f"{path}: not a readable checkpoint: {e}") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        found = state.get("format") if isinstance(state, dict) else type(state).__name__
        raise CheckpointError(f"{path}: format {found!r}, expected {CHECKPOINT_FORMAT!r}")
    for key in ("model_config", "model"):
        if key not in state:
            raise CheckpointError(f"{path}: no {key!r} entry")
    return state


def checkpoint_model_config(
    state: Mapping[str, Any], path: PathLike, expect: Optional[ModelConfig] = None
) -> ModelConfig:
    """The model configuration stored in a checkpoint. With ``expect``, another configuration is
    an error naming the differing fields as ``{field: (checkpoint's, expected)}``."""
    saved = dict(state["model_config"])
    # Checkpoints written before the field existed trained A2A over its entry's actors.
    saved.setdefault("a2a_reads", "module_entry")
    try:
        config = ModelConfig.from_dict(saved)
    except (TypeError, ValueError) as e:
        raise CheckpointError(f"{path}: {e}") from None
    if expect is not None and config != expect:
        raise CheckpointError(
            f"{path}: the checkpoint's model configuration differs from the one expected "
            f"(checkpoint, expected): {config.differences(expect)}"
        )
    return config


def load_model(
    path: PathLike, expect: Optional[ModelConfig] = None, map_location: Optional[str] = "cpu"
) -> Tuple[CoopTrajNet, Dict[str, Any]]:
    """The model of a checkpoint (in eval mode) and the whole checkpoint dict. With ``expect``,
    a checkpoint of another model configuration is an error naming the differing fields."""
    state = load_checkpoint(path, map_location)
    model = CoopTrajNet(checkpoint_model_config(state, path, expect))
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as e:
        raise CheckpointError(f"{path}: weights do not fit the configuration: {e}") from None
    model.eval()
    return model, state
