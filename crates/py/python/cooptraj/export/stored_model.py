"""Loading a trained network from either form it is kept in: a training checkpoint file
(:mod:`cooptraj.train.checkpoint`) or an export folder (``model.safetensors`` + ``model.json``,
:mod:`cooptraj.export.reader`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Union

from ..nn.model import CoopTrajNet
from ..train.checkpoint import load_model as load_checkpoint_model
from .reader import load_export

__all__ = ["load_model"]


def load_model(path: Union[str, "os.PathLike[str]"], map_location: str = "cpu") -> CoopTrajNet:
    """The network stored at ``path``, in eval mode: an export folder, or a checkpoint file."""
    path = Path(path)
    if path.is_dir():
        return load_export(path, map_location=map_location)[0]
    return load_checkpoint_model(path, map_location=map_location)[0]
