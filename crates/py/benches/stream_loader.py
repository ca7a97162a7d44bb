"""Does a fresh scene per sample keep up with training? One thread each, alternating in one run:
building a batch from the real-roads stream (generate + build + collate, ``SyntheticStream``),
building the same family's batch from files on disk (``SyntheticDataset``, the cached peer), and
one ``small`` training step on a stream batch (forward, loss, backward, Adam). The trainer's
background loader thread builds the next batch during the step, so the stream never makes the
trainer wait while a batch builds faster than a step runs.

    python crates/py/benches/stream_loader.py [--maps DIR] [--batches 20] [--batch-size 32]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import cooptraj
import torch
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.train.loss import trajectory_loss

REPO = Path(__file__).resolve().parents[3]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", type=Path, default=REPO.parent / "shared/data/argoverse1/map_files")
    ap.add_argument("--batches", type=int, default=20, help="batches per measurement (1..1000)")
    ap.add_argument("--batch-size", type=int, default=32, help="samples per batch (1..256)")
    args = ap.parse_args()
    if not 1 <= args.batches <= 1000 or not 1 <= args.batch_size <= 256:
        ap.error("--batches must lie in 1..1000 and --batch-size in 1..256")
    if not args.maps.is_dir():
        ap.error(f"--maps {args.maps}: no such folder")
    torch.set_num_threads(1)
    torch.manual_seed(0)
    b = args.batch_size
    stream = cooptraj.SyntheticStream(maps=args.maps, generator_seed=7, samples_per_epoch=10**6)
    files = cooptraj.SyntheticDataset(
        scenes=args.batches * b, generator_seed=7, family="real-roads", maps=args.maps, mode="train"
    ).load_maps()
    model = CoopTrajNet(config_from_preset("small"))
    opt = torch.optim.Adam(model.parameters(), lr=1e-3, fused=True)
    t_stream, t_files, t_step = [], [], []
    for i in range(args.batches + 1):
        idx = list(range(i * b, (i + 1) * b))
        t0 = time.perf_counter()
        batch = cooptraj.to_torch(stream.batch(idx, threads=1))
        t1 = time.perf_counter()
        cooptraj.to_torch(files.batch([j % len(files) for j in idx], threads=1))
        t2 = time.perf_counter()
        loss = trajectory_loss(model(batch), batch).total
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        t3 = time.perf_counter()
        if i:  # the first round warms up
            t_stream.append(t1 - t0)
            t_files.append(t2 - t1)
            t_step.append(t3 - t2)
    med = statistics.median
    print(f"batch {b}, {args.batches} batches, 1 thread, torch {torch.__version__}")
    print(f"{'what':<40} {'median s/batch':>15} {'samples/s':>10}")
    for name, t in (
        ("real-roads stream: generate + build", t_stream),
        ("real-roads files: read + build (peer)", t_files),
        ("small training step", t_step),
    ):
        print(f"{name:<40} {med(t):>15.3f} {b / med(t):>10.0f}")
    print(f"stream build / training step: {med(t_stream) / med(t_step):.2f} (below 1: no wait)")


if __name__ == "__main__":
    main()
