"""Inference latency: the Rust engine (``cooptraj.Engine``, faer) against PyTorch + PyG eager
(and ``torch.compile`` where it works), in one process, on the same machine, thread count,
weights and graphs.

The network is the paper configuration (d = 256, head 4096, 17.9 M parameters) with random
weights, exported once to a temporary folder that both engines load. The graphs are real
Argoverse 1 scenes of ``../shared/data/argoverse1`` in training mode (seed 0: path, trajectory and
plain actors): the one with the most lane nodes and the one at the median. Runs:

- batch 1 on 1 thread, per scene;
- batch 16 on 2 threads (the 16 scenes around the median lane count).

Each timing is the median of ``--reps`` runs after one warm-up; both engines alternate, so they
see the same load. PyTorch eager runs in both implementations (``fast``: our native
LaneConv aggregation; ``plain``: the PyG reference form); the ratio uses the faster of the two.
``torch.compile`` (of the plain form, which has no native calls to break the graph on) is timed
beside them and reported as ``torch_compile``. Outputs agree within
1e-4 relative (checked here too). The last lines read

    infer_ms rust=<x> torch=<y> ratio=<y/x> threads=1 batch=1 lane_nodes=<L>

    python crates/py/benches/infer_vs_torch.py [--reps 5] [--no-compile]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Tuple

import cooptraj
import numpy as np
import torch
from cooptraj.export import export_model
from cooptraj.nn import CoopTrajNet, config_from_preset
from cooptraj.nn.layers import set_impl
from train_step import _peak_rss_gib, _reset_peak_rss  # this folder's training benchmark

REPO = Path(__file__).resolve().parents[3]
SHARED = REPO.parent / "shared" / "data" / "argoverse1"


def timed(fn: Callable[[], Any], reps: int) -> float:
    """Median wall time of ``fn`` in ms over ``reps`` runs after one warm-up."""
    fn()
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times)


def peak_extra_mib(fn: Callable[[], Any]) -> float:
    """How far one call of ``fn`` raises the process's peak resident set above the resident set
    before it, MiB (the peak is reset first: ``train_step.py``'s ``/proc/self/clear_refs``)."""
    _reset_peak_rss()
    before = _rss_mib()
    fn()
    return _peak_rss_gib() * 1024 - before


def _rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return 0.0


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    scale = max(float(np.abs(b).max()), 1e-12)
    return float((np.abs(a - b) / np.maximum(np.abs(b), 1e-2 * scale)).max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--no-compile", action="store_true", help="skip torch.compile")
    args = ap.parse_args()
    if not SHARED.is_dir():
        raise SystemExit(f"{SHARED} not found: this benchmark needs the shared Argoverse scenes")

    ds = cooptraj.ArgoverseDataset(
        SHARED / "forecasting", SHARED / "map_files", mode="train", seed=0
    )
    samples = [ds[i] for i in range(len(ds))]
    lanes = [s["lane_ctr"].shape[0] for s in samples]
    order = sorted(range(len(samples)), key=lambda i: lanes[i])
    largest, median = order[-1], order[len(order) // 2]
    mid16 = order[len(order) // 2 - 8 : len(order) // 2 + 8]

    torch.manual_seed(0)
    model = CoopTrajNet(config_from_preset("paper")).eval()
    plain = CoopTrajNet(config_from_preset("paper")).eval()
    plain.load_state_dict(model.state_dict())
    set_impl(plain, "plain")
    variants = {"fast": model, "plain": plain}
    compiled = None
    tmp = tempfile.TemporaryDirectory()
    export_model(model, Path(tmp.name) / "paper")
    engines = {t: cooptraj.Engine(Path(tmp.name) / "paper", threads=t) for t in (1, 2)}
    print(
        f"paper network, {sum(p.numel() for p in model.parameters()):,} parameters; "
        f"torch {torch.__version__}, {args.reps} reps, median ms"
    )

    def torch_run(m: torch.nn.Module, batch: Dict[str, Any]) -> Callable[[], Any]:
        def run() -> Any:
            with torch.no_grad():
                return m(batch)

        return run

    lines: List[str] = []
    cases: List[Tuple[str, Dict[str, Any], int, int]] = [
        ("largest", samples[largest], 1, 1),
        ("median", samples[median], 1, 1),
        ("16 around the median", cooptraj.collate([samples[i] for i in mid16]), 2, 16),
    ]
    for name, arrays, threads, batch_size in cases:
        torch.set_num_threads(threads)
        batch = cooptraj.to_torch(arrays)
        lane_nodes = arrays["lane_ctr"].shape[0]
        engine = engines[threads]
        got = engine.predict(arrays)
        with torch.no_grad():
            want = model(batch)
        err = max(max_rel(got.traj, want.traj.numpy()), max_rel(got.probs, want.probs.numpy()))
        rust_ms = timed(lambda: engine.predict(arrays), args.reps)
        rust_peak = peak_extra_mib(lambda: engine.predict(arrays))
        torch_peak = peak_extra_mib(torch_run(model, batch))
        torch_ms = {k: timed(torch_run(m, batch), args.reps) for k, m in variants.items()}
        if not args.no_compile and batch_size == 1:
            try:
                if compiled is None:  # the plain (pure PyG) form: no native calls to break on
                    compiled = torch.compile(plain, dynamic=True)
                torch_ms["compile"] = timed(torch_run(compiled, batch), args.reps)
            except Exception as e:  # noqa: BLE001 - report and go on without it
                print(f"torch.compile failed here: {type(e).__name__}: {str(e)[:200]}")
                args.no_compile = True
        eager = {k: v for k, v in torch_ms.items() if k != "compile"}
        best = min(eager, key=lambda k: eager[k])
        print(
            f"{name}: {lane_nodes} lane nodes, {len(arrays['actor_pos'])} actors, batch "
            f"{batch_size}, {threads} thread(s): rust {rust_ms:.1f} ms; torch "
            + ", ".join(f"{k} {v:.1f} ms" for k, v in torch_ms.items())
            + f"; max relative difference {err:.1e}; peak memory above the resident set: "
            f"rust {rust_peak:.0f} MiB, torch {torch_peak:.0f} MiB"
            + (f"; {batch_size / rust_ms * 1e3:.1f} scenes/s in rust" if batch_size > 1 else "")
        )
        lines.append(
            f"infer_ms rust={rust_ms:.2f} torch={torch_ms[best]:.2f} "
            f"ratio={torch_ms[best] / rust_ms:.2f} threads={threads} batch={batch_size} "
            f"lane_nodes={lane_nodes} torch_impl={best}"
            + (f" torch_compile={torch_ms['compile']:.2f}" if "compile" in torch_ms else "")
        )
    profile(engines[1], samples[largest], model.config.d, model.config.head_width, args.reps)
    for line in lines:
        print(line)


def profile(engine: cooptraj.Engine, arrays: Dict[str, Any], d: int, hw: int, reps: int) -> None:
    """The engine's modules on the largest scene (1 thread): FLOPs, time, GFLOP/s, and faer's own
    GEMM rate for the dominant shapes, measured now."""
    rows = engine.profile(arrays, runs=reps)
    lanes, actors = arrays["lane_ctr"].shape[0], arrays["actor_pos"].shape[0]
    total_flops = sum(r["flops"] for r in rows)
    total_ms = sum(r["ms"] for r in rows)
    print(f"\nper module, largest scene ({lanes} lane nodes, {actors} actors), 1 thread:")
    print(f"{'module':<10} {'GFLOP':>8} {'ms':>8} {'GFLOP/s':>8} {'share':>6}")
    for r in rows:
        rate = r["flops"] / (r["ms"] * 1e6) if r["ms"] > 0 else float("nan")
        print(
            f"{r['name']:<10} {r['flops'] / 1e9:8.3f} {r['ms']:8.2f} {rate:8.1f} "
            f"{r['ms'] / total_ms:6.1%}"
        )
    print(
        f"{'total':<10} {total_flops / 1e9:8.3f} {total_ms:8.2f} "
        f"{total_flops / (total_ms * 1e6):8.1f}"
    )
    lane_conv = [r for r in rows if r["name"] in ("mapnet", "l2l")]
    lc_rate = sum(r["matmul_flops"] for r in lane_conv) / (sum(r["ms"] for r in lane_conv) * 1e6)
    for name, (m, n, k) in {
        "LaneConv matmul": (lanes, d, d),
        "head hidden": (actors, hw, d),
    }.items():
        rate = cooptraj._native.gemm_gflops(m, n, k, max(reps, 5))
        print(f"faer GEMM [{m}, {k}] x [{k}, {n}] ({name}): {rate:.1f} GFLOP/s")
        if name == "LaneConv matmul":
            print(
                f"MapNet + L2L matmul FLOPs at {lc_rate:.1f} GFLOP/s (whole modules' time): "
                f"{lc_rate / rate:.0%} of faer's rate for their shape"
            )


if __name__ == "__main__":
    main()
