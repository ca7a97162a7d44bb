"""Micro-benchmarks behind two choices of the fast implementation (BENCHMARKS.md, "What the
fast form does"): GroupNorm(1, C) against the identical ``layer_norm`` (forward + backward), and
the two layouts of the LaneConv weight-gradient GEMM. Best of 7, ``--threads`` torch threads.

    python crates/py/benches/kernel_micro.py [--threads 2]
"""

from __future__ import annotations

import argparse
import time
from typing import Callable

import torch
import torch.nn.functional as F


def best_ms(f: Callable[[], object], n: int = 7) -> float:
    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - t)
    return best * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\\n")[0])
    ap.add_argument("--threads", type=int, default=2)
    torch.set_num_threads(ap.parse_args().threads)
    w = torch.randn(32, requires_grad=True)
    b = torch.randn(32, requires_grad=True)
    for shape in [(59000, 32), (3000, 32), (1300, 32, 50)]:
        x = torch.randn(*shape, requires_grad=True)

        def gn() -> None:
            F.group_norm(x, 1, w, b, 1e-5).sum().backward()

        def ln() -> None:
            if x.dim() == 2:
                y = F.layer_norm(x, (32,), w, b, 1e-5)
            else:
                y = F.layer_norm(x, x.shape[1:], None, None, 1e-5) * w[:, None] + b[:, None]
            y.sum().backward()

        print(f"{shape}: group_norm {best_ms(gn):.1f} ms, layer_norm {best_ms(ln):.1f} ms")
    rows, k, d = 16000, 480, 32
    p, x = torch.randn(rows, k), torch.randn(rows, d)
    gw, gw_t = torch.zeros(k, d), torch.zeros(d, k)
    print(f"dW = P^T x into [S d, d]: {best_ms(lambda: gw.addmm_(p.T, x)):.1f} ms")
    print(f"dW^T = x^T P into [d, S d]: {best_ms(lambda: gw_t.addmm_(x.T, p)):.1f} ms")


if __name__ == "__main__":
    main()
