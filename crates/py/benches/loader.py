"""Loader throughput: samples per second from indices to torch tensors, batch 64.

Modes:
- ``batch``: ``dataset.batch(indices)`` in the main process (Rust builds and collates on all
  cores, GIL released), then ``cooptraj.to_torch``;
- ``prefetch``: ``dataset.loader(64)``, the same batches built 2 ahead in a background thread
  (what a training loop sees when its step takes no time);
- ``loader-N``: ``torch.utils.data.DataLoader(dataset, batch_size=64, num_workers=N,
  collate_fn=cooptraj.collate_torch)`` with fork workers (tensors come back through shared
  memory);
- ``loader-N-numpy``: the same with ``collate_fn=cooptraj.collate`` (NumPy arrays are pickled
  back through a pipe), then ``to_torch``.

Data: the 69 real scenes of ``../shared/data`` when present (else the 5 fixture scenes), and
synthetic scenes from the generator. Training-mode draws (random theta and beta), a new epoch
per pass so that nothing is cached.

    python crates/py/benches/loader.py [--seconds 10] [--synthetic 200]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Callable, Iterator

import cooptraj
import torch

REPO = Path(__file__).resolve().parents[3]
BATCH = 64


def real_dirs() -> tuple[Path, Path, str]:
    shared = REPO.parent / "shared" / "data" / "argoverse1"
    if shared.is_dir():
        return shared / "forecasting", shared / "map_files", "real (69 shared scenes)"
    f = REPO / "tests" / "fixtures" / "argoverse1"
    return f / "forecasting", f / "map_files", "real (5 fixture scenes)"


def batches_main(ds: cooptraj.ArgoverseDataset) -> Iterator[dict]:
    n = len(ds)
    epoch = 0
    while True:
        ds.set_epoch(epoch)
        for start in range(0, n - n % BATCH or n, BATCH):
            idx = [(start + i) % n for i in range(BATCH)]
            yield cooptraj.to_torch(ds.batch(idx))
        epoch += 1


def batches_prefetch(ds: cooptraj.ArgoverseDataset) -> Iterator[dict]:
    epoch = 0
    while True:
        ds.set_epoch(epoch)
        yield from ds.loader(BATCH)
        epoch += 1


def batches_loader(
    ds: cooptraj.ArgoverseDataset, workers: int, numpy: bool = False
) -> Iterator[dict]:
    epoch = 0
    # An epoch of 100 batches; the maps are loaded before the workers fork, so they share them.
    ds.load_maps()
    sampler = torch.utils.data.RandomSampler(ds, replacement=True, num_samples=BATCH * 100)
    while True:
        ds.set_epoch(epoch)
        loader = torch.utils.data.DataLoader(
            ds,
            batch_size=BATCH,
            sampler=sampler,
            num_workers=workers,
            collate_fn=cooptraj.collate if numpy else cooptraj.collate_torch,
            multiprocessing_context="fork" if workers else None,
            prefetch_factor=4 if workers else None,
        )
        for b in loader:
            yield cooptraj.to_torch(b) if numpy else b
        epoch += 1


def measure(make: Callable[[], Iterator[dict]], seconds: float) -> float:
    it = make()
    next(it)  # warm-up: maps loaded, workers started
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        b = next(it)
        n += int(b["actor_ptr"].numel()) - 1
    return n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="time per measurement")
    ap.add_argument("--synthetic", type=int, default=200, help="synthetic scenes")
    args = ap.parse_args()
    scenes, maps, label = real_dirs()
    sets = [
        (label, cooptraj.ArgoverseDataset(scenes, maps, mode="train")),
        (
            f"synthetic ({args.synthetic} scenes)",
            cooptraj.SyntheticDataset(scenes=args.synthetic, mode="train"),
        ),
    ]
    print(f"batch {BATCH}, torch {torch.__version__}, {args.seconds:.0f} s per row")
    print(f"{'data':<28} {'mode':<10} {'samples/s':>10}")
    for name, ds in sets:
        rows = [("batch", lambda: batches_main(ds)), ("prefetch", lambda: batches_prefetch(ds))]
        rows += [(f"loader-{w}", lambda w=w: batches_loader(ds, w)) for w in (0, 2)]
        rows += [("loader-2-numpy", lambda: batches_loader(ds, 2, numpy=True))]
        for mode, make in rows:
            print(f"{name:<28} {mode:<10} {measure(make, args.seconds):>10.0f}", flush=True)


if __name__ == "__main__":
    main()
