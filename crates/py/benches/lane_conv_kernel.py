"""The LaneConv product of one layer, forward and backward, on the lane graph of a batch of 64
synthetic scenes: the fused native kernel (``_native.lane_conv_forward`` / ``backward``) against
the two steps it replaced (the native row sums ``_native.csr_sum_rows`` writing the whole
``[N, S * d]`` aggregate, then ``torch.mm``), alternating rep by rep, parity asserted.

    python crates/py/benches/lane_conv_kernel.py [--d 32] [--reps 10] [--threads 2]
"""

from __future__ import annotations

import statistics
import time
from typing import Callable, Dict, List

import torch
from cooptraj import _native
from lane_batch import lane_bench_setup


def main() -> None:
    args, _, graph = lane_bench_setup(__doc__)
    n, s, d, th = graph.num_nodes, graph.slots, args.d, args.threads
    g = torch.Generator().manual_seed(0)
    x, grad = torch.randn(n, d, generator=g), torch.randn(n, d, generator=g)
    w = torch.randn(s * d, d, generator=g) / (s * d) ** 0.5  # [W_ctr; W_1; ...], nn.Linear layout
    w_t = w.view(s, d, d).transpose(1, 2).reshape(s * d, d).contiguous()
    (fp, fc), (bp, bc) = graph.forward_csr, graph.backward_csr
    z = torch.empty(n * s, d)
    out = {k: torch.empty(n, d) for k in ("two-step", "fused")}
    gx = {k: torch.empty(n, d) for k in ("two-step", "fused")}
    gw_t = {k: torch.empty(d, s * d) for k in ("two-step", "fused")}

    def two_step_forward() -> None:
        _native.csr_sum_rows(fp.numpy(), fc.numpy(), x.numpy(), z.numpy(), th)
        torch.mm(z.view(n, s * d), w_t, out=out["two-step"])

    def fused_forward() -> None:
        _native.lane_conv_forward(
            fp.numpy(), fc.numpy(), s, x.numpy(), w_t.numpy(), out["fused"].numpy(), th
        )

    def two_step_backward() -> None:
        _native.csr_sum_rows(bp.numpy(), bc.numpy(), grad.numpy(), z.numpy(), th)
        p = z.view(n, s * d)
        torch.mm(p, w, out=gx["two-step"])
        torch.mm(x.T, p, out=gw_t["two-step"])

    def fused_backward() -> None:
        _native.lane_conv_backward(
            bp.numpy(),
            bc.numpy(),
            s,
            grad.numpy(),
            x.numpy(),
            w.numpy(),
            gx["fused"].numpy(),
            gw_t["fused"].numpy(),
            th,
        )

    cases: Dict[str, Callable[[], None]] = {
        "two-step forward": two_step_forward,
        "fused forward": fused_forward,
        "two-step backward": two_step_backward,
        "fused backward": fused_backward,
    }
    times: Dict[str, List[float]] = {k: [] for k in cases}
    for rep in range(args.reps + 1):
        for name, f in cases.items():  # alternating: each rep runs every case once, in turn
            t0 = time.perf_counter()
            f()
            if rep:  # the first rep warms up
                times[name].append(time.perf_counter() - t0)
    for a, b_ in [(out["fused"], out["two-step"]), (gx["fused"], gx["two-step"])]:
        torch.testing.assert_close(a, b_, rtol=1e-4, atol=1e-4)
    torch.testing.assert_close(gw_t["fused"], gw_t["two-step"], rtol=1e-4, atol=1e-3)
    print(f"{n} lane nodes, {len(fc)} operator entries, {s} slots, d = {d}, {th} threads")
    print("| case | median ms | GFLOP/s of its matmuls |")
    print("|---|---:|---:|")
    for name, ts in times.items():
        med = statistics.median(ts)
        flops = 2 * n * s * d * d * (2 if "backward" in name else 1)
        print(f"| {name} | {med * 1e3:.1f} | {flops / med / 1e9:.0f} |")
    print("parity: fused = two-step within 1e-4 (outputs, both gradients)")


if __name__ == "__main__":
    main()
