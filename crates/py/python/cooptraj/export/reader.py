"""Reading an export back: :func:`load_export` checks the format tag and version, the
architecture's derived facts against its parameters, every tensor's name, shape and dtype in
both files against the network's state dict, and the recorded size and sha256 of the weights
(so a folder whose two files come from different exports is an error, never a silent mix)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import torch
from torch import Tensor

from ..nn.config import ModelConfig
from ..nn.model import CoopTrajNet
from .architecture import architecture_dict
from .files import (
    _DTYPE_NAMES,
    EXPORT_FORMAT,
    JSON_FILE,
    READABLE_FORMAT_VERSIONS,
    WEIGHTS_FILE,
    ExportError,
    PathLike,
    _sha256,
)

__all__ = ["load_export"]


def _first_mismatch(
    expected: Mapping[str, Tuple[List[int], str]],
    found: Mapping[str, Tuple[List[int], str]],
) -> Optional[str]:
    """The first difference, in the expected (state-dict) order, then unexpected names."""
    for name, (shape, dtype) in expected.items():
        if name not in found:
            return f"tensor {name!r} is missing (expected shape {shape}, {dtype})"
        got_shape, got_dtype = found[name]
        if list(got_shape) != list(shape):
            return f"tensor {name!r} has shape {list(got_shape)}, expected {shape}"
        if got_dtype != dtype:
            return f"tensor {name!r} has dtype {got_dtype}, expected {dtype}"
    unexpected = [n for n in found if n not in expected]
    if unexpected:
        return f"unexpected tensor {unexpected[0]!r} (the architecture has no such weight)"
    return None


def _read_json(path: Path) -> Dict[str, Any]:
    if not path.is_file():
        raise ExportError(f"{path}: no such file (an export folder holds {JSON_FILE})")
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ExportError(f"{path}: not valid JSON (truncated or corrupt?): {e}") from None
    if not isinstance(doc, dict):
        raise ExportError(f"{path}: expected a JSON object, found {type(doc).__name__}")
    if doc.get("format") != EXPORT_FORMAT:
        raise ExportError(f"{path}: format {doc.get('format')!r}, expected {EXPORT_FORMAT!r}")
    version = doc.get("format_version")
    if version not in READABLE_FORMAT_VERSIONS or isinstance(version, bool):
        raise ExportError(
            f"{path}: unsupported format_version {version!r}; this cooptraj reads "
            f"format_version {' and '.join(map(str, READABLE_FORMAT_VERSIONS))}"
        )
    for key in ("architecture", "tensors", "weights"):
        if not isinstance(doc.get(key), dict):
            raise ExportError(f"{path}: no {key!r} object")
    if version == 1:  # before a2a_reads: every such export's A2A read the module's entry
        if "a2a_reads" in doc["architecture"]:
            raise ExportError(f"{path}: format_version 1 has no architecture 'a2a_reads'")
        doc["architecture"]["a2a_reads"] = "module_entry"
    return doc


def load_export(
    path: PathLike, map_location: Optional[Union[str, torch.device]] = "cpu"
) -> Tuple[CoopTrajNet, Dict[str, Any]]:
    """The network of an export folder (in eval mode, on ``map_location``) and its
    ``model.json`` as a dict.

    Checks the format tag and version; that the architecture's derived facts agree with the
    ones its parameters give; and every tensor name, shape and dtype of both the JSON listing
    and ``model.safetensors`` against the network's state dict, reporting the first mismatch by
    tensor name. Errors are :class:`ExportError` naming the file."""
    from safetensors import SafetensorError, safe_open

    folder = Path(path)
    if not folder.is_dir():
        raise ExportError(f"{folder}: no such export folder")
    json_path = folder / JSON_FILE
    weights_path = folder / WEIGHTS_FILE
    doc = _read_json(json_path)
    arch = doc["architecture"]
    fields = {f.name for f in dataclasses.fields(ModelConfig)}
    missing = sorted(fields - set(arch))
    if missing:
        raise ExportError(f"{json_path}: architecture lacks {missing}")
    try:
        config = ModelConfig.from_dict({k: v for k, v in arch.items() if k in fields})
    except (TypeError, ValueError) as e:
        raise ExportError(f"{json_path}: architecture: {e}") from None
    model = CoopTrajNet(config)
    derived = json.loads(json.dumps(architecture_dict(model)))
    for key, value in derived.items():
        if key not in arch:
            raise ExportError(f"{json_path}: architecture lacks {key!r}")
        if arch[key] != value:
            raise ExportError(
                f"{json_path}: architecture {key!r} is {arch[key]!r}, but the architecture "
                f"parameters give {value!r}"
            )
    unknown = sorted(set(arch) - set(derived))
    if unknown:
        raise ExportError(f"{json_path}: unknown architecture keys {unknown}")

    expected = {
        name: (list(t.shape), _DTYPE_NAMES.get(t.dtype, str(t.dtype)))
        for name, t in model.state_dict().items()
    }
    listed: Dict[str, Tuple[List[int], str]] = {}
    for name, entry in doc["tensors"].items():
        if (
            not isinstance(entry, dict)
            or not isinstance(entry.get("shape"), list)
            or not isinstance(entry.get("dtype"), str)
        ):
            raise ExportError(f"{json_path}: tensors[{name!r}] needs a 'shape' list and a 'dtype'")
        listed[name] = (list(entry["shape"]), entry["dtype"])
    problem = _first_mismatch(expected, listed)
    if problem:
        raise ExportError(f"{json_path}: {problem}")

    if not weights_path.is_file():
        raise ExportError(f"{weights_path}: no such file (an export folder holds {WEIGHTS_FILE})")
    state: Dict[str, Tensor] = {}
    try:
        with safe_open(str(weights_path), framework="pt", device="cpu") as f:
            stored = {}
            for name in f.keys():
                s = f.get_slice(name)
                stored[name] = (list(s.get_shape()), s.get_dtype())
            problem = _first_mismatch(expected, stored)
            if problem:
                raise ExportError(f"{weights_path}: {problem}")
            for name in expected:
                state[name] = f.get_tensor(name)
    except SafetensorError as e:
        raise ExportError(
            f"{weights_path}: not a readable safetensors file (truncated or corrupt?): {e}"
        ) from None

    record = doc["weights"]
    size = weights_path.stat().st_size
    if record.get("bytes") != size:
        raise ExportError(
            f"{weights_path}: {size} bytes, but {json_path.name} records {record.get('bytes')} "
            "(the two files come from different exports, or one was cut short)"
        )
    if record.get("sha256") != _sha256(weights_path):
        raise ExportError(
            f"{weights_path}: sha256 differs from the one {json_path.name} records (the two "
            "files come from different exports)"
        )
    model.load_state_dict(state, strict=True)
    if map_location is not None:
        model.to(map_location)
    model.eval()
    return model, doc
