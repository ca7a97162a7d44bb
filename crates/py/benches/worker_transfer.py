"""Where DataLoader workers lose time: the experiments behind BENCHMARKS.md's loader notes.

1. Plain ``multiprocessing`` (fork), 1 and 2 processes, each building batches of 64 with no
   transfer back: via samples (``collate([ds[i] ...])``) and via ``ds.batch(threads=1)``.
2. A DataLoader over whole batches (``batch_size=None``, each item ``to_torch(ds.batch(...,
   threads=1))``) with 0 and 2 workers: the same Rust work plus the transfer to the main process.
3. The size of one batch of 64 in bytes (what a worker ships back).

    python crates/py/benches/worker_transfer.py [--seconds 6]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time
from pathlib import Path

import cooptraj
import numpy as np
import torch

REPO = Path(__file__).resolve().parents[3]
BATCH = 64


def dirs() -> tuple[Path, Path]:
    shared = REPO.parent / "shared" / "data" / "argoverse1"
    base = shared if shared.is_dir() else REPO / "tests" / "fixtures" / "argoverse1"
    return base / "forecasting", base / "map_files"


def indices(ds: cooptraj.ArgoverseDataset, i: int) -> list:
    return [(i * BATCH + j) % len(ds) for j in range(BATCH)]


def work(ds: cooptraj.ArgoverseDataset, kind: str, seconds: float, q: "mp.Queue[float]") -> None:
    t0, n, i = time.perf_counter(), 0, 0
    while time.perf_counter() - t0 < seconds:
        if kind == "samples":
            cooptraj.collate([ds[k] for k in indices(ds, i)])
        else:
            ds.batch(indices(ds, i), threads=1)
        n, i = n + BATCH, i + 1
    q.put(n / (time.perf_counter() - t0))


class Batches:
    """A dataset whose item ``i`` is a whole batch, built on the calling thread."""

    def __init__(self, ds: cooptraj.ArgoverseDataset, n: int) -> None:
        self.ds, self.n = ds, n

    def __len__(self) -> int:
        return self.n

    def __getitem__(self, i: int) -> dict:
        return cooptraj.to_torch(self.ds.batch(indices(self.ds, i), threads=1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=6.0)
    args = ap.parse_args()
    scenes, maps = dirs()
    ds = cooptraj.ArgoverseDataset(scenes, maps, mode="train").load_maps()
    ctx = mp.get_context("fork")
    for kind in ("samples", "batch1"):
        for procs in (1, 2):
            q: "mp.Queue[float]" = ctx.Queue()
            ps = [ctx.Process(target=work, args=(ds, kind, args.seconds, q)) for _ in range(procs)]
            for p in ps:
                p.start()
            rates = [q.get() for _ in ps]
            for p in ps:
                p.join()
            print(f"plain fork, {kind:<7} x{procs}: {sum(rates):6.0f} samples/s")
    for workers in (0, 2):
        loader = torch.utils.data.DataLoader(
            Batches(ds, 10_000),
            batch_size=None,
            num_workers=workers,
            multiprocessing_context="fork" if workers else None,
            prefetch_factor=4 if workers else None,
        )
        it = iter(loader)
        next(it)
        t0, n = time.perf_counter(), 0
        for _ in it:
            n += BATCH
            if time.perf_counter() - t0 > args.seconds:
                break
        rate = n / (time.perf_counter() - t0)
        print(f"DataLoader over whole batches, {workers} workers: {rate:6.0f} samples/s")
    b = ds.batch(indices(ds, 0))
    arrays = {k: v for k, v in b.items() if isinstance(v, np.ndarray) and v.dtype.kind != "U"}
    lane_edges = sum(v.nbytes for k, v in arrays.items() if k.startswith(("lane_pre", "lane_suc")))
    lane_edges += arrays["lane_left"].nbytes + arrays["lane_right"].nbytes
    total = sum(v.nbytes for v in arrays.values())
    print(f"one batch of {BATCH}: {total / 2**20:.1f} MiB, lane edges {lane_edges / 2**20:.1f} MiB")


if __name__ == "__main__":
    main()
