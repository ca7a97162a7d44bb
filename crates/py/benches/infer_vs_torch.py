"""Inference latency and memory: the Rust engine (``cooptraj.Engine``, faer) against PyTorch +
PyG, eager and ``torch.compile``, on the same machine, thread count, weights and graphs.

The network is the paper configuration (d = 256, head 4096, 17.9 M parameters) with every
parameter random (``cooptraj.nn.probe.random_model``, seed 0: biases and GroupNorm affine parts
too), exported once to a temporary folder; the Rust engine and PyTorch's ``fast`` form load that
export. The graphs are real Argoverse 1 scenes of ``../shared/data/argoverse1`` in training mode
(seed 0: path, trajectory and plain actors): the one with the most lane nodes and the one at the
median, batch 1 on 1 thread each; and the 16 scenes around the median lane count as one batch on
2 threads. Rust's time includes reading the graph dict and validating it; PyTorch's starts from
the tensors (``cooptraj.to_torch`` done beforehand).

PyTorch variants:

- ``eager-fast``: our native LaneConv aggregation (the default form); ``eager-plain``: the PyG
  reference form (``set_impl(model, "plain")``); both under ``torch.inference_mode``;
- batch 1 only: ``compile-plain`` and ``compile-fast``, ``torch.compile(form, dynamic=False)``
  (mode ``default``), compiled afresh for each case (``torch._dynamo.reset()`` first: a fixed
  graph per case). ``compile-plain`` runs under ``torch.inference_mode``; ``compile-fast`` under
  ``torch.no_grad``, because under ``inference_mode`` dynamo fails its own guard on the tensors
  the fast form makes with ``torch.from_numpy`` ("Guard failed on the same frame it was
  created", torch 2.15). The fast form breaks dynamo's graph at each native call; it is compiled
  all the same. Mode ``max-autotune-no-cudagraphs`` is not tried: the default mode alone takes
  minutes to compile per case on the 2-core VM. ``--no-compile`` skips both.

Timing: every engine and variant runs once untimed (the warm-up, which compiles the compiled
ones; their compile time is printed), then ``--reps`` repetitions; each repetition runs Rust
once and every torch variant once, in an order rotated by one place per repetition, so all see
the same load over the run. Each figure is the median of its repetitions.

Parity is asserted: every variant's warm-up output (trajectories and probabilities) is compared
with Rust's; if one differs by more than 1e-4 relative (``max_rel``: against each value, or 1 %
of the largest where that is larger), the script prints the case, the variant and the
difference, and exits with status 1 before timing.

Peak memory, measured the same way for both engines: for each case, Rust and each eager form in
a fresh subprocess of this script (``--memory-probe``), from the same start state (torch and
cooptraj imported, the 69 graphs built, the thread count set, the engine or the model loaded
from the export); the figure is the peak resident set during the first predict / forward (the
first: nothing of a previous call is retained; Rust's workspace is allocated in it) above the
resident set just before it (``VmHWM`` after ``/proc/self/clear_refs``, minus ``VmRSS``). Of it,
the file-backed pages the call mapped in (``RssFile`` after minus before) are printed apart:
for Rust these are mainly its memory-mapped weights, which the first call pages in, while
PyTorch copies its weights into anonymous memory when loading, before the call.

The last lines read, per batch-1 scene, one line with the fastest eager form
(``torch_best_of=eager``) and one with the fastest PyTorch variant of all, compiled included
(``torch_best_of=all``); then the batch-16 line (eager only):

    infer_ms rust=<x> torch=<y> ratio=<y/x> threads=1 batch=1 lane_nodes=<L>
        torch_impl=<which> torch_best_of=<eager|all>      (one line)

    python crates/py/benches/infer_vs_torch.py [--reps 5] [--no-compile]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, List, Tuple

import cooptraj
import numpy as np
import torch
from cooptraj.export import export_model
from cooptraj.nn import CoopTrajNet
from cooptraj.nn.layers import set_impl
from cooptraj.nn.probe import random_model
from train_step import _reset_peak_rss  # this folder's training benchmark

REPO = Path(__file__).resolve().parents[3]
SHARED = REPO.parent / "shared" / "data" / "argoverse1"
#: SPEC 6: Rust and PyTorch agree within this, relative (``max_rel``).
PARITY = 1e-4
#: The forms a memory probe can load.
PROBES = ("rust", "eager-fast", "eager-plain")


@dataclass
class Case:
    name: str
    arrays: Dict[str, Any]
    threads: int
    batch: int

    @property
    def lane_nodes(self) -> int:
        return int(self.arrays["lane_ctr"].shape[0])


def cases() -> List[Case]:
    """The largest and the median scene (batch 1, 1 thread) and the 16 around the median (one
    batch, 2 threads), built from the shared scenes."""
    ds = cooptraj.ArgoverseDataset(
        SHARED / "forecasting", SHARED / "map_files", mode="train", seed=0
    )
    samples = [ds[i] for i in range(len(ds))]
    lanes = [s["lane_ctr"].shape[0] for s in samples]
    order = sorted(range(len(samples)), key=lambda i: lanes[i])
    mid = len(order) // 2
    return [
        Case("largest", samples[order[-1]], 1, 1),
        Case("median", samples[order[mid]], 1, 1),
        Case(
            "16 around the median",
            cooptraj.collate([samples[i] for i in order[mid - 8 : mid + 8]]),
            2,
            16,
        ),
    ]


def max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """The largest ``|a - b|`` relative to ``|b|``, or to 1 % of ``b``'s largest value where that
    is larger (the tolerance of the parity tests)."""
    scale = max(float(np.abs(b).max()), 1e-12)
    return float((np.abs(a - b) / np.maximum(np.abs(b), 1e-2 * scale)).max())


def _status_mib(field: str) -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    raise RuntimeError(f"/proc/self/status has no {field}")


def torch_runner(
    model: Callable[[Any], Any],
    batch: Dict[str, Any],
    no_grad: Callable[[], Any] = torch.inference_mode,
) -> Callable[[], Any]:
    """``model(batch)`` under ``no_grad`` (a context factory: ``torch.inference_mode`` or
    ``torch.no_grad``)."""

    def run() -> Any:
        with no_grad():
            return model(batch)

    return run


def memory_probe(form: str, case_index: int, export: Path) -> Dict[str, float]:
    """In this (fresh) process: loads ``form`` from ``export``, then measures its first call on
    case ``case_index`` (see the module's docs)."""
    case = cases()[case_index]
    torch.set_num_threads(case.threads)
    if form == "rust":
        engine = cooptraj.Engine(export, threads=case.threads)
        run: Callable[[], Any] = lambda: engine.predict(case.arrays)  # noqa: E731
    else:
        model = cooptraj.load_model(export)
        set_impl(model, form.removeprefix("eager-"))
        run = torch_runner(model, cooptraj.to_torch(case.arrays))
    if not _reset_peak_rss():
        raise SystemExit("/proc/self/clear_refs is not writable: cannot reset the peak RSS")
    before, file_before = _status_mib("VmRSS"), _status_mib("RssFile")
    run()
    return {
        "peak_mib": _status_mib("VmHWM") - before,
        "file_mib": _status_mib("RssFile") - file_before,
    }


def measure_memory(form: str, case_index: int, export: Path) -> Dict[str, float]:
    out = subprocess.run(
        [sys.executable, __file__, "--memory-probe", form, str(case_index), str(export)],
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        raise SystemExit(f"memory probe {form} case {case_index} failed:\n{out.stderr[-3000:]}")
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def alternate(runners: Dict[str, Callable[[], Any]], reps: int) -> Dict[str, float]:
    """Median wall time (ms) of each runner over ``reps`` repetitions; each repetition runs every
    runner once, the order rotated by one place per repetition."""
    names = list(runners)
    times: Dict[str, List[float]] = {n: [] for n in names}
    for rep in range(reps):
        shift = rep % len(names)
        for name in names[shift:] + names[:shift]:
            t0 = time.perf_counter()
            runners[name]()
            times[name].append((time.perf_counter() - t0) * 1e3)
    return {n: statistics.median(t) for n, t in times.items()}


def infer_line(case: Case, rust_ms: float, torch_ms: float, impl: str, best_of: str) -> str:
    return (
        f"infer_ms rust={rust_ms:.2f} torch={torch_ms:.2f} ratio={torch_ms / rust_ms:.2f} "
        f"threads={case.threads} batch={case.batch} lane_nodes={case.lane_nodes} "
        f"torch_impl={impl} torch_best_of={best_of}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--no-compile", action="store_true", help="skip torch.compile")
    ap.add_argument(
        "--memory-probe", nargs=3, metavar=("FORM", "CASE", "EXPORT"), help=argparse.SUPPRESS
    )
    args = ap.parse_args()
    if not SHARED.is_dir():
        raise SystemExit(f"{SHARED} not found: this benchmark needs the shared Argoverse scenes")
    if args.memory_probe:
        form, case_index, export = args.memory_probe
        if form not in PROBES:
            raise SystemExit(f"--memory-probe {form}: one of {PROBES}")
        print(json.dumps(memory_probe(form, int(case_index), Path(export))))
        return

    all_cases = cases()
    plain = random_model("paper", 0)
    tmp = tempfile.TemporaryDirectory()
    export = Path(tmp.name) / "paper"
    export_model(plain, export)
    fast = cooptraj.load_model(export)  # the default (fast) form, from the export
    eager: Dict[str, CoopTrajNet] = {"eager-fast": fast, "eager-plain": plain}
    print(
        f"paper network, {sum(p.numel() for p in plain.parameters()):,} parameters; "
        f"torch {torch.__version__}; {args.reps} alternating reps, median ms"
    )

    lines: List[str] = []
    for index, case in enumerate(all_cases):
        torch.set_num_threads(case.threads)
        batch = cooptraj.to_torch(case.arrays)
        engine = cooptraj.Engine(export, threads=case.threads)
        print(
            f"\n{case.name}: {case.lane_nodes} lane nodes, {len(case.arrays['actor_pos'])} "
            f"actors, batch {case.batch}, {case.threads} thread(s)"
        )
        runners: Dict[str, Callable[[], Any]] = {"rust": lambda: engine.predict(case.arrays)}
        runners.update({k: torch_runner(m, batch) for k, m in eager.items()})
        if case.batch == 1 and not args.no_compile:
            torch._dynamo.reset()  # compiled afresh for this case's fixed graph
            for form, no_grad in (("plain", torch.inference_mode), ("fast", torch.no_grad)):
                compiled = torch.compile(eager[f"eager-{form}"], dynamic=False)
                runners[f"compile-{form}"] = torch_runner(compiled, batch, no_grad)
        got = runners["rust"]()
        failures: List[Tuple[str, float]] = []
        report = []
        for name, run in list(runners.items())[1:]:
            t0 = time.perf_counter()
            try:
                want = run()
            except Exception as e:  # noqa: BLE001 - a variant that cannot compile is reported
                print(f"  {name} failed, not timed: {type(e).__name__}: {str(e)[:300]}")
                del runners[name]
                continue
            if name.startswith("compile"):
                print(f"  {name}: compiled in {time.perf_counter() - t0:.1f} s (first call)")
            err = max(max_rel(got.traj, want.traj.numpy()), max_rel(got.probs, want.probs.numpy()))
            report.append(f"{name} {err:.1e}")
            if not err <= PARITY:
                failures.append((name, err))
        print("  max relative difference to rust: " + ", ".join(report))
        for name, err in failures:
            print(f"PARITY FAILED: {case.name}, {name}: max relative difference {err:.2e}")
        if failures:
            raise SystemExit(1)

        ms = alternate(runners, args.reps)
        print("  median ms: " + ", ".join(f"{k} {v:.1f}" for k, v in ms.items()))
        memory = {form: measure_memory(form, index, export) for form in PROBES}
        print(
            "  peak memory above the resident set before the first call (fresh process; "
            "file-backed part in brackets): "
            + ", ".join(
                f"{form} {m['peak_mib']:.0f} MiB ({m['file_mib']:.0f})"
                for form, m in memory.items()
            )
        )
        if case.batch > 1:
            print(f"  {case.batch / ms['rust'] * 1e3:.1f} scenes/s in rust")
        torch_ms = {k: v for k, v in ms.items() if k != "rust"}
        best_eager = min(eager, key=lambda k: torch_ms[k])
        lines.append(infer_line(case, ms["rust"], torch_ms[best_eager], best_eager, "eager"))
        best = min(torch_ms, key=lambda k: torch_ms[k])
        if any(k.startswith("compile") for k in torch_ms):
            lines.append(infer_line(case, ms["rust"], torch_ms[best], best, "all"))
    largest = all_cases[0]
    profile(
        cooptraj.Engine(export, threads=1),
        largest.arrays,
        plain.config.d,
        plain.config.head_width,
        args.reps,
    )
    print()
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
