"""Why might the Baseline beat the full model at configuration I? (Issue "Cooperative
trajectories must reach the prediction", section 4.) Counts, on the training draws of a
synthetic training set (the paper's scheme, SPEC 5: theta_gt, theta_type ~ U[0, 1], beta ~
U[0, 2) per cooperative actor), what each model is taught:

- supervised actors and supervised future steps per sample: the Baseline supervises every actor
  with a future; the full model leaves trajectory actors out;
- how often the full model sees a sample like configuration I: nobody transmits anything, and
  (weaker) the AOI transmits no path;
- the parameters of both models, and, from two training logs, the validation minFDE@6 at I
  against samples seen (learning speed).

    python tools/baseline_lead.py --synthetic 2000 --generator-seed 7 --preset small \\
        [--logs docs/results/small-synth-v2/train_log_full.csv \\
                docs/results/small-synth-v2/train_log_baseline.csv] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import csv
from typing import Dict, List, Optional, Sequence

import cooptraj
import numpy as np
from cooptraj import _native
from cooptraj.atomic_io import write_text_atomic
from cooptraj.nn import CoopTrajNet, config_from_preset, count_parameters


def draws(ds: cooptraj.ArgoverseDataset) -> Dict[str, np.ndarray]:
    """Per sample: supervised actors and steps, cooperative actors, whether the AOI transmits."""
    out: Dict[str, List[float]] = {"actors": [], "steps": [], "coop": [], "aoi_coop": []}
    for i in range(len(ds)):
        s = ds[i]
        kind, valid = s["actor_kind"], s["gt_valid"]
        supervised = (kind != _native.TRAJECTORY_KIND) & valid.any(axis=1)
        out["actors"].append(supervised.sum())
        out["steps"].append(valid[supervised].sum())
        out["coop"].append((kind != 0).sum())
        out["aoi_coop"].append(kind[s["actor_is_aoi"]].any())
    return {k: np.array(v, dtype=float) for k, v in out.items()}


def val_curve(path: str) -> Dict[int, float]:
    """``samples_seen -> val_I_minFDE6`` of a ``log.csv``."""
    with open(path, newline="") as f:
        return {
            int(r["samples_seen"]): float(r["val_I_minFDE6"])
            for r in csv.DictReader(f)
            if r.get("val_I_minFDE6")
        }


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--synthetic", type=int, default=2000, metavar="N")
    ap.add_argument("--generator-seed", type=int, default=7, metavar="S")
    ap.add_argument("--seed", type=int, default=0, help="the trainer's --seed (draws)")
    ap.add_argument("--preset", default="small")
    ap.add_argument("--logs", nargs=2, metavar=("FULL", "BASELINE"), help="two log.csv files")
    ap.add_argument("--out", metavar="FILE", help="also write the report there (Markdown)")
    args = ap.parse_args(argv)
    common = dict(scenes=args.synthetic, generator_seed=args.generator_seed, seed=args.seed)
    full = draws(cooptraj.SyntheticDataset(**common, mode="train"))
    base = draws(cooptraj.SyntheticDataset(**common, mode="train", theta_gt=0.0))
    n = len(full["actors"])
    params = [
        count_parameters(CoopTrajNet(config_from_preset(args.preset, baseline=b)))
        for b in (False, True)
    ]
    lines = [
        f"# What the full model and the Baseline are taught: {n} training scenes of generator "
        f"seed {args.generator_seed}, draws of --seed {args.seed}, epoch 0",
        "",
        "| per sample | full model | Baseline |",
        "|---|---:|---:|",
        f"| supervised actors (mean) | {full['actors'].mean():.1f} | {base['actors'].mean():.1f} |",
        f"| supervised future steps (mean) | {full['steps'].mean():.0f} | "
        f"{base['steps'].mean():.0f} |",
        f"| cooperative actors (mean) | {full['coop'].mean():.1f} | {base['coop'].mean():.1f} |",
        f"| samples like I: nobody transmits | {100 * (full['coop'] == 0).mean():.1f} % | "
        f"{100 * (base['coop'] == 0).mean():.1f} % |",
        f"| samples whose AOI transmits no path | {100 * (1 - full['aoi_coop'].mean()):.1f} % | "
        f"{100 * (1 - base['aoi_coop'].mean()):.1f} % |",
        f"| parameters ({args.preset}) | {params[0]:,} | {params[1]:,} |",
    ]
    share = full["actors"].sum() / base["actors"].sum()
    lines += ["", f"The full model supervises {100 * share:.0f} % of the Baseline's actors."]
    if args.logs:
        curves = [val_curve(p) for p in args.logs]
        lines += ["", "| samples seen | val minFDE@6 at I, full | Baseline |", "|---:|---:|---:|"]
        for seen in sorted(set(curves[0]) & set(curves[1])):
            lines.append(f"| {seen:,} | {curves[0][seen]:.3f} | {curves[1][seen]:.3f} |")
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        write_text_atomic(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
