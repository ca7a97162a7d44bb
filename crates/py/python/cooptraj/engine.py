"""The Rust inference engine from Python: :class:`Engine` runs an exported network (the folder
:func:`cooptraj.export.export_model` writes) on graph dicts on the CPU, without torch."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Union

import numpy as np

from . import _native

__all__ = ["Engine", "EnginePrediction"]


@dataclass(frozen=True)
class EnginePrediction:
    """Per actor of the input (all actors of a batch, in order): ``traj`` [A, M, H, 2] float32
    local-frame positions (metres), ``traj_city`` [A, M, H, 2] float64 city-frame positions,
    ``logits`` and ``probs`` [A, M] (each ``probs`` row sums to 1)."""

    traj: np.ndarray
    traj_city: np.ndarray
    logits: np.ndarray
    probs: np.ndarray


class Engine:
    """The network of the export folder ``path`` (``model.json`` + ``model.safetensors``), loaded
    by the Rust engine: weights memory-mapped and checked tensor by tensor against the
    architecture, so a bad file raises :class:`~cooptraj.errors.WeightsError` naming the tensor.

    ``threads`` (0..=1024; 0 means every core, and a count above the cores is capped at them)
    spreads the scenes of a batch over a thread pool (a scene per thread), or splits a single
    graph's matmuls over it; the result does not depend on it. Outside the range, or not an
    integer: :class:`~cooptraj.errors.ArgumentError` naming ``threads``.
    :meth:`predict` equals ``cooptraj.load_model(path)(batch)`` within 1e-4 relative
    (``tests/test_engine.py``)."""

    def __init__(self, path: Union[str, "os.PathLike[str]"], threads: int = 1) -> None:
        self._native = _native.Engine(os.fspath(path), threads)
        self.path = os.fspath(path)

    @property
    def threads(self) -> int:
        return self._native.threads

    @property
    def architecture(self) -> Dict[str, Any]:
        """The architecture of ``model.json`` and its parameter count."""
        return dict(json.loads(self._native.architecture_json))

    def predict(self, arrays: Mapping[str, Any]) -> EnginePrediction:
        """Predicts every actor of ``arrays``: a graph dict (``ArgoverseDataset[i]``) or a batch
        dict (``ArgoverseDataset.batch``, :func:`cooptraj.collate`), NumPy arrays as in
        ``docs/graph-format.md``. Runs with the GIL released. Malformed arrays raise
        :class:`~cooptraj.errors.GraphError` naming the array."""
        out = self._native.predict(dict(arrays))
        return EnginePrediction(
            traj=out["traj"], traj_city=out["traj_city"], logits=out["logits"], probs=out["probs"]
        )

    def profile(self, arrays: Mapping[str, Any], runs: int = 3) -> List[Dict[str, Any]]:
        """Per module of a forward pass on the graph dict ``arrays``, in forward order: ``name``,
        ``flops`` (2 per multiply-add), ``matmul_flops`` (of which in matmuls) and ``ms`` (the
        median of ``runs`` passes on one thread)."""
        return [
            {"name": n, "flops": f, "matmul_flops": m, "ms": s * 1e3}
            for n, f, m, s in self._native.profile(dict(arrays), int(runs))
        ]

    def __repr__(self) -> str:
        return f"Engine({self.path!r}, threads={self.threads})"
