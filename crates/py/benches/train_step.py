"""Training throughput: samples per second of one optimiser step, batch 64, on the CPU.

One step: indices -> ``dataset.batch`` (Rust builds and collates) -> ``cooptraj.to_torch`` ->
``CoopTrajNet.forward`` -> ``trajectory_loss`` -> ``backward`` -> ``Adam.step``.

For each data set and preset, the fast implementation (the default: the native fused LaneConv
product, GroupNorm of rows as ``layer_norm``; ``fast-torch`` is the same with the pure-PyTorch
LaneConv that CUDA runs) and the plain reference (gather / product /
``index_add`` per relation, ``nn.GroupNorm``; ``set_impl(model, "plain")``) train side by side
in the same process from the same initial weights, one step each in turn, so that both see the
same load on the machine. The timed steps run as in training: the heap keeps what a step frees
(glibc's default), so the next step reuses it. The peak RSS comes from one more step per variant
after the heap is returned to the system (``malloc_trim``) and the peak reset, so that it is
that step's own. Reported per variant: the median step time and samples/s; the share of
the step spent waiting for data, inline (``batch`` + ``to_torch`` in the step) and with
``dataset.loader`` (built ahead in a background thread: the time ``next()`` waits, steady state,
i.e. without the first batch of each loader epoch, and with it); the peak RSS during the step.

Data: ``cooptraj.SyntheticDataset(scenes=200, generator_seed=0, mode="train")``, the 5 real
fixture scenes (indices cycle over them to fill a batch; the loader, whose batches never exceed
the data set, is measured on the synthetic set only) and ``largest``: the real scenes of
``../shared/data/argoverse1`` with the most lane nodes, the largest first (for peak memory; with
a batch larger than the 69 scenes, indices cycle).

    python crates/py/benches/train_step.py [--presets small,paper] [--batch-size 64]
        [--steps 3] [--seconds 120] [--datasets synthetic,fixtures,largest]
        [--impls fast,fast-torch,plain]

The last lines, one per preset and data set: ``train_speedup preset=<p> batch=<b> data=<d>
threads=<t> fast_sps=<x> plain_sps=<y> ratio=<x/y>`` (inline data, medians).
"""

from __future__ import annotations

import argparse
import copy
import ctypes
import resource
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Iterator, List, Optional, Tuple

import cooptraj
import torch
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.nn.layers import set_impl
from cooptraj.train.loss import trajectory_loss

REPO = Path(__file__).resolve().parents[3]
FIXTURES = REPO / "tests" / "fixtures" / "argoverse1"
SHARED = REPO.parent / "shared" / "data" / "argoverse1"


def _reset_peak_rss() -> bool:
    """Returns freed heap memory to the system (glibc ``malloc_trim``), then resets the process's
    peak RSS (VmHWM) to the current RSS, where Linux allows it: the peak of the next step is then
    that step's own, not that of the other variant before it."""
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def _peak_rss_gib() -> float:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 2**20
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


@dataclass
class Cell:
    """The measurements of one variant (data set, preset, implementation, data mode)."""

    steps: List[float] = field(default_factory=list)
    waits: List[float] = field(default_factory=list)
    cold: List[bool] = field(default_factory=list)
    rss: List[float] = field(default_factory=list)
    loss: List[float] = field(default_factory=list)

    def median_step(self) -> float:
        return statistics.median(self.steps) if self.steps else float("nan")

    def wait_share(self, steady: bool = False) -> float:
        pairs = [(w, s) for w, s, c in zip(self.waits, self.steps, self.cold) if not (steady and c)]
        return sum(w for w, _ in pairs) / sum(s for _, s in pairs) if pairs else float("nan")


class Trainer:
    """A model, its Adam optimiser and one training step on a torch batch."""

    def __init__(self, model: CoopTrajNet) -> None:
        self.model = model
        self.opt = torch.optim.Adam(model.parameters(), lr=1e-3, fused=True)  # as the trainer

    def step(self, batch: Dict[str, torch.Tensor]) -> float:
        self.opt.zero_grad(set_to_none=True)
        loss = trajectory_loss(self.model(batch), batch)
        loss.total.backward()
        self.opt.step()
        return float(loss.total.detach())


def inline_batches(
    ds: cooptraj.ArgoverseDataset, size: int, order: Optional[List[int]] = None
) -> Callable[[], dict]:
    """Batch ``k`` is positions ``k * size ..`` of ``order`` (default: every index) modulo its
    length, built when asked for."""
    order = order if order is not None else list(range(len(ds)))
    state = {"k": 0}

    def get() -> dict:
        n, k = len(order), state["k"]
        state["k"] += 1
        return cooptraj.to_torch(ds.batch([order[(k * size + i) % n] for i in range(size)]))

    return get


def open_dataset(name: str) -> Tuple[cooptraj.ArgoverseDataset, Optional[List[int]]]:
    """``synthetic`` (200 generated scenes), ``fixtures`` (the 5 real scenes) or ``largest``
    (the shared real scenes), training mode; with the index order of ``largest``: by lane node
    count, the largest first."""
    if name == "synthetic":
        return cooptraj.SyntheticDataset(scenes=200, generator_seed=0, mode="train"), None
    if name == "fixtures":
        ds = cooptraj.ArgoverseDataset(
            FIXTURES / "forecasting", FIXTURES / "map_files", mode="train", seed=0
        )
        return ds, None
    if not (SHARED / "forecasting").is_dir():
        raise SystemExit(f"data set 'largest' needs the shared scenes at {SHARED}")
    ds = cooptraj.ArgoverseDataset(
        SHARED / "forecasting", SHARED / "map_files", mode="train", seed=0
    )
    lanes = [ds[i]["lane_ctr"].shape[0] for i in range(len(ds))]
    order = sorted(range(len(ds)), key=lambda i: (-lanes[i], i))
    print(f"largest: {len(ds)} scenes, lane nodes {lanes[order[0]]} (max) .. {lanes[order[-1]]}")
    return ds, order


def loader_batches(ds: cooptraj.ArgoverseDataset, size: int) -> Iterator[Tuple[dict, bool]]:
    """``dataset.loader`` epoch after epoch (a new epoch each pass); yields (batch, first of its
    loader epoch)."""
    epoch = 0
    while True:
        ds.set_epoch(epoch)
        for i, b in enumerate(ds.loader(size, drop_last=True)):
            yield b, i == 0
        epoch += 1


def run_pair(
    trainers: Dict[str, Trainer],
    fetch: Dict[str, Callable[[], Tuple[dict, bool]]],
    steps: int,
    seconds: float,
    warmup: int,
) -> Dict[str, Cell]:
    """Steps the trainers in turn (the same number each) until ``steps`` timed steps or
    ``seconds`` of wall time; the first ``warmup`` steps of each are not timed."""
    cells = {name: Cell() for name in trainers}
    start = time.perf_counter()
    for i in range(warmup + steps):
        for name, trainer in trainers.items():
            t0 = time.perf_counter()
            batch, cold = fetch[name]()
            t1 = time.perf_counter()
            loss = trainer.step(batch)
            t2 = time.perf_counter()
            if i >= warmup:
                c = cells[name]
                c.steps.append(t2 - t0)
                c.waits.append(t1 - t0)
                c.cold.append(cold)
                c.loss.append(loss)
        if i >= warmup and time.perf_counter() - start > seconds:
            break
    # Peak memory: one more step each, from a trimmed heap and a reset peak (not timed: every
    # allocation of that step faults its pages in afresh).
    for name, trainer in trainers.items():
        batch, _ = fetch[name]()
        _reset_peak_rss()
        trainer.step(batch)
        cells[name].rss.append(_peak_rss_gib())
    return cells


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--presets", default="small,paper", help="comma-separated presets")
    ap.add_argument("--batch-size", type=int, default=64)
    ap.add_argument("--steps", type=int, default=3, help="timed steps per variant (at most)")
    ap.add_argument("--seconds", type=float, default=120.0, help="wall-time budget per pairing")
    ap.add_argument("--warmup", type=int, default=1, help="untimed steps per variant first")
    ap.add_argument("--datasets", default="synthetic,fixtures")
    ap.add_argument("--impls", default="fast,plain", help="implementations (set_impl)")
    ap.add_argument("--no-loader", action="store_true", help="skip the dataset.loader runs")
    ap.add_argument("--threads", type=int, default=2, help="torch.set_num_threads")
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    impls = args.impls.split(",")
    size = args.batch_size
    datasets: Dict[str, Tuple[cooptraj.ArgoverseDataset, Optional[List[int]]]] = {}
    for name in args.datasets.split(","):
        if name not in ("synthetic", "fixtures", "largest"):
            raise SystemExit(f"unknown data set {name!r}")
        datasets[name] = open_dataset(name)

    print(
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, batch {size}, "
        f"peak RSS can be reset: {_reset_peak_rss()}"
    )
    rows: List[Tuple[str, str, str, str, Cell]] = []
    for preset in args.presets.split(","):
        for dname, (ds, order) in datasets.items():
            torch.manual_seed(0)
            base = CoopTrajNet(config_from_preset(preset))
            modes: List[Tuple[str, Optional[Callable[[], Iterator[Tuple[dict, bool]]]]]] = [
                ("inline", None)
            ]
            if not args.no_loader and order is None and len(ds) >= size:
                # A dataset object per variant: each loader sets its own epochs.
                modes.append(("loader", lambda d=dname: loader_batches(open_dataset(d)[0], size)))
            for mode, make in modes:
                trainers, fetch = {}, {}
                for impl in impls:
                    model = copy.deepcopy(base)
                    set_impl(model, impl)
                    trainers[impl] = Trainer(model)
                    if make is None:
                        get = inline_batches(ds, size, order)
                        fetch[impl] = lambda get=get: (get(), False)
                    else:
                        it = make()
                        fetch[impl] = lambda it=it: next(it)
                cells = run_pair(trainers, fetch, args.steps, args.seconds, args.warmup)
                for impl, cell in cells.items():
                    rows.append((dname, preset, impl, mode, cell))
                    print(
                        f"  {dname} {preset} {impl} {mode}: steps "
                        + " ".join(f"{s:.2f}" for s in cell.steps)
                        + f" s, losses {' '.join(f'{v:.3f}' for v in cell.loss)}",
                        flush=True,
                    )

    print()
    head = (
        "| data set | preset | impl | data | steps | step s (median) | samples/s "
        "| speed-up vs plain | data wait (steady) | data wait (all) | peak RSS GiB |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for dname, preset, impl, mode, cell in rows:
        med = cell.median_step()
        ref = [c for d, p, i, m, c in rows if (d, p, i, m) == (dname, preset, "plain", mode)]
        speed = f"{ref[0].median_step() / med:.2f}x" if ref and impl != "plain" else "-"
        steady = f"{100 * cell.wait_share(steady=True):.1f} %" if mode == "loader" else "-"
        print(
            f"| {dname} | {preset} | {impl} | {mode} | {len(cell.steps)} | {med:.2f} "
            f"| {size / med:.1f} | {speed} | {steady} | {100 * cell.wait_share():.1f} % "
            f"| {max(cell.rss, default=float('nan')):.2f} |"
        )
    # One line per preset and data set (inline data): the fast form against the plain one.
    print()
    for dname, preset, impl, mode, cell in rows:
        plain = [c for d, p, i, m, c in rows if (d, p, i, m) == (dname, preset, "plain", mode)]
        if impl == "fast" and mode == "inline" and plain:
            fast_sps, plain_sps = size / cell.median_step(), size / plain[0].median_step()
            print(
                f"train_speedup preset={preset} batch={size} data={dname} "
                f"threads={torch.get_num_threads()} fast_sps={fast_sps:.2f} "
                f"plain_sps={plain_sps:.2f} ratio={fast_sps / plain_sps:.2f}"
            )


if __name__ == "__main__":
    main()
