"""Writes the PyTorch parity fixtures of ``crates/infer/tests`` (so that the Rust tests need no
Python): a ``tiny`` network with random weights (seed 0; the GroupNorm weights and biases randomised
too), the inputs it is given and what each
module returns, as safetensors.

    python tools/infer_fixtures.py   # rewrites crates/infer/tests/fixtures/*.safetensors

``tcn_tiny.safetensors``: the TCN's weights under their state-dict names, ``input.actor_seq``
[8, 3, 50] (the first 8 actors of the five fixture scenes in training mode, seed 0) and
``output.tcn`` [8, 32, 50].

``tiny/``: the same network exported (``model.json`` + ``model.safetensors``), and
``lanes_tiny.safetensors``: for the fixture scene with the fewest lane nodes, the lane encoder's
inputs ``input.lane_pos`` [N, 2] and ``input.lane_feat`` [N, 6], the 14 lane relations
``input.lane_<rel>`` (int64 [2, E]), and ``output.lane_enc`` and ``output.mapnet`` [N, 32].
"""

from __future__ import annotations

from pathlib import Path

import cooptraj
import torch
from cooptraj.export import export_model
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.nn.layers import relation_edges
from safetensors.torch import save_file

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "crates" / "infer" / "tests" / "fixtures"
SCENES = REPO / "tests" / "fixtures" / "argoverse1"


def main() -> None:
    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset("tiny")).eval()
    with torch.no_grad():  # GroupNorm starts as the identity (1, 0): make its affine part count
        for name, p in model.named_parameters():
            if ".norm" in name:
                p.copy_(
                    torch.rand_like(p) + 0.5
                    if name.endswith("weight")
                    else 0.1 * torch.randn_like(p)
                )
    ds = cooptraj.ArgoverseDataset(
        SCENES / "forecasting", SCENES / "map_files", mode="train", seed=0
    )
    batch = cooptraj.to_torch(ds.batch(list(range(len(ds)))))
    seq = batch["actor_seq"][:8].contiguous()
    with torch.no_grad():
        out = model.tcn(seq)
    tensors = {k: v.contiguous() for k, v in model.state_dict().items() if k.startswith("tcn.")}
    tensors["input.actor_seq"] = seq
    tensors["output.tcn"] = out.contiguous()
    OUT.mkdir(parents=True, exist_ok=True)
    save_file(tensors, str(OUT / "tcn_tiny.safetensors"))
    print(f"wrote {OUT / 'tcn_tiny.safetensors'}: {sorted(tensors)}")

    export_model(model, OUT / "tiny")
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
    print(f"wrote {OUT / 'tiny'} and {OUT / 'lanes_tiny.safetensors'} ({pos.shape[0]} lane nodes)")


if __name__ == "__main__":
    main()
