"""What the writer and the reader of an export share: the two file names, the format tag and
version of ``model.json``, the dtype names of ``model.safetensors``, the sha256 that ties the two
files together, and :class:`ExportError`."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Union

import torch

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_FORMAT_VERSION",
    "JSON_FILE",
    "READABLE_FORMAT_VERSIONS",
    "WEIGHTS_FILE",
    "ExportError",
]

#: The ``format`` tag of ``model.json``.
EXPORT_FORMAT = "cooptraj-model"
#: Bumped when the meaning or layout of either file changes. Version 2 added the architecture's
#: ``a2a_reads``; version 1 files, which lack it, were all trained with ``"module_entry"``.
EXPORT_FORMAT_VERSION = 2
#: The versions this cooptraj reads.
READABLE_FORMAT_VERSIONS = (1, 2)
WEIGHTS_FILE = "model.safetensors"
JSON_FILE = "model.json"

#: torch dtype -> safetensors dtype name (only F32 is ever written).
_DTYPE_NAMES = {torch.float32: "F32"}

PathLike = Union[str, "os.PathLike[str]"]


class ExportError(ValueError):
    """An export folder that is missing a file, of another format or version, or whose weights
    do not fit its architecture; or a model that cannot be exported. Messages name the file."""


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
