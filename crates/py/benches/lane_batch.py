"""What the LaneConv benches share: their command line (``--d``, ``--reps``, ``--threads``) and
the lane graph of one batch of 64 synthetic scenes (``SyntheticDataset(scenes=200,
generator_seed=0)``, 48,393 lane nodes)."""

from __future__ import annotations

import argparse
from typing import List, Tuple

import cooptraj
import torch
from cooptraj.nn.stacked_lane_conv import LaneGraph
from torch import Tensor

#: The lane relations of SPEC 3, in the order of ``relation_edges``.
LANE_REL = [f"pre{k}" for k in range(6)] + [f"suc{k}" for k in range(6)] + ["left", "right"]


def lane_bench_setup(doc: str) -> Tuple[argparse.Namespace, List[Tensor], LaneGraph]:
    """Parses the command line (described by the first line of ``doc``), sets torch's thread
    count, and returns the arguments, the batch's lane edge arrays and their :class:`LaneGraph`."""
    ap = argparse.ArgumentParser(description=doc.split("\n")[0])
    ap.add_argument("--d", type=int, default=32, help="feature width (small 32, paper 256)")
    ap.add_argument("--reps", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    ds = cooptraj.SyntheticDataset(scenes=200, generator_seed=0, mode="train")
    b = cooptraj.to_torch(ds.batch(range(64)))
    edges = [b[f"lane_{r}"] for r in LANE_REL]
    return args, edges, LaneGraph(edges, b["lane_ctr"].shape[0])
