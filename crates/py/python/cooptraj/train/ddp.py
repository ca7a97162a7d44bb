"""PyTorch's own distributed data parallel for the trainer: the process group from the
``torchrun`` environment (gloo on CPU, nccl on CUDA) and the few collectives the trainer uses.

A single process (no ``WORLD_SIZE`` in the environment, or 1) needs no process group: every
helper here is then the identity."""

from __future__ import annotations

import os
from dataclasses import dataclass
from datetime import timedelta

import torch
import torch.distributed as dist

__all__ = ["Dist", "init_distributed", "shutdown_distributed", "sum_over_ranks"]

#: How long a collective may wait for the slowest rank (a validation pass included).
COLLECTIVE_TIMEOUT = timedelta(hours=2)


@dataclass(frozen=True)
class Dist:
    """This process's place in the run: ``rank`` of ``world`` processes, ``local_rank`` on its
    machine (the GPU index on CUDA)."""

    rank: int = 0
    world: int = 1
    local_rank: int = 0
    local_world: int = 1

    @property
    def enabled(self) -> bool:
        return self.world > 1

    @property
    def is_main(self) -> bool:
        """Rank 0: the only one that writes logs and checkpoints."""
        return self.rank == 0


def environment() -> Dist:
    """The ranks ``torchrun`` describes in the environment (a single process without it)."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world <= 1:
        return Dist()
    rank = int(os.environ["RANK"])
    return Dist(
        rank=rank,
        world=world,
        local_rank=int(os.environ.get("LOCAL_RANK", rank)),
        local_world=int(os.environ.get("LOCAL_WORLD_SIZE", world)),
    )


def init_distributed(device: str) -> Dist:
    """Joins the process group of the environment's run: nccl on ``cuda`` (this rank's GPU is
    ``cuda:LOCAL_RANK``), gloo on ``cpu``."""
    d = environment()
    if not d.enabled:
        return d
    if device == "cuda":
        torch.cuda.set_device(d.local_rank)
    if not dist.is_initialized():
        backend = "nccl" if device == "cuda" else "gloo"
        dist.init_process_group(backend, timeout=COLLECTIVE_TIMEOUT)
    return d


def shutdown_distributed(d: Dist) -> None:
    if d.enabled and dist.is_initialized():
        dist.destroy_process_group()


def sum_over_ranks(values: torch.Tensor, d: Dist) -> torch.Tensor:
    """``values`` summed over all ranks (in place; the tensor itself in a single process)."""
    if d.enabled:
        dist.all_reduce(values, op=dist.ReduceOp.SUM)
    return values
