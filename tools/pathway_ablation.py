"""Does a model's prediction of the AOI change at all when others' trajectories are taken away?
(Issue "Cooperative trajectories must reach the prediction", section 3, last question.)

On held-out scenes at configuration III (every other actor transmits its trajectory, beta 1),
each batch is predicted twice: as built, and with the trajectory pathway cut. Cutting means the
trajectory actors' future steps zeroed in their TCN input, and no T2L or T2A edges. The script
reports:
- per AOI, the largest change of any predicted coordinate, in metres (0 means the pathway carries
  nothing to the AOI);
- the T2A edges into each AOI;
- minFDE@6 with and without the pathway.

    python tools/pathway_ablation.py models/tiny-leader-event --synthetic 200 \\
        --generator-seed 1001 --family leader-event
"""

from __future__ import annotations

import argparse
from typing import List, Optional, Sequence

import cooptraj
import numpy as np
import torch
from cooptraj import _native
from torch import Tensor


def cut_trajectories(batch: dict) -> dict:
    """``batch`` without the trajectory pathway: the trajectory actors' future TCN input zeroed
    (steps after the present, ``NOW_STEP``) and no T2L / T2A edges."""
    out = dict(batch)
    seq = batch["actor_seq"].clone()
    seq[batch["actor_kind"] == _native.TRAJECTORY_KIND, :, _native.NOW_STEP + 1 :] = 0.0
    out["actor_seq"] = seq
    for e in ("edge_t2l", "edge_t2a"):
        out[e] = batch[e][:, :0]
        out[e + "_attr"] = batch[e + "_attr"][:0]
    return out


def min_fde(traj: Tensor, gt: Tensor) -> Tensor:
    """minFDE over the modes of ``traj`` [A, K, 30, 2] against ``gt`` [A, 30, 2], metres."""
    return (traj[:, :, -1] - gt[:, None, -1]).norm(dim=-1).amin(dim=1)


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model", help="an export folder (python -m cooptraj.export)")
    ap.add_argument("--synthetic", type=int, default=200, metavar="N")
    ap.add_argument("--generator-seed", type=int, default=1001, metavar="S")
    ap.add_argument("--family", default="leader-event", choices=("default", "leader-event"))
    ap.add_argument("--batch-size", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    model = cooptraj.load_model(args.model)
    model.eval()
    ds = cooptraj.SyntheticDataset(
        scenes=args.synthetic,
        generator_seed=args.generator_seed,
        family=args.family,
        mode="eval",
        theta_gt=1.0,
        theta_type=1.0,
        theta_aoi=False,
        beta=1.0,
    )
    change: List[Tensor] = []
    edges: List[int] = []
    fde_with: List[Tensor] = []
    fde_without: List[Tensor] = []
    with torch.no_grad():
        for start in range(0, len(ds), args.batch_size):
            b = cooptraj.to_torch(ds.batch(range(start, min(len(ds), start + args.batch_size))))
            aoi = b["actor_is_aoi"]
            full, cut = model(b), model(cut_trajectories(b))
            change.append((full.traj[aoi] - cut.traj[aoi]).abs().amax(dim=(1, 2, 3)))
            targets = b["edge_t2a"][1]
            edges += [int((targets == i).sum()) for i in aoi.nonzero()[:, 0]]
            gt = b["gt_future"][aoi]
            fde_with.append(min_fde(full.traj[aoi], gt))
            fde_without.append(min_fde(cut.traj[aoi], gt))
    d = torch.cat(change).numpy()
    print(f"{len(d)} AOIs of {args.family} scenes (seed {args.generator_seed}), configuration III")
    print(
        "largest change of an AOI coordinate without the trajectory pathway, m: "
        f"median {np.median(d):.3f}, 90 % {np.quantile(d, 0.9):.3f}, max {d.max():.3f}"
    )
    print(
        f"T2A edges into the AOI: median {np.median(edges):.0f}, "
        f"none for {sum(e == 0 for e in edges)} of {len(edges)}"
    )
    print(
        f"minFDE@6 with the pathway {torch.cat(fde_with).mean():.3f} m, "
        f"without {torch.cat(fde_without).mean():.3f} m"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
