"""``torch.profiler`` table of one fast training step of the ``small`` preset (batch 64 of 200
synthetic scenes, 2 threads, after 2 untimed steps): the "Why not 3x" breakdown of
BENCHMARKS.md.

    python crates/py/benches/profile_step.py
"""

from __future__ import annotations

import time
from typing import List

import cooptraj
import torch
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.train.loss import trajectory_loss
from torch.profiler import ProfilerActivity, profile


def main() -> None:
    torch.set_num_threads(2)
    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset("small"))
    opt = torch.optim.Adam(model.parameters(), 1e-3, fused=True)
    ds = cooptraj.SyntheticDataset(scenes=200, generator_seed=0, mode="train")

    def step(idx: List[int]) -> None:
        batch = cooptraj.to_torch(ds.batch(idx))
        loss = trajectory_loss(model(batch), batch).total
        opt.zero_grad()
        loss.backward()
        opt.step()

    for i in range(2):
        step(list(range(64 * i, 64 * i + 64)))
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        t = time.perf_counter()
        step(list(range(128, 192)))
        print(f"step {time.perf_counter() - t:.3f} s")
    print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=25))


if __name__ == "__main__":
    main()
