"""The export a Rust engine loads: ``model.safetensors`` + ``model.json`` (SPEC section 6).

A folder holding ``model.safetensors`` (the f32 weights, named by the PyTorch state-dict keys)
and ``model.json`` (the format tag, every architecture parameter with the derived facts a loader
needs (:mod:`.architecture`), a listing of every tensor, the training configuration and the
source checkpoint). The format is documented in ``docs/export-format.md``; the names both sides
share are in :mod:`.files`.

``python -m cooptraj.export CKPT --out DIR`` (:mod:`.cli`) writes an export from a training
checkpoint (:mod:`.writer`: :func:`export_checkpoint`, :func:`export_model`); :func:`load_export`
(:mod:`.reader`) reads one back into a :class:`~cooptraj.nn.CoopTrajNet`, and
:func:`cooptraj.load_model` (:mod:`.stored_model`) takes either an export or a checkpoint.
"""

from .architecture import architecture_dict
from .cli import main
from .files import (
    EXPORT_FORMAT,
    EXPORT_FORMAT_VERSION,
    JSON_FILE,
    WEIGHTS_FILE,
    ExportError,
)
from .reader import load_export
from .writer import ExportResult, export_checkpoint, export_model

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_FORMAT_VERSION",
    "ExportError",
    "ExportResult",
    "JSON_FILE",
    "WEIGHTS_FILE",
    "architecture_dict",
    "export_checkpoint",
    "export_model",
    "load_export",
    "main",
]
