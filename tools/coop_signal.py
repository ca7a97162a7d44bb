"""Where others' cooperative information can help the AOI: the gaps III - I and VI - IV of
``python -m cooptraj.evaluate``'s ``per_scene.csv``, split by the AOI's situation.

Each scene is put in one group, from its CSV alone (AOI frame at the last observed step, t = 19):

- ``leader, surprising``: a vehicle ahead in the AOI's lane (0 < longitudinal <= 50 m,
  |lateral| <= 2.5 m, the nearest such) whose 3 s future ends more than ``--surprise`` metres
  (default 2) from its constant-velocity extrapolation: a braking or accelerating leader, whose
  transmitted trajectory tells the AOI something its history does not;
- ``leader, steady``: a leader that keeps its speed (its trajectory adds little to its history);
- ``no leader``.

For each group: the number of scenes, minFDE@6 (and @1) at I, III, IV and VI, and the paired
gaps with a 95 % interval (mean +- 1.96 standard errors). A negative gap: the cooperative
information helped. Nothing here changes the table; it says where the table's averages come from.

Then the paper's orderings over all scenes, each a paired gap at K = 6 and K = 1 with its
interval and a verdict: ``holds`` (the interval lies below zero), ``reversed`` (above zero) or
``within noise``. IV < I, III < I, VI < IV and, where ``per_scene.csv`` has a Baseline, I <
Baseline (the paper's full model at I beats its Baseline: 1.093 against 1.137 m).

    python tools/coop_signal.py EVAL_OUT/per_scene.csv --scenes DATA/forecasting [--surprise 2]
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from cooptraj.paired_interval import paired_interval

OBSERVED = 20  # steps of history; t = 19 is the present
STEPS = 50


def read_stamped_tracks(path: Path) -> Tuple[np.ndarray, np.ndarray, List[np.ndarray]]:
    """The scene's 50 timestamps (s), the AOI's [50, 2] positions and every other track's (NaN
    where a step is missing). A file that is not an Argoverse 1 forecasting CSV is a
    ``ValueError`` naming it (and the line)."""
    rows: Dict[str, List[Tuple[float, float, float]]] = {}
    kinds: Dict[str, str] = {}
    try:
        with open(path, newline="", encoding="utf-8") as f:
            for line, r in enumerate(csv.DictReader(f), start=2):
                try:
                    row = (float(r["TIMESTAMP"]), float(r["X"]), float(r["Y"]))
                    track, kind = r["TRACK_ID"], r["OBJECT_TYPE"]
                except KeyError as e:
                    raise ValueError(f"{path}: no column {e.args[0]!r}") from None
                except (TypeError, ValueError):
                    raise ValueError(
                        f"{path}: line {line}: a field is missing or no number"
                    ) from None
                rows.setdefault(track, []).append(row)
                kinds[track] = kind
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ValueError(f"{path}: cannot be read ({e})") from None
    stamps = sorted({t for track in rows.values() for t, _, _ in track})
    if len(stamps) != STEPS:
        raise ValueError(f"{path}: {len(stamps)} timestamps, expected {STEPS}")
    step_of = {t: i for i, t in enumerate(stamps)}
    aoi: Optional[np.ndarray] = None
    others: List[np.ndarray] = []
    for tid, track in rows.items():
        pos = np.full((STEPS, 2), np.nan)
        for t, x, y in track:
            pos[step_of[t]] = (x, y)
        if kinds[tid] == "AGENT":
            aoi = pos
        else:
            others.append(pos)
    if aoi is None:
        raise ValueError(f"{path}: no AGENT track")
    return np.array(stamps), aoi, others


def read_tracks(path: Path) -> Tuple[np.ndarray, List[np.ndarray]]:
    """The AOI's [50, 2] positions and every other track's (NaN where a step is missing)."""
    _, aoi, others = read_stamped_tracks(path)
    return aoi, others


def leader_surprise(aoi: np.ndarray, others: Sequence[np.ndarray]) -> Optional[float]:
    """The nearest leader's constant-velocity error at the last step, metres; None without a
    leader (or if the AOI stands still, so that it has no heading)."""
    p, heading = aoi[OBSERVED - 1], aoi[OBSERVED - 1] - aoi[OBSERVED - 2]
    speed = float(np.hypot(*heading))
    if not math.isfinite(speed) or speed < 0.05:  # under 0.5 m/s
        return None
    h = heading / speed
    best: Optional[Tuple[float, np.ndarray]] = None
    for track in others:
        q = track[OBSERVED - 1] - p
        if not np.isfinite(track[OBSERVED - 2 :]).all():
            continue  # not observed at the last two steps, or without a complete future
        lon, lat = float(q @ h), float(q[0] * h[1] - q[1] * h[0])
        if 0.0 < lon <= 50.0 and abs(lat) <= 2.5 and (best is None or lon < best[0]):
            best = (lon, track)
    if best is None:
        return None
    track = best[1]
    velocity = track[OBSERVED - 1] - track[OBSERVED - 2]
    predicted = track[OBSERVED - 1] + velocity * (STEPS - OBSERVED)
    return float(np.hypot(*(track[-1] - predicted)))


def gap(a: np.ndarray, b: np.ndarray) -> str:
    """Paired mean of ``a - b`` with its 95 % interval, centimetres."""
    if not len(a):
        return "-"
    mean, half = paired_interval(a, b)
    return f"{100 * mean:+.1f} ± {100 * half:.1f} cm" if len(a) > 1 else f"{100 * mean:+.1f} cm"


#: The paper's orderings (Table I): (name, a, b), each claiming a - b < 0.
ORDERINGS = (
    ("IV < I", "IV", "I"),
    ("III < I", "III", "I"),
    ("VI < IV", "VI", "IV"),
    ("I < Baseline", "I", "Baseline"),
)


def verdict(mean: float, half: float) -> str:
    """``holds`` if the 95 % interval ``mean +- half`` of a - b lies below zero, ``reversed``
    if it lies above zero, else ``within noise``."""
    if mean + half < 0.0:
        return "holds"
    return "reversed" if mean - half > 0.0 else "within noise"


def orderings(table: Sequence[Dict[str, str]]) -> List[str]:
    """The Markdown rows of the orderings table over ``table``'s scenes."""
    lines = ["| ordering | K | gap | 95 % interval | verdict |", "|---|:-:|--:|---|---|"]
    for name, a, b in ORDERINGS:
        if f"{b} minFDE@6" not in table[0]:
            continue  # no Baseline column
        for k in (6, 1):
            col_a = np.array([float(r[f"{a} minFDE@{k}"]) for r in table])
            col_b = np.array([float(r[f"{b} minFDE@{k}"]) for r in table])
            mean, half = paired_interval(col_a, col_b)
            lo, hi = 100 * (mean - half), 100 * (mean + half)
            lines.append(
                f"| {name} | {k} | {100 * mean:+.1f} cm | [{lo:+.1f}, {hi:+.1f}] cm | "
                f"{verdict(mean, half)} |"
            )
    return lines


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("per_scene", type=Path, help="per_scene.csv of cooptraj.evaluate")
    ap.add_argument("--scenes", type=Path, required=True, help="the evaluated scene CSV folder")
    ap.add_argument("--surprise", type=float, default=2.0, help="metres, in [0, 100] (default 2)")
    args = ap.parse_args(argv)
    if not (math.isfinite(args.surprise) and 0.0 <= args.surprise <= 100.0):
        ap.error(f"--surprise {args.surprise}: must be in [0, 100] metres")
    try:
        return report(args.per_scene, args.scenes, args.surprise)
    except (OSError, KeyError, ValueError) as e:
        what = f"{args.per_scene}: no column {e.args[0]!r}" if isinstance(e, KeyError) else str(e)
        print(f"error: {what}", file=sys.stderr)
        return 1


def report(per_scene: Path, scenes: Path, surprise_m: float) -> int:
    """Prints the group table and the orderings; raises on a bad file."""
    with open(per_scene, newline="") as f:
        table = list(csv.DictReader(f))
    groups: Dict[str, List[Dict[str, str]]] = {"leader, surprising": [], "leader, steady": []}
    groups["no leader"] = []
    for row in table:
        surprise = leader_surprise(*read_tracks(scenes / f"{row['scene']}.csv"))
        if surprise is None:
            groups["no leader"].append(row)
        else:
            key = "leader, surprising" if surprise > surprise_m else "leader, steady"
            groups[key].append(row)

    print(f"{len(table)} scenes; leader surprise threshold {surprise_m} m")
    head = "| group | scenes | K | I | III | IV | VI | III - I | VI - IV |"
    print(head)
    print("|---|--:|:-:|--:|--:|--:|--:|--:|--:|")
    for name, rows in [("all", table), *groups.items()]:
        if not rows:
            print(f"| {name} | 0 | | | | | | | |")
            continue
        for k in (6, 1):
            col = {
                c: np.array([float(r[f"{c} minFDE@{k}"]) for r in rows])
                for c in ("I", "III", "IV", "VI")
            }
            print(
                f"| {name} | {len(rows)} | {k} | {col['I'].mean():.3f} | {col['III'].mean():.3f} | "
                f"{col['IV'].mean():.3f} | {col['VI'].mean():.3f} | {gap(col['III'], col['I'])} | "
                f"{gap(col['VI'], col['IV'])} |"
            )
    if table:
        print()
        print("\n".join(orderings(table)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
