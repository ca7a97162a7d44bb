"""The pathway experiment (issue "Cooperative trajectories must reach the prediction", section 2):
do others' transmitted trajectories reach the AOI's prediction? From ``python -m
cooptraj.evaluate``'s ``per_scene.csv`` on held-out leader-event scenes: minFDE@6 and @1 at I,
II and III, and the paired gaps III - I, III - II and II - I over scenes, each with its 95 %
interval (mean +- 1.96 standard errors) and relative to I. The finding the issue asks for: III
below I by at least 15 % at K = 6 and at K = 1, with an interval that excludes zero, and III
below II. The verdict is printed as it comes out; nothing is tuned to it.

    cooptraj synth is not needed: train and evaluate generate the scenes (--family leader-event).
    python -m cooptraj.train --preset tiny --synthetic 4000 --generator-seed 11 \\
        --family leader-event --val-synthetic 300 --val-generator-seed 12 --batch-size 32 \\
        --steps 3000 --threads 2 --val-every 1000 --val-scenes 300 --seed 0 --out RUN
    python -m cooptraj.evaluate RUN/checkpoint.pt --synthetic 600 --generator-seed 1001 \\
        --family leader-event --out EVAL --no-sweeps --plot-scenes 0
    python tools/pathway.py EVAL/per_scene.csv [--out EVAL/pathway.md]

``--capacity OTHER/per_scene.csv`` compares two models on the same scenes instead (run 7 of
docs/results.md): this one's III against OTHER's I, paired by scene. With this model trained
on configuration III's draws and OTHER on I's (``--train-draws``, ``--supervise aoi``), it asks
whether the network can use others' trajectories at all when every sample carries them.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from cooptraj.atomic_io import write_text_atomic
from cooptraj.paired_interval import paired_interval

CONFIGS = ("I", "II", "III")
#: The relative gain of III over I the issue asks for, at K = 6 and K = 1.
TARGET = 0.15


def read(path: Path) -> Dict[str, np.ndarray]:
    """``<config> minFDE@<k>`` columns of a per-scene CSV, metres, and ``scene`` (names)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no scenes")
    out = {"scene": np.array([r["scene"] for r in rows])}
    for c in CONFIGS:
        for k in (6, 1):
            col = f"{c} minFDE@{k}"
            if col not in rows[0]:
                raise SystemExit(f"{path}: no column {col!r} (evaluate with configs I, II, III)")
            out[col] = np.array([float(r[col]) for r in rows])
    return out


def gap_cell(a: np.ndarray, b: np.ndarray, reference: np.ndarray) -> str:
    """``a - b`` in cm with its interval, and relative to ``reference``'s mean."""
    mean, half = paired_interval(a, b)
    return f"{100 * mean:+.1f} ± {100 * half:.1f} cm ({100 * mean / reference.mean():+.1f} %)"


def capacity_report(
    mine: Dict[str, np.ndarray], other: Dict[str, np.ndarray]
) -> Tuple[List[str], bool]:
    """This model's III against ``other``'s I on the same scenes: the markdown lines, and
    whether III is below I by at least :data:`TARGET` at both K with an interval excluding
    zero."""
    if not np.array_equal(mine["scene"], other["scene"]):
        raise SystemExit("--capacity: the two per-scene tables hold different scenes")
    n = len(mine["scene"])
    lines = [f"{n} scenes.", "", "| K | other at I | this at III | this at I | III - other's I |"]
    lines.append("|---|---:|---:|---:|---|")
    holds = True
    for k in (6, 1):
        ref, iii = other[f"I minFDE@{k}"], mine[f"III minFDE@{k}"]
        own_i = mine[f"I minFDE@{k}"]
        cell = gap_cell(iii, ref, ref)
        lines.append(f"| {k} | {ref.mean():.3f} | {iii.mean():.3f} | {own_i.mean():.3f} | {cell} |")
        gain, half = paired_interval(iii, ref)
        holds &= -gain >= TARGET * ref.mean() and gain + half < 0
    verdict = "holds" if holds else "does NOT hold"
    lines += [
        "",
        f"minFDE in metres; the gap in cm, paired over scenes, 95 % interval. III below the "
        f"other model's I by >= {TARGET:.0%} at K = 6 and K = 1, interval excluding zero: "
        f"{verdict}.",
    ]
    return lines, holds


def report(cols: Dict[str, np.ndarray]) -> Tuple[List[str], bool]:
    """The markdown lines, and whether the finding holds."""
    n = len(cols["scene"])
    lines = [f"{n} scenes.", "", "| K | I | II | III | III - I | III - II | II - I |"]
    lines.append("|---|---:|---:|---:|---|---|---|")
    holds = True
    for k in (6, 1):
        i, ii, iii = (cols[f"{c} minFDE@{k}"] for c in CONFIGS)
        cells = [gap_cell(a, b, i) for a, b in ((iii, i), (iii, ii), (ii, i))]
        lines.append(
            f"| {k} | {i.mean():.3f} | {ii.mean():.3f} | {iii.mean():.3f} | "
            + " | ".join(cells)
            + " |"
        )
        gain, half = paired_interval(iii, i)
        below_ii, _ = paired_interval(iii, ii)
        holds &= -gain >= TARGET * i.mean() and gain + half < 0 and below_ii < 0
    verdict = "holds" if holds else "does NOT hold"
    lines += [
        "",
        f"minFDE in metres; gaps in cm, paired over scenes, 95 % intervals. The finding (III "
        f"below I by >= {TARGET:.0%} at K = 6 and K = 1, interval excluding zero, III below II) "
        f"{verdict}.",
    ]
    return lines, holds


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("per_scene", type=Path, help="per_scene.csv of python -m cooptraj.evaluate")
    ap.add_argument("--out", type=Path, help="also write the table (markdown) here")
    ap.add_argument(
        "--capacity", type=Path, metavar="OTHER", help="compare III against OTHER's I instead"
    )
    args = ap.parse_args(argv)
    cols = read(args.per_scene)
    if args.capacity is not None:
        lines, holds = capacity_report(cols, read(args.capacity))
    else:
        lines, holds = report(cols)
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out is not None:
        write_text_atomic(args.out, text)
    return 0 if holds else 1


if __name__ == "__main__":
    raise SystemExit(main())
