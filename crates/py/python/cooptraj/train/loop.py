"""The training loop: Adam with a OneCycle schedule on the loss of SPEC 5
(:func:`cooptraj.train.loss.trajectory_loss`), one rank or many (DDP), with validation, the log,
checkpoints and bit-exact resumption.

A checkpoint holds the model, optimiser and scheduler states, the position in the run (step,
epoch, batches done in that epoch, samples seen) and the torch / NumPy / Python RNG states, so
a run resumed from it on CPU computes the same batches in the same order and ends with the same
weights, bit for bit, as the run that was never stopped (same thread count)."""

from __future__ import annotations

import json
import random
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np
import torch

from ..data import ArgoverseDataset
from ..nn.config import ModelConfig
from ..nn.model import CoopTrajNet
from .checkpoint import save_checkpoint
from .data import SceneFolder, epoch_batches, iterate_batches
from .ddp import Dist, init_distributed, shutdown_distributed, sum_over_ranks
from .log import RunLog
from .loss import loss_counts, trajectory_loss
from .validation import Validator, validation_columns

__all__ = ["CHECKPOINT_NAME", "RunSpec", "TrainResult", "train"]

#: The checkpoint file in the output folder (rewritten every ``ckpt_every`` steps and at the end).
CHECKPOINT_NAME = "checkpoint.pt"


@dataclass
class RunSpec:
    """Everything a run needs, resolved and checked before training starts."""

    args: Dict[str, Any]  # the training configuration: every CLI argument, resolved
    model_config: ModelConfig
    train_folder: SceneFolder
    train_indices: List[int]
    val_folder: Optional[SceneFolder]
    val_indices: List[int]  # the fixed validation subset
    out: Path
    resume: Optional[Dict[str, Any]] = None  # the checkpoint dict to continue from
    train_dataset: Optional[ArgoverseDataset] = None  # opened (maps loaded) by the checks


@dataclass
class TrainResult:
    step: int
    samples_seen: int
    last_loss: float
    samples_per_s: float  # mean over the steps of this invocation
    losses: List[float] = field(default_factory=list)  # this invocation's per-step losses
    interrupted: bool = False  # stopped by SIGINT / SIGTERM (with a checkpoint)


class _StopRequest:
    """SIGINT / SIGTERM ask the loop to stop at the next step boundary with a checkpoint."""

    def __init__(self) -> None:
        self.requested = False
        self._old: Dict[int, Any] = {}

    def __enter__(self) -> "_StopRequest":
        try:
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        except ValueError:  # not the main thread: no handlers
            pass
        return self

    def _handle(self, signum: int, frame: object) -> None:
        if self.requested:  # a second signal: stop now
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc: object) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _rng_state(device: str) -> Dict[str, Any]:
    state: Dict[str, Any] = {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),
        "python": random.getstate(),
    }
    if device == "cuda":
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def _set_rng_state(state: Dict[str, Any], device: str) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])
    if device == "cuda" and "cuda" in state:
        torch.cuda.set_rng_state_all(state["cuda"])


def train(spec: RunSpec) -> TrainResult:
    """Runs (or continues) the training of ``spec``; see the module docstring."""
    d = init_distributed(spec.args["device"])
    try:
        return _train(spec, d)
    finally:
        shutdown_distributed(d)


def _train(spec: RunSpec, d: Dist) -> TrainResult:
    a = spec.args
    device = f"cuda:{d.local_rank}" if a["device"] == "cuda" else "cpu"
    torch.set_num_threads(a["threads"])
    seed, batch_size, total_steps = a["seed"], a["batch_size"], a["steps"]
    torch.manual_seed(seed)
    np.random.seed(seed % 2**32)
    random.seed(seed)

    model = CoopTrajNet(spec.model_config)
    state = spec.resume
    if state is not None:
        model.load_state_dict(state["model"])
    model.to(device)
    # The fused Adam (one kernel over all parameters; CPU and CUDA): 4x faster per step than
    # the per-parameter loop on the CPU (BENCHMARKS.md), the same update rule.
    optimizer = torch.optim.Adam(model.parameters(), lr=a["lr"], fused=True)
    scheduler = torch.optim.lr_scheduler.OneCycleLR(
        optimizer, max_lr=a["lr"], total_steps=total_steps
    )
    step = epoch = position = samples_seen = 0
    if state is not None:
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        _set_rng_state(state["rng"], a["device"])
        step, epoch, position = state["step"], state["epoch"], state["position"]
        samples_seen = state["samples_seen"]
    net: torch.nn.Module = model
    if d.enabled:
        from torch.nn.parallel import DistributedDataParallel

        # A batch without paths (or trajectories) leaves their modules without gradients.
        net = DistributedDataParallel(
            model,
            device_ids=[d.local_rank] if a["device"] == "cuda" else None,
            find_unused_parameters=True,
        )

    ds = spec.train_dataset
    if ds is None:
        baseline = spec.model_config.baseline
        ds = spec.train_folder.training_dataset(
            seed, baseline, a["train_beta"], a["train_draws"]
        ).load_maps()
    names = {Path(p).stem: i for i, p in enumerate(ds.scene_paths)}
    validator = None
    if spec.val_folder is not None and a["val_every"] > 0:
        validator = Validator(
            spec.val_folder, spec.val_indices, batch_size, a["threads"], device, d
        )
    log = None
    if d.is_main:
        spec.out.mkdir(parents=True, exist_ok=True)
        cols = validation_columns() if validator is not None else []
        log = RunLog(spec.out, cols, resume_step=step if state is not None else None)
    debug = None
    if a.get("debug_dir"):
        Path(a["debug_dir"]).mkdir(parents=True, exist_ok=True)
        debug = open(Path(a["debug_dir"]) / f"indices-rank{d.rank}.jsonl", "a")

    def checkpoint() -> None:
        if not d.is_main:
            return
        save_checkpoint(
            spec.out / CHECKPOINT_NAME,
            dict(
                model_config=spec.model_config.to_dict(),
                model=model.state_dict(),
                optimizer=optimizer.state_dict(),
                scheduler=scheduler.state_dict(),
                step=step,
                epoch=epoch,
                position=position,
                samples_seen=samples_seen,
                rng=_rng_state(a["device"]),
                train_config=dict(a),
                world_size=d.world,
            ),
        )

    stop_at = min(total_steps, a.get("stop_at") or total_steps)
    from tqdm import tqdm

    bar = tqdm(
        total=total_steps,
        initial=step,
        unit="step",
        dynamic_ncols=True,
        disable=not d.is_main or not a.get("progress", True),
    )
    losses: List[float] = []
    rates: List[float] = []
    last_loss = float("nan")
    val_every, ckpt_every = a["val_every"], a["ckpt_every"]
    aoi_only = a["supervise"] == "aoi"
    net.train()
    with _StopRequest() as stop:
        t_last = time.perf_counter()
        stopping = False
        while step < stop_at and not stopping:
            batches = epoch_batches(spec.train_indices, seed, epoch, batch_size, d.rank, d.world)
            ds.set_epoch(epoch)
            it = iterate_batches(
                ds, batches[position:], workers=a["workers"], threads=a["threads"], device=device
            )
            try:
                for batch in it:
                    lr = optimizer.param_groups[0]["lr"]
                    totals = None
                    if d.enabled:  # SPEC 5 divides by the whole batch's counts, not a rank's
                        counts = sum_over_ranks(loss_counts(batch, aoi_only), d) / d.world
                        totals = (float(counts[0]), float(counts[1]))
                    terms = trajectory_loss(net(batch), batch, totals, aoi_only)
                    optimizer.zero_grad(set_to_none=True)
                    terms.total.backward()
                    optimizer.step()
                    scheduler.step()
                    if debug is not None:
                        idx = [names[str(s)] for s in batch["scene_names"]]
                        debug.write(json.dumps({"step": step, "epoch": epoch, "indices": idx}))
                        debug.write("\n")
                    step += 1
                    position += 1
                    samples_seen += batch_size
                    if position == len(batches):
                        epoch, position = epoch + 1, 0
                    stats = torch.tensor(
                        [terms.total.item(), terms.pos.item(), terms.cls.item(), stop.requested],
                        dtype=torch.float64,
                        device=device,
                    )
                    stats = sum_over_ranks(stats, d).cpu()
                    loss, pos, cls = (float(v) / d.world for v in stats[:3])
                    stopping = bool(stats[3] > 0)
                    now = time.perf_counter()
                    rate = batch_size / max(now - t_last, 1e-9)
                    losses.append(loss)
                    rates.append(rate)
                    last_loss = loss
                    row: Dict[str, object] = dict(
                        step=step,
                        epoch=epoch if position else epoch - 1,
                        samples_seen=samples_seen,
                        loss=loss,
                        pos=pos,
                        cls=cls,
                        lr=lr,
                        samples_per_s=rate,
                    )
                    last = step >= stop_at or stopping
                    validated = validator is not None and (
                        step % val_every == 0 or step == total_steps
                    )
                    if validated:
                        assert validator is not None
                        row.update(validator(model))
                    if log is not None:
                        log.write(row)
                        if validated or last:
                            log.plot()
                    if last or (ckpt_every > 0 and step % ckpt_every == 0):
                        checkpoint()
                    post = {"loss": f"{loss:.3f}", "lr": f"{lr:.2e}", "samples/s": f"{rate:.1f}"}
                    if validated:
                        post["val_I_minFDE6"] = f"{row['val_I_minFDE6']:.3f}"
                    bar.set_postfix(post, refresh=False)
                    bar.update(1)
                    t_last = time.perf_counter()
                    if last:
                        break
            finally:
                it.close()  # type: ignore[attr-defined]
    bar.close()
    if log is not None:
        log.close()
    if debug is not None:
        debug.close()
        torch.save(
            {k: v.cpu() for k, v in model.state_dict().items()},
            Path(a["debug_dir"]) / f"final-rank{d.rank}.pt",
        )
    mean_rate = float(np.mean(rates[1:] if len(rates) > 1 else rates)) if rates else 0.0
    return TrainResult(step, samples_seen, last_loss, mean_rate, losses, stopping)
