"""The export a Rust engine loads (SPEC section 6): a folder holding ``model.safetensors`` (the
f32 weights, named by the PyTorch state-dict keys) and ``model.json`` (the format tag, every
architecture parameter with the derived facts a loader needs, a listing of every tensor, the
training configuration and the source checkpoint). The format is documented in
``docs/export-format.md``.

``python -m cooptraj.export CKPT --out DIR`` writes an export from a training checkpoint;
:func:`load_export` reads one back into a :class:`~cooptraj.nn.CoopTrajNet`.

Decisions:

- Every state-dict entry must be floating point; other float precisions are cast to f32 (the
  network has none: its state dict is all f32 parameters, no buffers). A non-floating entry
  (an integer or boolean buffer) is refused with an error naming it: the Rust loader reads
  F32 only.
- ``model.json`` records the size and sha256 of the ``model.safetensors`` written with it, so a
  folder whose two files come from different exports is an error, never a silent mix.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import secrets
import sys
import warnings
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

# The CLI's output stays its own: PyG's import-time notice on torch 2.15 is about PyG's
# internals, nothing a user of this command can act on.
if __name__ == "__main__":
    warnings.filterwarnings(
        "ignore", message=r"`torch\.jit\.script` is deprecated", category=FutureWarning
    )

import torch  # noqa: E402
from torch import Tensor, nn  # noqa: E402

from .nn.config import ModelConfig  # noqa: E402
from .nn.model import NOW_STEP, CoopTrajNet  # noqa: E402
from .provenance import portable_config  # noqa: E402
from .train.checkpoint import CheckpointError  # noqa: E402
from .train.checkpoint import load_model as load_checkpoint_model  # noqa: E402

__all__ = [
    "EXPORT_FORMAT",
    "EXPORT_FORMAT_VERSION",
    "ExportError",
    "ExportResult",
    "architecture_dict",
    "export_checkpoint",
    "export_model",
    "load_export",
    "main",
]

#: The ``format`` tag of ``model.json``.
EXPORT_FORMAT = "cooptraj-model"
#: Bumped when the meaning or layout of either file changes.
EXPORT_FORMAT_VERSION = 1
WEIGHTS_FILE = "model.safetensors"
JSON_FILE = "model.json"

PathLike = Union[str, "os.PathLike[str]"]

#: torch dtype -> safetensors dtype name (only F32 is ever written).
_DTYPE_NAMES = {torch.float32: "F32"}

#: Source and target node kinds of the fusion modules (the letters of their names).
_NODE_KINDS = {"a": "actor", "l": "lane", "p": "path", "t": "traj"}


class ExportError(ValueError):
    """An export folder that is missing a file, of another format or version, or whose weights
    do not fit its architecture; or a model that cannot be exported. Messages name the file."""


@dataclasses.dataclass(frozen=True)
class ExportResult:
    """What :func:`export_model` wrote."""

    weights: Path
    json: Path
    parameters: int
    weights_bytes: int


# --------------------------------------------------------------------------------------------
# model.json contents


def architecture_dict(model: CoopTrajNet) -> Dict[str, Any]:
    """``model.json``'s ``architecture``: every :class:`ModelConfig` field (``to_dict``) and the
    facts derived from them and from the built modules (relation names, per-module edge
    feature widths, GroupNorm eps, GATv2 settings, head and output layout)."""
    c = model.config
    out: Dict[str, Any] = c.to_dict()
    out["now_step"] = NOW_STEP
    out["tcn"] = {
        "input_channels": ["dx", "dy", "valid"],
        "sequence_steps": c.history_steps + c.future_steps,
        "widths": [3, c.d // 2, c.d, c.d],
        "kernel_size": 3,
        "dilations": list(c.tcn_dilations),
        "padding": list(c.tcn_dilations),
        "padding_mode": "zeros",
        "bias": False,
        "residual_on_layer": 2,
        "zero_future_input": c.baseline,
    }
    out["encoders"] = {
        "lane": {
            "pos_inputs": ["ctr_x", "ctr_y"],
            "feat_inputs": ["vec_x", "vec_y", "turn_left", "turn_right", "control", "intersect"],
        },
        "path": (
            {"pos_inputs": ["pos_x", "pos_y"], "feat_inputs": ["vec_x", "vec_y"]}
            if c.uses_paths
            else None
        ),
    }
    out["uses_paths"] = c.uses_paths
    out["lane_relations"] = list(model.mapnet.relation_names)
    out["path_relations"] = [f"pre{k}" for k in range(c.path_dilations)] + [
        f"suc{k}" for k in range(c.path_dilations)
    ]
    out["lane_relation_arrays"] = [f"lane_{r}" for r in out["lane_relations"]]
    out["path_relation_arrays"] = [f"path_{r}" for r in out["path_relations"]]
    fusion: Dict[str, Any] = {}
    gat_settings: List[Dict[str, Any]] = []
    for name in c.modules:
        if name in ("l2l", "p2p"):
            continue
        module = getattr(model, name)
        att = module.att[0]
        edge_dim = int(att.edge_dim)
        fusion[name] = {
            "source": _NODE_KINDS[name[0]],
            "target": _NODE_KINDS[name[2]],
            "edge_index_array": f"edge_{name}",
            "edge_attr_array": f"edge_{name}_attr",
            "edge_dim": edge_dim,
            "edge_features": ["dx", "dy", "dist"] + (["t_over_H"] if edge_dim == 4 else []),
            "layers": len(module.att),
            "threshold_m": c.thresholds_m.get(name),
        }
        for a in module.att:
            gat_settings.append(
                {
                    "heads": int(a.heads),
                    "out_channels": int(a.out_channels),
                    "concat": bool(a.concat),
                    "negative_slope": float(a.negative_slope),
                    "add_self_loops": bool(a.add_self_loops),
                    "share_weights": bool(a.share_weights),
                    "residual": bool(getattr(a, "residual", False)),
                    "dropout": float(a.dropout),
                }
            )
    out["fusion"] = fusion
    gat = _one_setting(gat_settings, "GATv2Conv settings")
    out["gatv2"] = {
        **(
            gat
            or {
                "heads": c.heads,
                "out_channels": c.head_dim,
                "concat": True,
                "negative_slope": 0.2,
                "add_self_loops": False,
                "share_weights": False,
                "residual": False,
                "dropout": 0.0,
            }
        ),
        "lin_edge_bias": False,
        "softmax": "per target over incoming edges, max-subtracted, + 1e-16 in the denominator",
        "softmax_denominator_eps": 1e-16,
        "no_incoming_edge_output": "bias",
    }
    norms = [m for m in model.modules() if isinstance(m, nn.GroupNorm)]
    norm = _one_setting(
        [{"num_groups": int(m.num_groups), "eps": float(m.eps), "affine": m.affine} for m in norms],
        "GroupNorm settings",
    )
    out["group_norm"] = norm
    m, h = c.modes, c.future_steps
    out["head"] = {
        "widths": [c.d, c.head_width, m * h * 2 + m],
        "activation": "relu",
    }
    out["output"] = {
        "width": m * h * 2 + m,
        "trajectories": {
            "offset": 0,
            "length": m * h * 2,
            "shape": [m, h, 2],
            "axes": ["mode", "step", "xy"],
            "meaning": "offsets from the actor's step-19 position, local frame, metres",
        },
        "logits": {
            "offset": m * h * 2,
            "length": m,
            "shape": [m],
            "meaning": "mode logits; softmax over the M modes gives the probabilities",
        },
    }
    return out


def _one_setting(settings: Sequence[Dict[str, Any]], what: str) -> Optional[Dict[str, Any]]:
    """The setting all the modules share (the format records one), or None if there are none."""
    if not settings:
        return None
    first = settings[0]
    for s in settings[1:]:
        if s != first:
            raise ExportError(f"the model's {what} differ between layers: {first} vs {s}")
    return dict(first)


def _jsonable(value: Any) -> Any:
    """A JSON-safe copy: tuples and sets as lists, paths and other objects as strings, NumPy /
    torch scalars as numbers, non-finite floats as the strings "nan", "inf", "-inf"."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (set, frozenset)):
        return sorted((_jsonable(v) for v in value), key=repr)
    if isinstance(value, Tensor) and value.numel() == 1:
        return _jsonable(value.item())
    if hasattr(value, "item") and callable(value.item):  # NumPy scalars
        try:
            return _jsonable(value.item())
        except (TypeError, ValueError):
            pass
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _jsonable(dataclasses.asdict(value))
    return str(value)


def _portable_training(training: Optional[Mapping[str, Any]]) -> Dict[str, Any]:
    """``model.json``'s ``training``: the given entry (default: nothing known), its
    configuration's paths relative to the current folder (:mod:`cooptraj.provenance`)."""
    if training is None:
        return {"config": {}, "step": None, "samples_seen": None}
    out = dict(training)
    if isinstance(out.get("config"), Mapping):
        out["config"] = portable_config(out["config"])
    return out


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _weights_of(model: nn.Module) -> Dict[str, Tensor]:
    """The state dict as contiguous CPU f32 tensors with their own storage (safetensors refuses
    shared storage), in state-dict order."""
    out: Dict[str, Tensor] = {}
    for name, t in model.state_dict().items():
        if not t.is_floating_point():
            raise ExportError(
                f"state-dict entry {name!r} is {t.dtype}, not floating point; the export holds "
                "F32 tensors only"
            )
        out[name] = t.detach().to("cpu", torch.float32).contiguous().clone()
    return out


# --------------------------------------------------------------------------------------------
# writing


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def export_model(
    model: CoopTrajNet,
    out_dir: PathLike,
    *,
    training: Optional[Mapping[str, Any]] = None,
    source: Optional[Mapping[str, Any]] = None,
) -> ExportResult:
    """Writes ``out_dir/model.safetensors`` and ``out_dir/model.json`` for ``model``.

    ``training`` and ``source`` become the JSON's ``training`` and ``source`` entries (defaults
    ``{"config": {}, "step": None, "samples_seen": None}`` and ``{}``). Both files are written
    to temporary files in ``out_dir`` (created if missing) and renamed into place only once both
    are complete: the weights first, then the JSON, whose recorded sha256 of the weights makes a
    folder interrupted between the two renames an error on loading, not a mixed model."""
    from safetensors.torch import save_file

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ExportError(f"{out}: exists and is not a folder")
    weights = _weights_of(model)
    doc: Dict[str, Any] = {
        "format": EXPORT_FORMAT,
        "format_version": EXPORT_FORMAT_VERSION,
        "architecture": architecture_dict(model),
        "tensors": {
            name: {"shape": list(t.shape), "dtype": _DTYPE_NAMES[t.dtype]}
            for name, t in weights.items()
        },
        "parameters": sum(t.numel() for t in weights.values()),
        "training": _jsonable(_portable_training(training)),
        "source": _jsonable(dict(source or {})),
    }
    out.mkdir(parents=True, exist_ok=True)
    tag = f".tmp-{os.getpid()}-{secrets.token_hex(4)}"  # unique per writer, even per thread
    tmp_weights = out / f".{WEIGHTS_FILE}{tag}"
    tmp_json = out / f".{JSON_FILE}{tag}"
    try:
        save_file(
            weights,
            str(tmp_weights),
            metadata={"format": EXPORT_FORMAT, "format_version": str(EXPORT_FORMAT_VERSION)},
        )
        with open(tmp_weights, "rb+") as f:
            os.fsync(f.fileno())
        size = tmp_weights.stat().st_size
        doc["weights"] = {"file": WEIGHTS_FILE, "bytes": size, "sha256": _sha256(tmp_weights)}
        with open(tmp_json, "w") as f:
            json.dump(doc, f, indent=2, allow_nan=False)
            f.write("\n")
            f.flush()
            os.fsync(f.fileno())
        # safetensors creates its file 0600; give it the mode the JSON got from the umask
        os.chmod(tmp_weights, tmp_json.stat().st_mode & 0o777)
        os.replace(tmp_weights, out / WEIGHTS_FILE)
        os.replace(tmp_json, out / JSON_FILE)
        _fsync_dir(out)
    finally:
        for tmp in (tmp_weights, tmp_json):
            try:
                tmp.unlink()
            except FileNotFoundError:
                pass
    return ExportResult(
        weights=out / WEIGHTS_FILE,
        json=out / JSON_FILE,
        parameters=doc["parameters"],
        weights_bytes=size,
    )


def export_checkpoint(checkpoint: PathLike, out_dir: PathLike) -> ExportResult:
    """Exports the model of a training checkpoint (:mod:`cooptraj.train.checkpoint`) to ``out_dir``.
    The weights are first loaded into the network their configuration builds, so a checkpoint
    whose weights do not fit is refused before anything is written."""
    path = Path(checkpoint)
    model, state = load_checkpoint_model(path)
    train_config = state.get("train_config")
    training: Dict[str, Any] = {
        "config": dict(train_config) if isinstance(train_config, Mapping) else {},
        "step": state.get("step"),
        "samples_seen": state.get("samples_seen"),
    }
    from . import __version__

    source = {
        "checkpoint": path.name,
        "sha256": _sha256(path),
        "checkpoint_format": state.get("format"),
        "cooptraj_version": __version__,
        "torch_version": torch.__version__,
    }
    return export_model(model, out_dir, training=training, source=source)


# --------------------------------------------------------------------------------------------
# reading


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
    if version != EXPORT_FORMAT_VERSION or isinstance(version, bool):
        raise ExportError(
            f"{path}: unsupported format_version {version!r}; this cooptraj reads "
            f"format_version {EXPORT_FORMAT_VERSION}"
        )
    for key in ("architecture", "tensors", "weights"):
        if not isinstance(doc.get(key), dict):
            raise ExportError(f"{path}: no {key!r} object")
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


# --------------------------------------------------------------------------------------------
# command line


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m cooptraj.export CKPT --out DIR``."""
    parser = argparse.ArgumentParser(
        prog="python -m cooptraj.export",
        description="Write a trained network as DIR/model.safetensors + DIR/model.json "
        "(docs/export-format.md) from a training checkpoint.",
    )
    parser.add_argument("checkpoint", metavar="CKPT", help="training checkpoint file")
    parser.add_argument("--out", metavar="DIR", required=True, help="export folder")
    args = parser.parse_args(argv)
    try:
        result = export_checkpoint(args.checkpoint, args.out)
    except (CheckpointError, ExportError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {result.weights} ({result.weights_bytes / 1e6:.1f} MB)")
    print(f"wrote {result.json}")
    print(f"parameters: {result.parameters:,}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
