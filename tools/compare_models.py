"""Two models on the same scenes, paired: every configuration that both ``per_scene.csv`` files of
``python -m cooptraj.evaluate`` hold (Baseline, I-VI), at minFDE and minADE for K = 6 and K = 1.

For each: the mean of A, the mean of B, the paired gap A - B with its 95 % interval (mean +-
1.96 standard errors over scenes), the share of scenes on which A is better, and a verdict:
``A better`` (the interval lies below zero), ``B better`` (above zero) or ``within noise``. The
training-free columns (constant velocity, lane follower) are left out: both files hold the same
values there, and ``baselines.md`` already pairs each configuration with them.

The two files must cover the same scenes in the same order, and where an ``eval.json`` lies
beside each, both must have evaluated the same set with the same cooperative draws (its
``data``, ``synthetic``, ``generator_seed``, ``family`` and ``seed``); otherwise it is an error
naming the files. A configuration that only one file holds (a Baseline, say) is named in a note
under the table, not compared. At least two scenes are needed for an interval.

    python tools/compare_models.py A/per_scene.csv B/per_scene.csv --names new,bundled \
        [--out compare.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from cooptraj.paired_interval import paired_interval
from cooptraj.per_scene_file import PerScene, print_report, read_eval_json, read_per_scene

#: The per-scene metrics compared, as ``per_scene.csv`` names them.
METRICS = ("minFDE@6", "minADE@6", "minFDE@1", "minADE@1")
#: Configurations of ``per_scene.csv`` that need no weights: not compared.
TRAINING_FREE = ("const-velocity", "lane-follower")
#: The ``eval.json`` entries that say which scenes and draws were evaluated.
SAME_SET_KEYS = ("data", "synthetic", "generator_seed", "family", "seed")


def configs_of(table: PerScene) -> List[str]:
    """The model configurations of a file, in its column order."""
    seen: List[str] = []
    for col in table.columns:
        name = col.rsplit(" ", 1)[0]
        if name not in seen and name not in TRAINING_FREE:
            seen.append(name)
    return seen


def check_same_set(a: PerScene, b: PerScene) -> None:
    """Raises ``ValueError`` unless ``a`` and ``b`` hold the same scenes, in one order, and
    their ``eval.json`` files (where both exist) agree on the set and the draws."""
    if a.scenes != b.scenes:
        only = sorted(set(a.scenes) ^ set(b.scenes))
        why = f"scenes in one only: {', '.join(only[:5])}" if only else "another scene order"
        raise ValueError(f"{a.path} and {b.path} cover different scenes ({why})")
    if len(a.scenes) < 2:
        raise ValueError(f"{a.path}: one scene gives no paired interval; need at least two")
    info_a, info_b = read_eval_json(a.path), read_eval_json(b.path)
    if info_a is None or info_b is None:
        return
    for key in SAME_SET_KEYS:
        if info_a.get(key) != info_b.get(key):
            raise ValueError(
                f"{a.path} and {b.path} were evaluated differently: eval.json {key!r} is "
                f"{info_a.get(key)!r} against {info_b.get(key)!r}"
            )


def compare(a: PerScene, b: PerScene) -> Tuple[List[Dict[str, object]], List[Tuple[str, str]]]:
    """One row per (configuration, metric) that both files hold, and (configuration, "A" or
    "B") for each configuration only one of them holds."""
    check_same_set(a, b)
    configs_a, configs_b = configs_of(a), configs_of(b)
    shared = [c for c in configs_a if c in configs_b]
    if not shared:
        raise ValueError(f"{a.path} and {b.path} share no configuration")
    notes = [(c, "A") for c in configs_a if c not in configs_b]
    notes += [(c, "B") for c in configs_b if c not in configs_a]
    rows: List[Dict[str, object]] = []
    for config in shared:
        for metric in METRICS:
            col = f"{config} {metric}"
            if col not in a.columns or col not in b.columns:
                continue
            va, vb = a.columns[col], b.columns[col]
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
    return rows, notes


def markdown(
    rows: Sequence[Dict[str, object]],
    notes: Sequence[Tuple[str, str]],
    names: Tuple[str, str],
    scenes: int,
) -> str:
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
    if notes:
        owner = {"A": a, "B": b}
        lines += ["", *(f"- {c}: only in {owner[w]}'s file, not compared" for c, w in notes)]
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
        rows, notes = compare(a, b)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    text = markdown(rows, notes, (names[0], names[1]), len(a.scenes))
    print_report(text, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
