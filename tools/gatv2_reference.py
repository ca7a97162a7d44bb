"""Writes the PyG reference that ``crates/py/tests/nn/test_gatv2.py`` checks cooptraj's own
GATv2 layer against: ``crates/py/tests/nn/fixtures/gatv2_pyg.npz``.

Needs torch_geometric (it is the oracle; cooptraj itself does not import it). For each case it
seeds torch, builds ``torch_geometric.nn.GATv2Conv((d, d), C, heads=H, concat=True,
edge_dim=E, add_self_loops=False)`` and stores its initial parameters (float32, as drawn), then,
in float64, the random inputs, the output, the attention coefficients and the gradients of
``sum(out * w)`` with respect to the inputs and every parameter.

    python tools/gatv2_reference.py [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path
from typing import Dict, List

import numpy as np
import torch

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "crates" / "py" / "tests" / "nn" / "fixtures" / "gatv2_pyg.npz"

#: (name, seed, d_src, d_dst, heads, head_dim, edge_dim, sources, targets, edges): the fusion
#: shapes of the presets at a small size; target 0 of every case has no incoming edge.
CASES = [
    ("two_heads", 3, 16, 16, 2, 8, 3, 7, 5, 14),
    ("eight_heads_time", 5, 32, 32, 8, 4, 4, 9, 6, 25),
    ("one_source", 11, 8, 8, 1, 8, 3, 1, 3, 2),
]


def case_arrays(
    seed: int, d_src: int, d_dst: int, heads: int, c: int, e_dim: int, s: int, t: int, e: int
) -> Dict[str, np.ndarray]:
    """The inputs of one case, drawn from numpy's generator ``seed`` (float64; targets 1..t)."""
    rng = np.random.default_rng(seed)
    src = rng.integers(0, s, e)
    dst = rng.integers(1, t, e)  # target 0 gets no edge: its output must be the bias alone
    return {
        "x_src": rng.standard_normal((s, d_src)),
        "x_dst": rng.standard_normal((t, d_dst)),
        "edge_index": np.stack([src, dst]).astype(np.int64),
        "edge_attr": rng.standard_normal((e, e_dim)),
        "out_weight": rng.standard_normal((t, heads * c)),
    }


def main(argv: List[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    import torch_geometric
    from torch_geometric.nn import GATv2Conv

    store: Dict[str, np.ndarray] = {}
    for name, seed, d_src, d_dst, heads, c, e_dim, s, t, e in CASES:
        torch.manual_seed(seed)
        conv = GATv2Conv(
            (d_src, d_dst), c, heads=heads, concat=True, edge_dim=e_dim, add_self_loops=False
        )
        for key, value in conv.state_dict().items():
            store[f"{name}/init/{key}"] = value.numpy()
        conv = conv.double()
        arrays = case_arrays(seed, d_src, d_dst, heads, c, e_dim, s, t, e)
        for key, value in arrays.items():
            store[f"{name}/input/{key}"] = value
        store[f"{name}/shape"] = np.array([seed, d_src, d_dst, heads, c, e_dim])
        x_src = torch.from_numpy(arrays["x_src"]).requires_grad_()
        x_dst = torch.from_numpy(arrays["x_dst"]).requires_grad_()
        edge_attr = torch.from_numpy(arrays["edge_attr"]).requires_grad_()
        edge_index = torch.from_numpy(arrays["edge_index"])
        out, (_, alpha) = conv((x_src, x_dst), edge_index, edge_attr, return_attention_weights=True)
        (out * torch.from_numpy(arrays["out_weight"])).sum().backward()
        store[f"{name}/out"] = out.detach().numpy()
        store[f"{name}/alpha"] = alpha.detach().numpy()
        for label, tensor in (("x_src", x_src), ("x_dst", x_dst), ("edge_attr", edge_attr)):
            store[f"{name}/grad/{label}"] = tensor.grad.numpy()
        for key, p in conv.named_parameters():
            store[f"{name}/grad/{key}"] = p.grad.numpy()
    store["versions"] = np.array(
        [f"torch {torch.__version__}", f"torch_geometric {torch_geometric.__version__}"]
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=args.out.parent, suffix=".npz")
    os.close(fd)
    np.savez_compressed(tmp, **store)
    os.chmod(tmp, 0o644)
    os.replace(tmp, args.out)
    print(f"wrote {args.out} ({len(CASES)} cases, {', '.join(store['versions'])})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
