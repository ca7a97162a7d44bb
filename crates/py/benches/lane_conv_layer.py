"""One LaneConv layer of training, forward and backward, on the lane graph of a batch of 64
synthetic scenes: the fused native layer (``cooptraj.nn.fused_lane_layer.lane_conv_layer``, what
``impl="fast"`` runs on the CPU) against the form it replaced (the native fused product, then
``layer_norm``, ReLU, ``W_2`` and the residual as torch operations, in place where autograd
allows) and the plain form (gather, product and ``index_add`` per relation, ``nn.GroupNorm``),
alternating rep by rep, timed in float32; the outputs and all gradients are asserted equal (in
float64 all three, in float32 the two forms of the same sums).

    python crates/py/benches/lane_conv_layer.py [--d 32] [--reps 10] [--threads 2]
"""

from __future__ import annotations

import statistics
import time
from typing import Callable, Dict, List

import torch
import torch.nn.functional as F
from cooptraj.nn.fused_lane_layer import lane_conv_layer
from cooptraj.nn.layers import gn
from cooptraj.nn.stacked_lane_conv import stacked_product
from lane_batch import lane_bench_setup
from torch import Tensor


def main() -> None:
    args, edges, graph = lane_bench_setup(__doc__)
    n, s, d = graph.num_nodes, graph.slots, args.d
    g = torch.Generator().manual_seed(0)
    x0 = torch.randn(n, d, generator=g)
    w = (torch.randn(s * d, d, generator=g) / (s * d) ** 0.5).requires_grad_()
    w2 = (torch.randn(d, d, generator=g) / d**0.5).requires_grad_()
    norm1, norm2 = gn(d), gn(d)
    with torch.no_grad():
        for p in (norm1.weight, norm1.bias, norm2.weight, norm2.bias):
            p.copy_(1 + 0.1 * torch.randn(d, generator=g))
    grad = torch.randn(n, d, generator=g)
    params = [w, w2, norm1.weight, norm1.bias, norm2.weight, norm2.bias]

    def ln(norm: torch.nn.GroupNorm, t: Tensor) -> Tensor:
        return F.layer_norm(t, (d,), norm.weight, norm.bias, norm.eps)

    def fused(x: Tensor) -> Tensor:
        return lane_conv_layer(x, w, w2, norm1, norm2, graph)

    def product_then_torch(x: Tensor) -> Tensor:
        y = torch.relu_(ln(norm1, stacked_product(x, w, graph, "native")))
        return torch.relu_(ln(norm2, y @ w2.T).add_(x))

    def plain(x: Tensor) -> Tensor:
        ws = w.view(s, d, d)
        t = x @ ws[0].T
        for r, e in enumerate(e for e in edges if e.shape[1]):
            t = t.index_add(0, e[1], x[e[0]] @ ws[1 + r].T)
        y = torch.relu(norm1(t))
        return torch.relu(norm2(y @ w2.T) + x)

    cases: Dict[str, Callable[[Tensor], Tensor]] = {
        "fused layer": fused,
        "product, then torch": product_then_torch,
        "plain": plain,
    }

    def run(layer: Callable[[Tensor], Tensor]) -> List[Tensor]:
        """One forward and backward: the output, then every gradient."""
        x = x0.clone().requires_grad_()
        y = layer(x)
        y.backward(grad)
        out = [y.detach(), x.grad] + [p.grad for p in params]
        for p in params:
            p.grad = None
        assert all(t is not None for t in out)
        return [t for t in out if t is not None]

    times: Dict[str, List[float]] = {k: [] for k in cases}
    results: Dict[str, List[Tensor]] = {}
    for rep in range(args.reps + 1):
        for name, layer in cases.items():
            t0 = time.perf_counter()
            results[name] = run(layer)
            if rep:  # the first rep warms up
                times[name].append(time.perf_counter() - t0)
    print(f"{n} lane nodes, {s} slots, d = {d}, {args.threads} threads, median of {args.reps}")
    print("| layer, forward + backward | ms |")
    print("|---|---:|")
    for name, ts in times.items():
        print(f"| {name} | {1e3 * statistics.median(ts):.1f} |")
    # Parity: in float64 all three agree to rounding; in float32 the plain form's GroupNorm
    # rounds differently enough on 48,000 rows that a few elements near a ReLU's kink flip, so
    # there only the two forms of the same sums (fused, product then torch) are compared.
    f32 = results
    for t in [x0, grad] + params:
        t.data = t.data.double()
    for m in (norm1, norm2):
        m.double()
    f64 = {name: run(layer) for name, layer in cases.items()}
    for name in ("fused layer", "product, then torch"):
        for a, r in zip(f64[name], f64["plain"]):
            torch.testing.assert_close(a, r, rtol=1e-9, atol=1e-9 * (float(r.abs().max()) or 1.0))
    for a, r in zip(f32["fused layer"], f32["product, then torch"]):
        torch.testing.assert_close(a, r, rtol=1e-4, atol=1e-4 * (float(r.abs().max()) or 1.0))
    print(
        "parity: float64, all three within 1e-9; float32, fused layer = product, then torch "
        "within 1e-4 (output, input gradient and all 6 parameter gradients)"
    )


if __name__ == "__main__":
    main()
