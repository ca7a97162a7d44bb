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

import sys
import warnings

# The CLI's output stays its own: PyG's import-time notice on torch 2.15 is about PyG's
# internals, nothing a user of this command can act on. ``python -m cooptraj.export`` imports
# this package before it runs ``__main__.py``, with ``sys.argv[0]`` set to "-m" meanwhile.
if sys.argv[:1] == ["-m"]:
    warnings.filterwarnings(
        "ignore", message=r"`torch\.jit\.script` is deprecated", category=FutureWarning
    )

from .architecture import architecture_dict  # noqa: E402
from .cli import main  # noqa: E402
from .files import (  # noqa: E402
    EXPORT_FORMAT,
    EXPORT_FORMAT_VERSION,
    JSON_FILE,
    WEIGHTS_FILE,
    ExportError,
)
from .reader import load_export  # noqa: E402
from .writer import ExportResult, export_checkpoint, export_model  # noqa: E402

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
