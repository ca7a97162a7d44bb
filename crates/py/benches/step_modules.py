"""Where one training step goes (the fast form unless ``--impl`` says otherwise), module by
module: forward and backward milliseconds of each top-level module of ``CoopTrajNet`` (forward
hooks and full backward hooks, wall clock), the whole forward, backward and ``Adam.step``; the
last of ``--reps`` steps on one batch of synthetic scenes.

    python crates/py/benches/step_modules.py [--preset small] [--batch-size 64] [--reps 3]
        [--impl fast|fast-torch|plain]
"""

from __future__ import annotations

import argparse
import collections
import time
from typing import Any, Dict

import cooptraj
import torch
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.nn.layers import IMPLS, set_impl
from cooptraj.train.loss import trajectory_loss


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="small")
    ap.add_argument("--batch-size", type=int, default=64)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--impl", default="fast", choices=IMPLS)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset(args.preset))
    set_impl(model, args.impl)
    ds = cooptraj.SyntheticDataset(scenes=200, generator_seed=0, mode="train")
    batch = cooptraj.to_torch(ds.batch(list(range(args.batch_size))))
    fwd: Dict[str, float] = collections.defaultdict(float)
    bwd: Dict[str, float] = collections.defaultdict(float)
    started: Dict[str, float] = {}
    for name, module in model.named_children():

        def pre(_m: Any, _i: Any, name: str = name) -> None:
            started[name] = time.perf_counter()

        def post(_m: Any, _i: Any, _o: Any, name: str = name) -> None:
            fwd[name] += time.perf_counter() - started[name]

        def bpre(_m: Any, _g: Any, name: str = name) -> None:
            started["b" + name] = time.perf_counter()

        def bpost(_m: Any, _gi: Any, _go: Any, name: str = name) -> None:
            bwd[name] += time.perf_counter() - started["b" + name]

        module.register_forward_pre_hook(pre)
        module.register_forward_hook(post)
        module.register_full_backward_pre_hook(bpre)
        module.register_full_backward_hook(bpost)
    opt = torch.optim.Adam(model.parameters(), 1e-3, fused=True)
    for _ in range(args.reps):
        fwd.clear()
        bwd.clear()
        t = time.perf_counter()
        loss = trajectory_loss(model(batch), batch).total
        t_fwd = time.perf_counter() - t
        t = time.perf_counter()
        loss.backward()
        t_bwd = time.perf_counter() - t
        t = time.perf_counter()
        opt.step()
        opt.zero_grad()
        t_opt = time.perf_counter() - t
    print(
        f"{args.preset} ({args.impl}), batch {args.batch_size}, {args.threads} threads: "
        f"forward {t_fwd:.3f} s, backward {t_bwd:.3f} s, Adam {t_opt:.3f} s"
    )
    print("| module | forward ms | backward ms |")
    print("|---|---:|---:|")
    for name in fwd:
        print(f"| {name} | {fwd[name] * 1e3:.1f} | {bwd.get(name, 0.0) * 1e3:.1f} |")


if __name__ == "__main__":
    main()
