"""Which kinds of scene a model fails on: the scenes of ``python -m cooptraj.evaluate``'s
``per_scene.csv`` grouped by what their AOI does, with the model's minFDE at a configuration
(default I) beside the lane follower's, paired.

Each scene's AOI is put in one group per criterion, from its CSV alone (t = 19 is the present;
speeds over the five-step chords that end at t = 19 and at the last step, divided by the
chord's time from the scene's own timestamps, which span more than 0.5 s in the scenes
recorded below 10 Hz):

- ``speed``: its speed now, ``standing`` (< 1 m/s), ``slow`` (1-5), ``urban`` (5-10) or ``fast``
  (> 10 m/s);
- ``manoeuvre``: ``stops`` (moving now, under 1 m/s at the end), ``starts`` (standing now, moving
  at the end), ``turns`` (the heading of its last future chord differs from its heading now by
  over 30 degrees), ``brakes`` (final speed under 0.6 of the present one), ``speeds up`` (over
  1.4 of it) or ``steady``; ``standing`` when it stands at both ends;
- ``history``: ``stale`` if a position of its 20 observed steps repeats the previous one exactly
  (the tracking artefact of docs/real-track-artefacts.md), else ``clean``.

For each group: the number of scenes, the mean minFDE@6 and minFDE@1 of the configuration and
of the lane follower, and the paired gaps with their 95 % intervals (mean +- 1.96 standard
errors; given for groups of at least 10 scenes only, where that normal interval is near the
t interval, "-" otherwise). Then the ``--worst`` scenes
(default 10) by the configuration's minFDE@6, with their groups. Nothing here changes a table;
it says where the table's averages come from.

    python tools/scene_kinds.py EVAL_OUT/per_scene.csv --scenes DATA/forecasting [--config I] \
        [--worst 10] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np
from coop_signal import OBSERVED, read_stamped_tracks
from cooptraj.paired_interval import paired_interval
from cooptraj.per_scene_file import print_report, read_per_scene

#: Steps per speed chord (0.5 s at 10 Hz).
CHORD = 5
#: The fewest scenes of a group whose gaps get an interval.
MIN_INTERVAL_SCENES = 10
#: The criteria and their groups, in the order the tables show them.
GROUPS = {
    "speed": ("standing", "slow", "urban", "fast"),
    "manoeuvre": ("standing", "starts", "stops", "turns", "brakes", "speeds up", "steady"),
    "history": ("clean", "stale"),
}


def _chord(track: np.ndarray, stamps_s: np.ndarray, end: int) -> np.ndarray:
    """Velocity (m/s) over the :data:`CHORD`-step chord that ends at step ``end``."""
    return (track[end] - track[end - CHORD]) / (stamps_s[end] - stamps_s[end - CHORD])


def kinds_of(aoi: np.ndarray, stamps_s: np.ndarray) -> Dict[str, str]:
    """The AOI's group under each criterion of :data:`GROUPS`. ``aoi`` holds its [50, 2]
    positions (m), all observed; ``stamps_s`` the scene's 50 increasing timestamps (s)."""
    v_now = _chord(aoi, stamps_s, OBSERVED - 1)
    v_end = _chord(aoi, stamps_s, len(aoi) - 1)
    speed_now, speed_end = float(np.hypot(*v_now)), float(np.hypot(*v_end))
    speed = (
        "standing"
        if speed_now < 1.0
        else "slow"
        if speed_now < 5.0
        else "urban"
        if speed_now <= 10.0
        else "fast"
    )
    if speed_now < 1.0:
        manoeuvre = "standing" if speed_end < 1.0 else "starts"
    elif speed_end < 1.0:
        manoeuvre = "stops"
    else:
        turn = math.atan2(float(v_now[0] * v_end[1] - v_now[1] * v_end[0]), float(v_now @ v_end))
        ratio = speed_end / speed_now
        manoeuvre = (
            "turns"
            if abs(math.degrees(turn)) > 30.0
            else "brakes"
            if ratio < 0.6
            else "speeds up"
            if ratio > 1.4
            else "steady"
        )
    history = aoi[:OBSERVED]
    stale = bool((np.abs(np.diff(history, axis=0)).sum(axis=1) == 0.0).any())
    return {"speed": speed, "manoeuvre": manoeuvre, "history": "stale" if stale else "clean"}


def read_errors(path: Path, config: str) -> Dict[str, Dict[str, float]]:
    """Per scene: the configuration's and the lane follower's minFDE@6 and @1 (m)."""
    table = read_per_scene(path)
    hint = " (evaluate without --no-training-free)"
    columns = {
        "model6": table.column(f"{config} minFDE@6"),
        "model1": table.column(f"{config} minFDE@1"),
        "lane6": table.column("lane-follower minFDE@6", hint),
        "lane1": table.column("lane-follower minFDE@1", hint),
    }
    return {n: {k: float(v[i]) for k, v in columns.items()} for i, n in enumerate(table.scenes)}


def report(
    errors: Dict[str, Dict[str, float]], kinds: Dict[str, Dict[str, str]], config: str, worst: int
) -> str:
    """The markdown tables: per criterion and group, then the worst scenes."""

    def cell(a: np.ndarray, b: np.ndarray) -> str:
        if len(a) < MIN_INTERVAL_SCENES:
            return "-"
        mean, half = paired_interval(a, b)
        return f"{mean:+.2f} ± {half:.2f}"

    out = [
        f"{len(errors)} scenes; configuration {config} against the lane follower (LF), minFDE "
        "in metres, gaps paired with their 95 % intervals.",
        "",
    ]
    for criterion, groups in GROUPS.items():
        out += [
            f"| {criterion} | scenes | {config} @6 | LF @6 | {config} − LF @6 | {config} @1 "
            f"| LF @1 | {config} − LF @1 |",
            "|---|--:|--:|--:|--:|--:|--:|--:|",
        ]
        for group in groups:
            names = [n for n in errors if kinds[n][criterion] == group]
            if not names:
                continue
            col = {k: np.array([errors[n][k] for n in names]) for k in errors[names[0]]}
            out.append(
                f"| {group} | {len(names)} | {col['model6'].mean():.2f} | {col['lane6'].mean():.2f}"
                f" | {cell(col['model6'], col['lane6'])} | {col['model1'].mean():.2f}"
                f" | {col['lane1'].mean():.2f} | {cell(col['model1'], col['lane1'])} |"
            )
        out.append("")
    ranked = sorted(errors, key=lambda n: -errors[n]["model6"])[:worst]
    out += [
        f"The {len(ranked)} worst scenes by {config} minFDE@6:",
        "",
        f"| scene | {config} @6 | LF @6 | {config} @1 | LF @1 | speed | manoeuvre | history |",
        "|---|--:|--:|--:|--:|---|---|---|",
    ]
    for n in ranked:
        e, k = errors[n], kinds[n]
        out.append(
            f"| {n} | {e['model6']:.2f} | {e['lane6']:.2f} | {e['model1']:.2f} | {e['lane1']:.2f}"
            f" | {k['speed']} | {k['manoeuvre']} | {k['history']} |"
        )
    return "\n".join(out) + "\n"


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("per_scene", type=Path, help="per_scene.csv of python -m cooptraj.evaluate")
    p.add_argument("--scenes", type=Path, required=True, help="the folder of the scene CSVs")
    p.add_argument("--config", default="I", help="the configuration to group (default I)")
    p.add_argument("--worst", type=int, default=10, help="how many worst scenes to list")
    p.add_argument("--out", type=Path, help="also write the tables to this markdown file")
    args = p.parse_args(argv)
    if args.worst < 0:
        p.error("--worst must be at least 0")
    try:
        errors = read_errors(args.per_scene, args.config)
        kinds: Dict[str, Dict[str, str]] = {}
        for name in errors:
            path = args.scenes / f"{name}.csv"
            if not path.is_file():
                raise ValueError(f"{path}: no such scene (per_scene.csv names {name!r})")
            stamps, aoi, _ = read_stamped_tracks(path)
            if not np.isfinite(aoi).all():
                raise ValueError(f"{path}: the AGENT misses a step")
            kinds[name] = kinds_of(aoi, stamps)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    text = report(errors, kinds, args.config, args.worst)
    print_report(text, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
