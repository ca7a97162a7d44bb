"""Writes the PyTorch parity fixtures of ``crates/infer/tests`` (so that the Rust tests need no
Python): ``tiny`` networks with every parameter random (``cooptraj.nn.probe.random_model``, seed
0: biases, GATv2's output bias and the GroupNorm affine parts included), the inputs they are
given and what each module returns, as safetensors.

    python tools/infer_fixtures.py   # rewrites crates/infer/tests/fixtures/

``tcn_tiny.safetensors``: the TCN's weights under their state-dict names, ``input.actor_seq``
[8, 3, 50] (the first 8 actors of the five fixture scenes in training mode, seed 0) and
``output.tcn`` [8, 32, 50].

``tiny/``: the network exported (``model.json`` + ``model.safetensors``), and
``lanes_tiny.safetensors``: for the fixture scene with the fewest lane nodes, the lane encoder's
inputs ``input.lane_pos`` [N, 2] and ``input.lane_feat`` [N, 6], the 14 lane relations
``input.lane_<rel>`` (int64 [2, E]), and ``output.lane_enc`` and ``output.mapnet`` [N, 32].

``tiny-baseline/``: the Baseline variant of the same size (seed 1).

``tiny-2fusion/``: ``tiny`` with two layers per fusion module (seed 2), whose A2A reads the
actors as its first layer left them (``a2a_reads`` ``"previous_layer"``), and
``tiny-2fusion-entry/``: the same weights with A2A reading the actors as they entered the module
(``"module_entry"``, as format version 1 exports). Only with two layers do the readings differ.

``model_tiny.safetensors``: whole scene graphs and the networks' outputs on them. Case ``c``'s
graph arrays are ``in.<c>.<array>`` (names of ``docs/graph-format.md``; its string arrays
``scene_name``, ``city`` and ``actor_ids`` are JSON in the file's metadata under the same keys),
for ``mixed`` and ``nolanes`` each traced module's output ``out.<c>.<module>``, and for every case
the final ``out.<c>.traj`` [A, M, H, 2] and ``out.<c>.probs`` [A, M]. The cases (metadata
``cases``):

- ``mixed``: the 855-lane scene in training mode (theta_gt 0.7, theta_type 0.5): path,
  trajectory and non-cooperative actors;
- ``allcoop``: the same scene with theta_gt 1: every actor with a full future cooperates;
- ``nocoop``: the 738-lane scene in evaluation mode with theta_gt 0: no path or trajectory node,
  empty L2P, P2A, T2L and T2A edge sets (a = bias);
- ``nolanes``: the 738-lane scene with theta_gt 1 and its lanes removed: zero lane nodes, so
  every lane edge set is empty;
- ``baseline``: the ``mixed`` graph through ``tiny-baseline``;
- ``batch``: ``mixed``, ``nocoop`` and ``nolanes`` collated into one batch (metadata
  ``batch``), outputs only;
- ``twofusion`` (every module traced) and ``twofusion_entry`` (outputs only): the ``mixed`` graph
  through ``tiny-2fusion`` and ``tiny-2fusion-entry``.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any, Dict, Mapping

import cooptraj
import numpy as np
import torch
from cooptraj.export import export_model
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.nn.layers import relation_edges
from cooptraj.nn.probe import module_outputs, random_model, without_lanes
from safetensors.torch import save_file

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "crates" / "infer" / "tests" / "fixtures"
SCENES = REPO / "tests" / "fixtures" / "argoverse1"
STRINGS = ("scene_name", "city", "actor_ids")
#: The cases whose every module output is stored (the others store the final outputs only, to
#: keep the fixture small).
TRACED_CASES = ("mixed", "nolanes")


def dataset(**sampling: Any) -> cooptraj.ArgoverseDataset:
    return cooptraj.ArgoverseDataset(
        SCENES / "forecasting", SCENES / "map_files", seed=0, **sampling
    )


def write_tcn_and_lanes(model: CoopTrajNet) -> None:
    ds = dataset(mode="train")
    batch = cooptraj.to_torch(ds.batch(list(range(len(ds)))))
    seq = batch["actor_seq"][:8].contiguous()
    with torch.no_grad():
        out = model.tcn(seq)
    tensors = {k: v.contiguous() for k, v in model.state_dict().items() if k.startswith("tcn.")}
    tensors["input.actor_seq"] = seq
    tensors["output.tcn"] = out.contiguous()
    save_file(tensors, str(OUT / "tcn_tiny.safetensors"))

    lanes = [ds[i]["lane_ctr"].shape[0] for i in range(len(ds))]
    one = cooptraj.to_torch(ds.batch([lanes.index(min(lanes))]))
    pos = one["lane_ctr"]
    feat = torch.cat(
        [
            one["lane_vec"],
            one["lane_turn"],
            one["lane_control"][:, None],
            one["lane_intersect"][:, None],
        ],
        dim=1,
    )
    edges = relation_edges(one, "lane", 6, ["lane_left", "lane_right"])
    names = [f"pre{k}" for k in range(6)] + [f"suc{k}" for k in range(6)] + ["left", "right"]
    with torch.no_grad():
        enc = model.lane_enc(pos, feat)
        mapnet = model.mapnet(enc, edges)
    io = {
        "input.lane_pos": pos,
        "input.lane_feat": feat,
        "output.lane_enc": enc,
        "output.mapnet": mapnet,
    }
    io.update({f"input.lane_{n}": e.contiguous() for n, e in zip(names, edges)})
    save_file({k: v.contiguous() for k, v in io.items()}, str(OUT / "lanes_tiny.safetensors"))


def scene_index(lanes: int) -> int:
    ds = dataset(mode="train")
    return [ds[i]["lane_ctr"].shape[0] for i in range(len(ds))].index(lanes)


def add_case(
    tensors: Dict[str, torch.Tensor],
    meta: Dict[str, str],
    case: str,
    sample: Mapping[str, Any],
    model: CoopTrajNet,
    trace: bool,
) -> None:
    for name, value in sample.items():
        if name in STRINGS:
            meta[f"in.{case}.{name}"] = json.dumps(
                value if isinstance(value, str) else [str(v) for v in value]
            )
        else:
            tensors[f"in.{case}.{name}"] = torch.from_numpy(np.ascontiguousarray(value))
    pred, outputs = module_outputs(model, cooptraj.collate_torch([sample]))
    for name, value in outputs.items():
        if trace:
            tensors[f"out.{case}.{name}"] = value
    tensors[f"out.{case}.traj"] = pred.traj
    tensors[f"out.{case}.probs"] = pred.probs


def write_model_cases(
    model: CoopTrajNet, baseline: CoopTrajNet, two: CoopTrajNet, two_entry: CoopTrajNet
) -> None:
    mid, small = scene_index(855), scene_index(738)
    samples = {
        "mixed": dataset(mode="train", theta_gt=0.7, theta_type=0.5)[mid],
        "allcoop": dataset(mode="train", theta_gt=1.0, theta_type=0.5)[mid],
        "nocoop": dataset(mode="eval", theta_gt=0.0)[small],
        "nolanes": without_lanes(dataset(mode="train", theta_gt=1.0, theta_type=0.5)[small]),
    }
    tensors: Dict[str, torch.Tensor] = {}
    meta: Dict[str, str] = {}
    for case, sample in samples.items():
        add_case(tensors, meta, case, sample, model, trace=case in TRACED_CASES)
    others = {"baseline": baseline, "twofusion": two, "twofusion_entry": two_entry}
    for case, other in others.items():
        add_case(tensors, meta, case, samples["mixed"], other, trace=case == "twofusion")
    for name in list(tensors) + list(meta):  # their inputs are mixed's
        if name.split(".")[:2] in (["in", case] for case in others):
            tensors.pop(name, None)
            meta.pop(name, None)
    parts = ["mixed", "nocoop", "nolanes"]
    with torch.no_grad():
        pred = model(cooptraj.collate_torch([samples[c] for c in parts]))
    tensors["out.batch.traj"] = pred.traj
    tensors["out.batch.probs"] = pred.probs
    meta["cases"] = ",".join(samples)
    meta["batch"] = ",".join(parts)
    save_file(
        {k: v.contiguous() for k, v in tensors.items()},
        str(OUT / "model_tiny.safetensors"),
        metadata=meta,
    )


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    model = random_model("tiny", 0)
    write_tcn_and_lanes(model)
    export_model(model, OUT / "tiny")
    baseline = random_model("tiny", 1, baseline=True)
    export_model(baseline, OUT / "tiny-baseline")
    two_config = dataclasses.replace(config_from_preset("tiny"), fusion_layers=2)
    two = random_model(two_config, 2)
    export_model(two, OUT / "tiny-2fusion")
    two_entry = random_model(dataclasses.replace(two_config, a2a_reads="module_entry"), 2)
    export_model(two_entry, OUT / "tiny-2fusion-entry")
    write_model_cases(model, baseline, two, two_entry)
    for f in sorted(OUT.rglob("*.safetensors")):
        print(f"{f.relative_to(REPO)}: {f.stat().st_size} bytes")


if __name__ == "__main__":
    main()
