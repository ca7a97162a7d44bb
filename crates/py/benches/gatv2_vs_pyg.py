"""cooptraj's GATv2 layer (cooptraj.nn.gatv2) against torch_geometric's GATv2Conv, forward and
backward, at the sizes of the network's fusion modules, on the CPU.

Both layers start from the same weights (the same seed draws the same parameters, asserted
equal) and take the same inputs; their outputs and input gradients are asserted equal (the
difference under 1e-5 of the norm: float32 sums over up to a thousand edges per node, in two
orders) before any timing. The two then alternate, one forward + backward each in turn, so both
see the same load on the machine; the figure is the median of ``--reps`` such steps.

Sizes (d = 128, 8 heads of 16, edge features 3): ``a2l`` 10,000 lanes from 60 actors over 60,000
edges, ``l2a`` 60 actors from 10,000 lanes over 6,000 edges, ``a2a`` 60 actors over 1,200 edges;
the same shapes at d = 32 for ``small``. PyG runs as installed (without pyg_lib or torch_scatter,
which PyPI has no wheels of, its pure-torch path).

    python crates/py/benches/gatv2_vs_pyg.py [--reps 30] [--threads 2]

Needs torch_geometric (the floor leg's .venv-floor of scripts/test.sh has it). The last lines:
``gatv2 case=<c> d=<d> ours_ms=<x> pyg_ms=<y> ratio=<y/x>``.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Callable, Dict, List, Tuple

import torch
from cooptraj.nn.gatv2 import GATv2Conv
from torch_geometric.nn import GATv2Conv as PygGATv2Conv

#: (name, sources, targets, edges)
CASES = [("a2l", 60, 10_000, 60_000), ("l2a", 10_000, 60, 6_000), ("a2a", 60, 60, 1_200)]


def inputs(s: int, t: int, e: int, d: int) -> Tuple[torch.Tensor, ...]:
    g = torch.Generator().manual_seed(0)
    x_src = torch.randn(s, d, generator=g, requires_grad=True)
    x_dst = torch.randn(t, d, generator=g, requires_grad=True)
    index = torch.stack(
        [torch.randint(0, s, (e,), generator=g), torch.randint(0, t, (e,), generator=g)]
    )
    attr = torch.randn(e, 3, generator=g)
    return x_src, x_dst, index, attr


def step(layer: torch.nn.Module, x: Tuple[torch.Tensor, ...]) -> Callable[[], torch.Tensor]:
    x_src, x_dst, index, attr = x

    def run() -> torch.Tensor:
        layer.zero_grad(set_to_none=True)
        x_src.grad = x_dst.grad = None
        out = layer((x_src, x_dst), index, attr)
        out.square().sum().backward()
        return out

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--dims", default="128,32", help="model widths d (heads 8, head_dim d/8)")
    args = ap.parse_args()
    if not 1 <= args.reps <= 10_000 or not 1 <= args.threads <= 1024:
        ap.error("--reps must lie in 1..=10000 and --threads in 1..=1024")
    torch.set_num_threads(args.threads)
    for d in (int(v) for v in args.dims.split(",")):
        for name, s, t, e in CASES:
            torch.manual_seed(7)
            ours = GATv2Conv((d, d), d // 8, heads=8, edge_dim=3)
            torch.manual_seed(7)
            theirs = PygGATv2Conv((d, d), d // 8, heads=8, edge_dim=3, add_self_loops=False)
            for (k, a), (_, b) in zip(ours.state_dict().items(), theirs.state_dict().items()):
                assert torch.equal(a, b), k
            x = inputs(s, t, e, d)
            runs: Dict[str, Callable[[], torch.Tensor]] = {
                "ours": step(ours, x),
                "pyg": step(theirs, x),
            }
            got = {}
            for k, run in runs.items():
                out = run()
                got[k] = (out.detach().clone(), x[0].grad.clone(), x[1].grad.clone())
            for what, a, b in zip(("output", "d x_src", "d x_dst"), got["ours"], got["pyg"]):
                rel = float((a - b).norm() / b.norm())
                assert rel < 1e-5, f"{name} d={d}: {what} differs by {rel:.2e} of its norm"
            times: Dict[str, List[float]] = {k: [] for k in runs}
            for _ in range(args.reps):
                for k, run in runs.items():
                    t0 = time.perf_counter()
                    run()
                    times[k].append(time.perf_counter() - t0)
            ours_ms = statistics.median(times["ours"]) * 1e3
            pyg_ms = statistics.median(times["pyg"]) * 1e3
            print(
                f"gatv2 case={name} d={d} ours_ms={ours_ms:.3f} pyg_ms={pyg_ms:.3f} "
                f"ratio={pyg_ms / ours_ms:.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
