"""Two models on the same scenes, paired: every configuration that both ``per_scene.csv`` files of
``python -m cooptraj.evaluate`` hold (Baseline, I-VI), at minFDE and minADE for K = 6 and K = 1.

For each: the mean of A, the mean of B, the paired gap A - B with its 95 % interval (mean +-
1.96 standard errors over scenes), the share of scenes on which A is better, and a verdict:
``A better`` (the interval lies below zero), ``B better`` (above zero) or ``within noise``. The
training-free columns (constant velocity, lane follower) are left out: both files hold the same
values there, and ``baselines.md`` already pairs each configuration with them.

The two files must cover the same scenes in the same order (both evaluations of one ``--data``
folder or one ``--synthetic N --generator-seed S`` set, with the same ``--seed``); anything else
is an error naming the file.

    python tools/compare_models.py A/per_scene.csv B/per_scene.csv --names new,bundled \
        [--out compare.md]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from cooptraj.paired_interval import paired_interval

#: The per-scene metrics compared, as ``per_scene.csv`` names them.
METRICS = ("minFDE@6", "minADE@6", "minFDE@1", "minADE@1")
#: Configurations of ``per_scene.csv`` that need no weights: not compared.
TRAINING_FREE = ("const-velocity", "lane-follower")


def read_per_scene(path: Path) -> Tuple[List[str], Dict[str, np.ndarray]]:
    """The scene names and every column (float, m) of one ``per_scene.csv``."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise ValueError(f"{path}: {e.strerror or e}") from None
    if not rows or "scene" not in rows[0]:
        raise ValueError(f"{path}: not a per_scene.csv (no rows, or no 'scene' column)")
    columns: Dict[str, np.ndarray] = {}
    for col in rows[0]:
        if col == "scene":
            continue
        try:
            columns[col] = np.array([float(r[col]) for r in rows])
        except (TypeError, ValueError):
            raise ValueError(f"{path}: column {col!r} holds a value that is not a number") from None
        if not np.isfinite(columns[col]).all():
            raise ValueError(f"{path}: column {col!r} holds NaN or inf")
    return [r["scene"] for r in rows], columns


def configs_of(columns: Dict[str, np.ndarray]) -> List[str]:
    """The model configurations of a file, in its column order."""
    seen: List[str] = []
    for col in columns:
        name = col.rsplit(" ", 1)[0]
        if name not in seen and name not in TRAINING_FREE:
            seen.append(name)
    return seen


def compare(
    a: Tuple[List[str], Dict[str, np.ndarray]],
    b: Tuple[List[str], Dict[str, np.ndarray]],
    paths: Tuple[Path, Path],
) -> List[Dict[str, object]]:
    """One row per (configuration, metric) that both files hold."""
    (names_a, cols_a), (names_b, cols_b) = a, b
    if names_a != names_b:
        only = sorted(set(names_a) ^ set(names_b))
        why = f"scenes in one only: {', '.join(only[:5])}" if only else "another scene order"
        raise ValueError(f"{paths[0]} and {paths[1]} cover different scenes ({why})")
    shared = [c for c in configs_of(cols_a) if c in configs_of(cols_b)]
    if not shared:
        raise ValueError(f"{paths[0]} and {paths[1]} share no configuration")
    rows: List[Dict[str, object]] = []
    for config in shared:
        for metric in METRICS:
            col = f"{config} {metric}"
            if col not in cols_a or col not in cols_b:
                continue
            va, vb = cols_a[col], cols_b[col]
            mean, half = paired_interval(va, vb)
            verdict = (
                "A better" if mean + half < 0 else "B better" if mean - half > 0 else "within noise"
            )
            rows.append(
                {
                    "config": config,
                    "metric": metric,
                    "a": float(va.mean()),
                    "b": float(vb.mean()),
                    "gap": mean,
                    "half": half,
                    "a_better_share": float((va < vb).mean()),
                    "verdict": verdict,
                }
            )
    return rows


def markdown(rows: Sequence[Dict[str, object]], names: Tuple[str, str], scenes: int) -> str:
    a, b = names
    verdicts = {
        "A better": f"{a} better",
        "B better": f"{b} better",
        "within noise": "within noise",
    }
    lines = [
        f"{a} (A) against {b} (B), paired over {scenes} scenes; gap A - B with its 95 % interval.",
        "",
        f"| config | metric | {a} (m) | {b} (m) | {a} - {b} (m) | scenes {a} better | verdict |",
        "|---|---|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['config']} | {r['metric']} | {r['a']:.3f} | {r['b']:.3f} "
            f"| {r['gap']:+.3f} ± {r['half']:.3f} | {100 * float(r['a_better_share']):.0f} % "
            f"| {verdicts[str(r['verdict'])]} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a", type=Path, help="per_scene.csv of model A")
    p.add_argument("b", type=Path, help="per_scene.csv of model B")
    p.add_argument("--names", default="A,B", help="the two models' names, comma-separated")
    p.add_argument("--out", type=Path, help="also write the table to this markdown file")
    args = p.parse_args(argv)
    names = tuple(n.strip() for n in args.names.split(","))
    if len(names) != 2 or not all(names):
        p.error(f"--names {args.names!r}: give two names, comma-separated")
    try:
        a, b = read_per_scene(args.a), read_per_scene(args.b)
        rows = compare(a, b, (args.a, args.b))
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    text = markdown(rows, (names[0], names[1]), len(a[0]))
    if args.out is not None:
        from cooptraj.atomic_io import write_text_atomic

        write_text_atomic(args.out, text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
