"""Tracking artefacts of the real Argoverse 1 forecasting scenes, measured from their CSVs alone.

What a synthetic traffic generator has to reproduce to look like real Argoverse tracks: timestamp
jitter, stale repeats (a position repeated exactly at the next step), position noise, OTHERS
that appear late, leave early or drop out, the range around the AV within which actors are seen,
and how many actors stand still. These are rates of tracking artefacts only, not scores of any
model; the AGENT's speed at step 19 is reported for documentation only and is not used to set the
generator.

Definitions (all at the 50 steps of a scene; step k is the k-th smallest unique TIMESTAMP):

- transition k: steps k-1 -> k, where the track is observed at both;
- stale repeat: a transition whose position is exactly (x and y) the previous step's; near
  repeat: a transition displacement under 1 cm (exact repeats included);
- moving track: |last - first observed position| / (time between them) > 1 m/s, over at least
  0.5 s; stationary track: |last - first| < 1 m (at least two observations);
- noise: per track, from 7-step sliding windows of observed, non-stale steps (a stale step, the
  repeated copy, is left out), the residual of a quadratic (and a cubic) fit per coordinate; and
  sd(second difference) / sqrt(6), both per coordinate, in metres.

    python tools/track_artefacts.py --out docs/real-track-artefacts.json \
        --markdown docs/real-track-artefacts.md

python3 and numpy only. Both outputs are written atomically (a temp file in the same folder, then
os.replace).
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import math
import os
import sys
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any, Dict, Iterable, List, NamedTuple, Optional, Sequence, Tuple

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = "../shared/data/argoverse1/forecasting"  # relative to the repository root
COLUMNS = ("TIMESTAMP", "TRACK_ID", "OBJECT_TYPE", "X", "Y", "CITY_NAME")
TYPES = ("AGENT", "AV", "OTHERS")
STEPS = 50
NOW = 19  # the last observed step
PERIOD = 0.1  # s, nominal
MOVING_SPEED = 1.0  # m/s
MIN_SPAN_MOVING = 0.5  # s between first and last observation to call a track moving
STATIONARY = 1.0  # m
LONG_LIVED = 40  # steps
SHORT = 5  # steps
NEAR = 0.01  # m
WINDOW = 7  # steps
MIN_WINDOWS = 3  # per track for a fit-based noise estimate
MIN_D2 = 5  # second differences per track for a d2-based estimate
MIN_STATIONARY_OBS = 10  # valid observations for a stationary track's sd
QUANTILES = (1, 5, 10, 25, 50, 75, 90, 95, 99)
NOMINAL_MAX_MEAN_DT = 0.101  # s: scenes with a larger mean step run slower than 10 Hz
GRID_STEPS = (1, 2, 5, 10, 20, 30, 40, 49)
ATTRIBUTION = (
    "Contains Argoverse 1 data, © 2018-2019 Argo AI, LLC, licensed under CC BY-NC-SA 4.0 "
    "(https://creativecommons.org/licenses/by-nc-sa/4.0/)."
)
COMMAND = (
    "python tools/track_artefacts.py --out docs/real-track-artefacts.json "
    "--markdown docs/real-track-artefacts.md"
)


# ---------------------------------------------------------------------------------------------
# Reading


class Track(NamedTuple):
    track_id: str
    kind: str  # AGENT, AV or OTHERS
    pos: np.ndarray  # [STEPS, 2], NaN where not observed

    @property
    def observed(self) -> np.ndarray:
        return np.isfinite(self.pos[:, 0])


class Scene(NamedTuple):
    name: str
    city: str
    stamps: np.ndarray  # [STEPS], seconds, increasing
    tracks: List[Track]

    def of_kind(self, kind: str) -> List[Track]:
        return [t for t in self.tracks if t.kind == kind]

    @property
    def av(self) -> Track:
        return self.of_kind("AV")[0]


def _number(path: Path, line: int, column: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{path}:{line}: {column} is not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{path}:{line}: {column} is not finite: {text!r}")
    return value


def read_scene(path: Path) -> Scene:
    """One Argoverse 1 forecasting CSV; ValueError naming the file (and line) if malformed."""
    path = Path(path)
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file, expected the header {','.join(COLUMNS)}")
        missing = [c for c in COLUMNS if c not in header]
        if missing:
            raise ValueError(f"{path}: missing column(s) {', '.join(missing)}; header {header}")
        col = {c: header.index(c) for c in COLUMNS}
        rows: Dict[str, List[Tuple[float, float, float]]] = {}
        kinds: Dict[str, str] = {}
        cities: set = set()
        seen: set = set()
        for line, row in enumerate(reader, start=2):
            if not row:
                continue
            if len(row) != len(header):
                raise ValueError(f"{path}:{line}: {len(row)} fields, expected {len(header)}")
            t = _number(path, line, "TIMESTAMP", row[col["TIMESTAMP"]])
            x = _number(path, line, "X", row[col["X"]])
            y = _number(path, line, "Y", row[col["Y"]])
            tid, kind = row[col["TRACK_ID"]], row[col["OBJECT_TYPE"]]
            if kind not in TYPES:
                raise ValueError(f"{path}:{line}: OBJECT_TYPE {kind!r} is not one of {TYPES}")
            if kinds.setdefault(tid, kind) != kind:
                raise ValueError(f"{path}:{line}: track {tid} is both {kinds[tid]} and {kind}")
            if (tid, t) in seen:
                raise ValueError(f"{path}:{line}: track {tid} twice at TIMESTAMP {t!r}")
            seen.add((tid, t))
            cities.add(row[col["CITY_NAME"]])
            rows.setdefault(tid, []).append((t, x, y))
    stamps = np.array(sorted({t for track in rows.values() for t, _, _ in track}))
    if stamps.size != STEPS:
        raise ValueError(f"{path}: {stamps.size} unique timestamps, expected {STEPS}")
    if len(cities) != 1:
        raise ValueError(f"{path}: CITY_NAME {sorted(cities)}, expected exactly one")
    for kind in ("AGENT", "AV"):
        n = sum(1 for k in kinds.values() if k == kind)
        if n != 1:
            raise ValueError(f"{path}: {n} {kind} tracks, expected exactly one")
    step_of = {float(t): i for i, t in enumerate(stamps)}
    tracks = []
    for tid, obs in rows.items():
        pos = np.full((STEPS, 2), np.nan)
        for t, x, y in obs:
            pos[step_of[t]] = (x, y)
        tracks.append(Track(tid, kinds[tid], pos))
    return Scene(path.stem, cities.pop(), stamps, tracks)


def load_scenes(folder: Path) -> List[Scene]:
    """Every *.csv of the folder, in file-name order (numeric names numerically)."""
    files = sorted(Path(folder).glob("*.csv"), key=lambda p: (len(p.stem), p.stem))
    if not files:
        raise ValueError(f"{folder}: no *.csv scene files")
    return [read_scene(p) for p in files]


def data_digest(folder: Path) -> str:
    """sha256 over the scene files' names and bytes, in load order: which data was measured."""
    h = hashlib.sha256()
    for p in sorted(Path(folder).glob("*.csv"), key=lambda p: (len(p.stem), p.stem)):
        h.update(p.name.encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


# ---------------------------------------------------------------------------------------------
# Per-track primitives


def repeat_flags(pos: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """(observed, stale) per transition k = 1..STEPS-1 (index k-1): the track is observed at
    steps k-1 and k, and its position at k is exactly its position at k-1."""
    obs = np.isfinite(pos[:, 0])
    both = obs[1:] & obs[:-1]
    same = np.zeros(both.shape, dtype=bool)
    same[both] = (pos[1:, 0][both] == pos[:-1, 0][both]) & (pos[1:, 1][both] == pos[:-1, 1][both])
    return both, same


def run_lengths(flags: np.ndarray) -> List[int]:
    """Lengths of the runs of consecutive True values."""
    runs, n = [], 0
    for f in flags:
        if f:
            n += 1
        elif n:
            runs.append(n)
            n = 0
    if n:
        runs.append(n)
    return runs


def gap_lengths(observed: np.ndarray) -> List[int]:
    """Lengths of the runs of missing steps between a track's first and last observation."""
    idx = np.flatnonzero(observed)
    if idx.size < 2:
        return []
    return run_lengths(~observed[idx[0] : idx[-1] + 1])


def valid_steps(pos: np.ndarray) -> np.ndarray:
    """Observed steps that are not stale copies of the previous step."""
    valid = np.isfinite(pos[:, 0])
    _, stale = repeat_flags(pos)
    valid[1:] &= ~stale
    return valid


def displacement(pos: np.ndarray) -> Optional[float]:
    """|last - first observed position|, metres; None under two observations."""
    idx = np.flatnonzero(np.isfinite(pos[:, 0]))
    if idx.size < 2:
        return None
    return float(np.hypot(*(pos[idx[-1]] - pos[idx[0]])))


def chord_speed(pos: np.ndarray, stamps: np.ndarray) -> Optional[float]:
    """|last - first| / (t_last - t_first), m/s; None if that span is under MIN_SPAN_MOVING."""
    idx = np.flatnonzero(np.isfinite(pos[:, 0]))
    if idx.size < 2 or stamps[idx[-1]] - stamps[idx[0]] < MIN_SPAN_MOVING - 1e-9:
        return None
    return float(np.hypot(*(pos[idx[-1]] - pos[idx[0]])) / (stamps[idx[-1]] - stamps[idx[0]]))


def is_moving(track: Track, stamps: np.ndarray) -> bool:
    v = chord_speed(track.pos, stamps)
    return v is not None and v > MOVING_SPEED


def fit_noise(
    pos: np.ndarray, times: np.ndarray, degree: int
) -> Optional[Tuple[float, float, float, int]]:
    """Per-coordinate noise sd of a track from polynomial fits of ``degree`` over every window of
    WINDOW consecutive valid steps: sqrt(mean over windows of RSS / (2 (WINDOW - degree - 1)));
    with the along-track and cross-track sd (residuals projected on the fit's heading at the
    window's centre) and the number of windows. None under MIN_WINDOWS windows."""
    valid = valid_steps(pos)
    starts = [s for s in range(STEPS - WINDOW + 1) if valid[s : s + WINDOW].all()]
    if len(starts) < MIN_WINDOWS:
        return None
    idx = np.array(starts)[:, None] + np.arange(WINDOW)[None, :]  # [W, 7]
    t = times[idx] - times[idx[:, WINDOW // 2]][:, None]
    design = np.stack([t**p for p in range(degree + 1)], axis=2)  # [W, 7, d+1]
    y = pos[idx]  # [W, 7, 2]
    coef = np.linalg.pinv(design) @ y  # [W, d+1, 2]
    res = y - design @ coef
    dof = WINDOW - degree - 1
    var = float(np.mean(np.sum(res**2, axis=(1, 2)) / (2 * dof)))
    heading = coef[:, 1, :]  # the velocity at the centre
    norm = np.hypot(heading[:, 0], heading[:, 1])
    keep = norm > 0
    if not keep.any():
        return math.sqrt(var), math.nan, math.nan, len(starts)
    u = heading[keep] / norm[keep][:, None]
    along = np.einsum("wkc,wc->wk", res[keep], u)
    cross = np.einsum("wkc,wc->wk", res[keep], np.stack([-u[:, 1], u[:, 0]], axis=1))
    va = float(np.mean(np.sum(along**2, axis=1) / dof))
    vc = float(np.mean(np.sum(cross**2, axis=1) / dof))
    return math.sqrt(var), math.sqrt(va), math.sqrt(vc), len(starts)


def d2_noise(pos: np.ndarray) -> Optional[float]:
    """sd of the second differences p[k+1] - 2 p[k] + p[k-1] over consecutive valid steps, per
    coordinate (mean of the two variances), / sqrt(6): white noise's sd. None under MIN_D2."""
    valid = valid_steps(pos)
    ok = valid[:-2] & valid[1:-1] & valid[2:]
    if ok.sum() < MIN_D2:
        return None
    d2 = (pos[2:] - 2 * pos[1:-1] + pos[:-2])[ok]
    return math.sqrt(float(np.mean(np.var(d2, axis=0, ddof=1))) / 6)


def stationary_sd(pos: np.ndarray) -> Optional[float]:
    """Per-coordinate sd around the track's mean position over its valid steps (ddof 1)."""
    valid = valid_steps(pos)
    if valid.sum() < MIN_STATIONARY_OBS:
        return None
    return math.sqrt(float(np.mean(np.var(pos[valid], axis=0, ddof=1))))


# ---------------------------------------------------------------------------------------------
# Summaries


def summary(values: Iterable[float], quantiles: Sequence[int] = QUANTILES) -> Dict[str, Any]:
    """n, mean, sd (ddof 1), min, the quantiles (qNN) and max; only n when empty."""
    a = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    out: Dict[str, Any] = {"n": int(a.size)}
    if a.size == 0:
        return out
    out["mean"] = float(a.mean())
    out["sd"] = float(a.std(ddof=1)) if a.size > 1 else 0.0
    out["min"] = float(a.min())
    for q in quantiles:
        out[f"q{q:02d}"] = float(np.percentile(a, q))
    out["max"] = float(a.max())
    return out


def histogram(values: Iterable[int]) -> Dict[str, int]:
    """Count per value, keys in increasing order (strings, for JSON)."""
    return {str(k): v for k, v in sorted(Counter(int(v) for v in values).items())}


def binned(
    values: Iterable[float], edges: Sequence[float], integer: bool = False, top: bool = True
) -> Dict[str, int]:
    """Counts in [e0, e1), [e1, e2), ... and, with ``top``, >= the last edge; ``integer``: the
    labels name the integers each bin holds (``"1-9"``, ``"0"``)."""
    a = np.asarray(list(values), dtype=float)
    out: Dict[str, int] = {}
    for lo, hi in zip(edges[:-1], edges[1:]):
        if integer:
            label = f"{lo:g}" if hi - lo == 1 else f"{lo:g}-{hi - 1:g}"
        else:
            label = f"{lo:g}-{hi:g}"
        out[label] = int(((a >= lo) & (a < hi)).sum())
    if top:
        out[f">={edges[-1]:g}"] = int((a >= edges[-1]).sum())
    return out


def rate(k: int, n: int) -> Dict[str, Any]:
    return {"count": int(k), "of": int(n), "rate": (k / n) if n else None}


# ---------------------------------------------------------------------------------------------
# The measurements


def scene_rate(stamps: np.ndarray) -> str:
    """``"10 Hz"`` where the scene's mean step is under NOMINAL_MAX_MEAN_DT, else ``"slower"``."""
    return "10 Hz" if float(np.mean(np.diff(stamps))) < NOMINAL_MAX_MEAN_DT else "slower"


def lag1_autocorrelation(dts: Sequence[np.ndarray]) -> Optional[float]:
    """Lag-1 autocorrelation of the step lengths, pooled over scenes, each scene's dt centred on
    its own mean: about -0.5 for independent jitter around a fixed grid (dt_k = P + e_k -
    e_(k-1)), 0 for independent step lengths, positive for a step length that wanders."""
    num = den = 0.0
    for d in dts:
        c = d - d.mean()
        num += float(np.sum(c[1:] * c[:-1]))
        den += float(np.sum(c**2))
    return num / den if den > 0 else None


def _dt_group(scenes: Sequence[Scene]) -> Dict[str, Any]:
    out: Dict[str, Any] = {"scenes": len(scenes)}
    if not scenes:
        return out
    dts = [np.diff(s.stamps) for s in scenes]
    dt = np.concatenate(dts)
    k = np.arange(STEPS)
    grid = np.stack([s.stamps - s.stamps[0] - PERIOD * k for s in scenes])  # [S, 50]
    own, periods = [], []
    for s in scenes:
        b, a = np.polyfit(k, s.stamps - s.stamps[0], 1)
        periods.append(float(b))
        own.append(s.stamps - s.stamps[0] - (a + b * k))
    own_res = np.stack(own)

    def by_step(dev: np.ndarray) -> Dict[str, Optional[float]]:
        # rms over scenes at step k (not centred: a 0.1 s grid from t_0 is the model)
        return {str(j): float(np.sqrt(np.mean(dev[:, j] ** 2))) for j in GRID_STEPS}

    lag1 = lag1_autocorrelation(dts)
    if lag1 is None:
        verdict = "no jitter"
    elif lag1 < -0.3:
        verdict = "independent per step: jitter around a fixed grid, not cumulative"
    elif lag1 > 0.2:
        verdict = "cumulative: the step length wanders slowly (positively correlated steps)"
    else:
        verdict = "between a fixed grid and independent step lengths"
    out.update(
        {
            "dt": summary(dt),
            "dt_minus_0.1": {
                "n": int(dt.size),
                "mean": float(np.mean(dt - PERIOD)),
                "sd": float(np.std(dt - PERIOD, ddof=1)) if dt.size > 1 else 0.0,
                "rms": float(np.sqrt(np.mean((dt - PERIOD) ** 2))),
            },
            "per_scene_mean_dt": summary([float(d.mean()) for d in dts]),
            "per_scene_sd_dt": summary([float(d.std(ddof=1)) for d in dts]),
            "dt_lag1_autocorrelation": lag1,
            "rms_of_t_k_minus_t0_minus_0.1k_by_step": by_step(grid),
            "rms_about_own_line_by_step": by_step(own_res),
            "per_scene_period_fitted": summary(periods),
            "verdict": verdict,
        }
    )
    return out


def timestamps(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """Step lengths dt, their deviation from 0.1 s and whether the jitter is per step (around a
    fixed grid) or cumulative; over all scenes, and split into the scenes at 10 Hz (mean dt under
    NOMINAL_MAX_MEAN_DT) and the slower ones, whose step length wanders within the scene."""
    groups = {"10 Hz": [s for s in scenes if scene_rate(s.stamps) == "10 Hz"]}
    groups["slower"] = [s for s in scenes if scene_rate(s.stamps) == "slower"]
    return {
        "scene_split_mean_dt_under": NOMINAL_MAX_MEAN_DT,
        "all": _dt_group(scenes),
        "10 Hz": _dt_group(groups["10 Hz"]),
        "slower": _dt_group(groups["slower"]),
        "slower_scenes_mean_dt": {
            s.name: float(np.mean(np.diff(s.stamps)))
            for s in sorted(groups["slower"], key=lambda s: float(np.mean(np.diff(s.stamps))))
        },
        "note": "rms over scenes of t_k - (t_0 + 0.1 k): constant in k for per-step jitter "
        "(sqrt(2) x its sd, as t_0 jitters too), growing with k if it accumulates; about each "
        "scene's own fitted line: the part not explained by a constant period",
    }


def stale_repeats(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """Exact and near repeats per transition, per type, all tracks and moving tracks."""
    out: Dict[str, Any] = {}
    acc: Dict[Tuple[str, str], Dict[str, Any]] = {}
    for kind in TYPES:
        for group in ("all", "moving"):
            acc[kind, group] = dict(
                transitions=0, repeats=0, near=0, tracks=0, with_repeat=0, runs=[], steps=[]
            )
    catch_up: List[float] = []
    dt_repeat: List[float] = []
    dt_all: List[float] = []
    # Co-occurrence in a scene: a moving non-AV track's transition repeats, given that another
    # moving non-AV track of the scene repeats at the same transition (or that none does).
    co = {"other_repeats": [0, 0], "no_other_repeats": [0, 0]}
    by_rate = {"10 Hz": [0, 0], "slower": [0, 0]}  # moving AGENT and OTHERS: repeats, transitions
    for s in scenes:
        dts = np.diff(s.stamps)
        group_rate = by_rate[scene_rate(s.stamps)]
        per_scene: List[Tuple[np.ndarray, np.ndarray]] = []
        for tr in s.tracks:
            both, same = repeat_flags(tr.pos)
            if not both.any():
                continue
            step = np.hypot(*(tr.pos[1:] - tr.pos[:-1]).T)
            near = both & (np.nan_to_num(step, nan=np.inf) < NEAR)
            moving = is_moving(tr, s.stamps)
            for group in ("all", "moving") if moving else ("all",):
                a = acc[tr.kind, group]
                a["transitions"] += int(both.sum())
                a["repeats"] += int(same.sum())
                a["near"] += int(near.sum())
                a["tracks"] += 1
                a["with_repeat"] += int(same.any())
                a["runs"] += run_lengths(same)
                a["steps"] += [int(j) + 1 for j in np.flatnonzero(same)]
            if moving and tr.kind != "AV":
                per_scene.append((both, same))
                group_rate[0] += int(same.sum())
                group_rate[1] += int(both.sum())
                dt_all += list(dts[both])
                dt_repeat += list(dts[same])
                moves = step[both & ~same]
                typical = float(np.median(moves)) if moves.size else 0.0
                for j in np.flatnonzero(same):
                    # transition j+1 (steps j -> j+1) repeats; the next one is j+2 (index j+1)
                    if j + 1 < same.size and both[j + 1] and not same[j + 1] and typical > 0:
                        catch_up.append(float(step[j + 1]) / typical)
        for i, (both, same) in enumerate(per_scene):
            others = np.zeros(both.shape, dtype=bool)
            for j, (_, same2) in enumerate(per_scene):
                if j != i:
                    others |= same2
            for key, mask in (
                ("other_repeats", both & others),
                ("no_other_repeats", both & ~others),
            ):
                co[key][0] += int(same[mask].sum())
                co[key][1] += int(mask.sum())
    for (kind, group), a in acc.items():
        out.setdefault(kind, {})[group] = {
            "tracks": a["tracks"],
            "transitions": a["transitions"],
            "repeats": rate(a["repeats"], a["transitions"]),
            "near_repeats_under_1cm": rate(a["near"], a["transitions"]),
            "tracks_with_a_repeat": rate(a["with_repeat"], a["tracks"]),
            "run_lengths": histogram(a["runs"]),
            "repeat_steps_1_19_vs_20_49": [
                sum(1 for j in a["steps"] if j <= NOW),
                sum(1 for j in a["steps"] if j > NOW),
            ],
        }
    out["moving_AGENT_and_OTHERS"] = {
        "catch_up_ratio": summary(catch_up, (5, 25, 50, 75, 95)),
        "catch_up_note": "|step after a repeat| / the track's median non-repeat step: about 2 "
        "if the true motion went on under the held position, about 1 if a step was lost",
        "dt_at_repeat_transitions": summary(dt_repeat, (5, 50, 95)),
        "dt_at_all_transitions": summary(dt_all, (5, 50, 95)),
        "repeat_rate_given_another_track_repeats_same_transition": rate(*co["other_repeats"]),
        "repeat_rate_given_no_other_track_repeats": rate(*co["no_other_repeats"]),
        "repeat_rate_by_scene_rate": {k: rate(*v) for k, v in by_rate.items()},
    }
    return out


def position_noise(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """Per-track noise sd: moving tracks (fits and d2), stationary tracks (sd around the mean)."""
    moving: Dict[str, Dict[str, List[float]]] = {
        k: {m: [] for m in ("quad_t", "quad_k", "cubic_t", "along", "cross", "d2")} for k in TYPES
    }
    still: Dict[str, Dict[str, List[float]]] = {k: {"sd_mean": [], "d2": []} for k in TYPES}
    for s in scenes:
        nominal = PERIOD * np.arange(STEPS)
        for tr in s.tracks:
            if is_moving(tr, s.stamps):
                m = moving[tr.kind]
                q = fit_noise(tr.pos, s.stamps, 2)
                if q is not None:
                    m["quad_t"].append(q[0])
                    m["along"].append(q[1])
                    m["cross"].append(q[2])
                    m["quad_k"].append(fit_noise(tr.pos, nominal, 2)[0])  # type: ignore[index]
                    m["cubic_t"].append(fit_noise(tr.pos, s.stamps, 3)[0])  # type: ignore[index]
                d = d2_noise(tr.pos)
                if d is not None:
                    m["d2"].append(d)
            disp = displacement(tr.pos)
            if disp is not None and disp < STATIONARY:
                sd = stationary_sd(tr.pos)
                if sd is not None:
                    still[tr.kind]["sd_mean"].append(sd)
                    d = d2_noise(tr.pos)
                    if d is not None:
                        still[tr.kind]["d2"].append(d)
    qs = (5, 10, 25, 50, 75, 90, 95)
    names = {
        "quad_t": "quadratic_fit_on_timestamps",
        "quad_k": "quadratic_fit_on_nominal_steps",
        "cubic_t": "cubic_fit_on_timestamps",
        "along": "quadratic_fit_along_track",
        "cross": "quadratic_fit_cross_track",
        "d2": "second_difference",
    }
    return {
        "moving": {k: {names[m]: summary(v, qs) for m, v in moving[k].items()} for k in TYPES},
        "stationary": {
            k: {
                "sd_around_track_mean": summary(still[k]["sd_mean"], qs),
                "second_difference": summary(still[k]["d2"], qs),
            }
            for k in TYPES
        },
        "unit": "metres, per coordinate",
    }


def coverage(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """When tracks are observed: complete AGENT/AV, OTHERS late, early, with dropouts."""
    out: Dict[str, Any] = {}
    for kind in ("AGENT", "AV"):
        tracks = [t for s in scenes for t in s.of_kind(kind)]
        out[kind] = {
            "tracks": len(tracks),
            "complete_50_steps": sum(1 for t in tracks if t.observed.all()),
        }
    others = [t for s in scenes for t in s.of_kind("OTHERS")]
    first = [int(np.flatnonzero(t.observed)[0]) for t in others]
    last = [int(np.flatnonzero(t.observed)[-1]) for t in others]
    length = [int(t.observed.sum()) for t in others]
    gaps = [gap_lengths(t.observed) for t in others]
    n = len(others)
    late = [f for f in first if f > 0]
    early = [x for x in last if x < STEPS - 1]
    out["OTHERS"] = {
        "tracks": n,
        "complete_50_steps": sum(1 for x in length if x == STEPS),
        "observed_at_step_19": sum(1 for t in others if t.observed[NOW]),
        "appear_late_first_step_after_0": rate(len(late), n),
        "first_step_of_late_tracks": summary(late, (10, 25, 50, 75, 90)),
        "first_step_bins": binned(first, (0, 1, 10, 20, 30, 40, 50), True, False),
        "leave_early_last_step_before_49": rate(len(early), n),
        "last_step_of_early_tracks": summary(early, (10, 25, 50, 75, 90)),
        "last_step_bins": binned(last, (0, 10, 20, 30, 40, 49, 50), True, False),
        "late_and_early": sum(1 for f, x in zip(first, last) if f > 0 and x < STEPS - 1),
        "with_dropouts": rate(sum(1 for g in gaps if g), n),
        "gaps_per_track_with_dropouts": summary([len(g) for g in gaps if g], (50, 90)),
        "gap_lengths": histogram(x for g in gaps for x in g),
        "track_length_steps": summary(length, (5, 10, 25, 50, 75, 90, 95)),
        "track_length_bins": binned(length, (1, 2, 5, 10, 20, 30, 40, 50, 51), True, False),
        "shorter_than_5_steps": rate(sum(1 for x in length if x < SHORT), n),
    }
    return out


def visibility(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """Distances of OTHERS from the AV at the same step; per-scene track counts."""
    dist: List[float] = []
    appear: List[float] = []
    leave: List[float] = []
    per_scene, at_now, agent_now = [], [], []
    qs = (5, 25, 50, 75, 90, 95, 99)
    for s in scenes:
        av = s.av.pos
        others = s.of_kind("OTHERS")
        per_scene.append(len(others))
        at_now.append(sum(1 for t in others if t.observed[NOW]))
        agent = s.of_kind("AGENT")[0].pos
        if np.isfinite(agent[NOW, 0]) and np.isfinite(av[NOW, 0]):
            agent_now.append(float(np.hypot(*(agent[NOW] - av[NOW]))))
        for t in others:
            d = np.hypot(*(t.pos - av).T)  # NaN where either is unobserved
            dist += list(d[np.isfinite(d)])
            idx = np.flatnonzero(t.observed)
            if idx[0] > 0 and math.isfinite(d[idx[0]]):
                appear.append(float(d[idx[0]]))
            if idx[-1] < STEPS - 1 and math.isfinite(d[idx[-1]]):
                leave.append(float(d[idx[-1]]))
    edges = (0, 10, 25, 50, 75, 100, 150)
    return {
        "OTHERS_distance_from_AV": summary(dist, qs),
        "OTHERS_distance_bins": binned(dist, edges),
        "distance_at_first_observation_of_late_tracks": summary(appear, qs),
        "distance_at_last_observation_of_early_tracks": summary(leave, qs),
        "AGENT_distance_from_AV_at_step_19": summary(agent_now, qs),
        "OTHERS_tracks_per_scene": summary(per_scene, (10, 25, 50, 75, 90)),
        "OTHERS_observed_at_step_19_per_scene": summary(at_now, (10, 25, 50, 75, 90)),
        "unit": "metres",
    }


def stationary(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """OTHERS whose |last - first| < 1 m; and those observed >= LONG_LIVED steps."""
    others = [t for s in scenes for t in s.of_kind("OTHERS")]
    two = [t for t in others if t.observed.sum() >= 2]
    still = [t for t in two if (displacement(t.pos) or 0.0) < STATIONARY]
    long_two = [t for t in two if t.observed.sum() >= LONG_LIVED]
    long_still = [t for t in still if t.observed.sum() >= LONG_LIVED]
    moving = sum(1 for s in scenes for t in s.of_kind("OTHERS") if is_moving(t, s.stamps))
    return {
        "OTHERS_tracks": len(others),
        "single_observation": len(others) - len(two),
        "stationary_under_1m": rate(len(still), len(two)),
        "stationary_and_long_lived_of_all": rate(len(long_still), len(two)),
        "stationary_among_long_lived": rate(len(long_still), len(long_two)),
        "moving_over_1_m_per_s": rate(moving, len(two)),
    }


def agent_speed(scenes: Sequence[Scene]) -> Dict[str, Any]:
    """The AGENT's speed at step 19: over the last step and over the last second."""
    one, sec = [], []
    for s in scenes:
        p, t = s.of_kind("AGENT")[0].pos, s.stamps
        if np.isfinite(p[[NOW - 1, NOW]]).all():
            one.append(float(np.hypot(*(p[NOW] - p[NOW - 1])) / (t[NOW] - t[NOW - 1])))
        if np.isfinite(p[[NOW - 10, NOW]]).all():
            sec.append(float(np.hypot(*(p[NOW] - p[NOW - 10])) / (t[NOW] - t[NOW - 10])))
    qs = (5, 10, 25, 50, 75, 90, 95)
    return {
        "note": "for documentation only; not used to set the generator",
        "over_last_step_m_per_s": summary(one, qs),
        "over_last_second_m_per_s": summary(sec, qs),
    }


def measure(scenes: Sequence[Scene]) -> Dict[str, Any]:
    cities = Counter(s.city for s in scenes)
    return {
        "scenes": len(scenes),
        "cities": dict(sorted(cities.items())),
        "tracks": {k: sum(len(s.of_kind(k)) for s in scenes) for k in TYPES},
        "timestamps": timestamps(scenes),
        "stale_repeats": stale_repeats(scenes),
        "position_noise": position_noise(scenes),
        "coverage": coverage(scenes),
        "visibility": visibility(scenes),
        "stationary": stationary(scenes),
        "agent_speed_at_step_19": agent_speed(scenes),
    }


# ---------------------------------------------------------------------------------------------
# Output


def rounded(obj: Any, digits: int = 6) -> Any:
    """Floats to ``digits`` significant digits, recursively; NaN to None."""
    if isinstance(obj, float):
        return None if not math.isfinite(obj) else float(f"{obj:.{digits}g}")
    if isinstance(obj, dict):
        return {k: rounded(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, digits) for v in obj]
    return obj


def _f(x: Any, spec: str = ".3g") -> str:
    if x is None:
        return "–"
    if isinstance(x, float):
        return format(x, spec)
    return str(x)


def _pct(r: Dict[str, Any]) -> str:
    if r["rate"] is None:
        return f"0 / {r['of']}"
    return f"{r['count']} / {r['of']} ({100 * r['rate']:.2f} %)"


def _table(rows: List[Tuple[str, Dict[str, Any]]], keys: Sequence[str], spec: str = ".3g") -> str:
    head = "| | " + " | ".join(keys) + " |\n|---|" + "---|" * len(keys) + "\n"
    body = "".join(
        f"| {label} | " + " | ".join(_f(s.get(k), spec) for k in keys) + " |\n" for label, s in rows
    )
    return head + body


def _hist(h: Dict[str, int]) -> str:
    return ", ".join(f"{k}: {v}" for k, v in h.items()) or "none"


def _key_numbers(r: Dict[str, Any]) -> str:
    """The summary list at the top of the doc: the rates a generator is set from."""
    ts, rep, noise = r["timestamps"], r["stale_repeats"], r["position_noise"]
    o, vis, st = r["coverage"]["OTHERS"], r["visibility"], r["stationary"]

    def q50(x: Dict[str, Any]) -> str:
        return _f(x.get("q50"))

    def pct(x: Dict[str, Any]) -> str:
        return "–" if x["rate"] is None else f"{100 * x['rate']:.1f} %"

    hz, slow = ts["10 Hz"], ts["slower"]
    lines = ["## Key numbers\n"]
    if hz["scenes"]:
        lines.append(
            f"- timestamps: {hz['scenes']} scenes at 10 Hz, dt mean "
            f"{_f(hz['dt']['mean'], '.5g')} s, sd {_f(hz['dt']['sd'])} s, lag-1 autocorrelation "
            f"{_f(hz['dt_lag1_autocorrelation'], '.2f')} ({hz['verdict'].split(':')[0]})"
            + (
                f"; {slow['scenes']} slower scenes, mean dt {_f(slow['dt']['mean'], '.3g')} s "
                f"(per scene {_f(slow['per_scene_mean_dt'].get('min'), '.3g')} to "
                f"{_f(slow['per_scene_mean_dt'].get('max'), '.3g')} s), lag-1 "
                f"{_f(slow['dt_lag1_autocorrelation'], '.2f')} ({slow['verdict'].split(':')[0]})"
                if slow["scenes"]
                else ""
            )
        )
    a, om, oa = rep["AGENT"]["all"], rep["OTHERS"]["moving"], rep["OTHERS"]["all"]
    lines.append(
        f"- stale repeats per transition: AGENT {pct(a['repeats'])} "
        f"({a['tracks_with_a_repeat']['count']} of {a['tracks']} AGENTs have one; runs "
        f"{_hist(a['run_lengths'])}); OTHERS moving {pct(om['repeats'])}, all "
        f"{pct(oa['repeats'])} (runs {_hist(oa['run_lengths'])}); AV "
        f"{pct(rep['AV']['moving']['repeats'])} when moving"
    )
    nm, ns = noise["moving"], noise["stationary"]
    lines.append(
        "- position noise sd per coordinate, median over tracks (quadratic fit; second "
        f"difference): AGENT moving {q50(nm['AGENT']['quadratic_fit_on_timestamps'])}; "
        f"{q50(nm['AGENT']['second_difference'])} m, OTHERS moving "
        f"{q50(nm['OTHERS']['quadratic_fit_on_timestamps'])}; "
        f"{q50(nm['OTHERS']['second_difference'])} m (along / across the track "
        f"{q50(nm['OTHERS']['quadratic_fit_along_track'])} / "
        f"{q50(nm['OTHERS']['quadratic_fit_cross_track'])} m), OTHERS stationary "
        f"{q50(ns['OTHERS']['sd_around_track_mean'])} m around the mean "
        f"({q50(ns['OTHERS']['second_difference'])} m from second differences), AV moving "
        f"{q50(nm['AV']['quadratic_fit_on_timestamps'])} m"
    )
    lines.append(
        f"- OTHERS coverage: appear late {pct(o['appear_late_first_step_after_0'])} (first step "
        f"median {q50(o['first_step_of_late_tracks'])}), leave early "
        f"{pct(o['leave_early_last_step_before_49'])} (last step median "
        f"{q50(o['last_step_of_early_tracks'])}), dropouts {pct(o['with_dropouts'])} (gaps "
        f"{_hist(o['gap_lengths'])}), observed under {SHORT} steps "
        f"{pct(o['shorter_than_5_steps'])}"
    )
    d = vis["OTHERS_distance_from_AV"]
    lines.append(
        f"- visibility: OTHERS from the AV q50 / q90 / q95 / q99 / max {_f(d.get('q50'))} / "
        f"{_f(d.get('q90'))} / {_f(d.get('q95'))} / {_f(d.get('q99'))} / {_f(d.get('max'))} m; "
        f"first seen at median {q50(vis['distance_at_first_observation_of_late_tracks'])} m, "
        f"last seen at median {q50(vis['distance_at_last_observation_of_early_tracks'])} m"
    )
    lines.append(
        f"- OTHERS per scene: median {q50(vis['OTHERS_tracks_per_scene'])} tracks, "
        f"{q50(vis['OTHERS_observed_at_step_19_per_scene'])} observed at step 19; stationary "
        f"(< {STATIONARY:g} m) {pct(st['stationary_under_1m'])}, stationary and observed >= "
        f"{LONG_LIVED} steps {pct(st['stationary_and_long_lived_of_all'])}\n"
    )
    return "\n".join(lines)


def to_markdown(r: Dict[str, Any], data: str, digest: str) -> str:
    ts, rep, noise = r["timestamps"], r["stale_repeats"], r["position_noise"]
    cov, vis, st, sp = r["coverage"], r["visibility"], r["stationary"], r["agent_speed_at_step_19"]
    o = cov["OTHERS"]
    L: List[str] = []
    L.append("# Tracking artefacts of the real Argoverse 1 scenes\n")
    L.append(
        "What `tools/track_artefacts.py` measures on the real forecasting scenes' CSVs: timestamp "
        "jitter, stale repeats (a position repeated exactly at the next step), position noise, "
        "OTHERS that appear late, leave early or drop out, the range around the AV within which "
        "actors are seen, and how many actors stand still. They are the rates a synthetic "
        "traffic generator on the real city maps has to reproduce.\n"
    )
    L.append(
        "**These are rates of tracking artefacts only, not scores.** No model is run; nothing "
        "here measures prediction quality, and no training choice may be picked by a score on "
        "the real scenes. The AGENT's speed (last section) is for documentation only and is not "
        "used to set the generator.\n"
    )
    L.append(
        f"Regenerate from the repository root (python3 with numpy, e.g. `.venv/bin/python`; "
        f"data `{data}`, the default `--data`):\n"
    )
    L.append(f"    {COMMAND}\n")
    cities = ", ".join(f"{k} {v}" for k, v in r["cities"].items())
    tr = r["tracks"]
    L.append(
        f"Measured on {r['scenes']} scenes ({cities}): {tr['AGENT']} AGENT, {tr['AV']} AV and "
        f"{tr['OTHERS']} OTHERS tracks; data sha256 `{digest[:16]}…` (over the files' names and "
        "bytes). Full numbers: `docs/real-track-artefacts.json`.\n"
    )
    L.append(
        "Definitions: step k is a scene's k-th smallest unique timestamp (0..49, step 19 the "
        "present); a *transition* k is steps k-1 -> k with the track observed at both; a *moving* "
        f"track has |last - first observed position| / time between them > {MOVING_SPEED:g} m/s "
        f"over at least {MIN_SPAN_MOVING:g} s; a *stationary* track has |last - first| < "
        f"{STATIONARY:g} m. Noise sds are per coordinate, in metres.\n"
    )
    L.append(f"{ATTRIBUTION}\n")
    L.append(_key_numbers(r))

    L.append("## 1. Timestamps\n")
    L.append(
        "dt: the step lengths t_k - t_(k-1), pooled over the scenes' 49 steps. The scenes fall in "
        f"two groups: those whose mean dt is under {ts['scene_split_mean_dt_under']:g} s (10 Hz) "
        "and slower ones, whose step length wanders within the scene.\n"
    )
    keys = ("scenes", "n", "mean", "sd", "min", "q01", "q05", "q50", "q95", "q99", "max")
    rows = []
    for group in ("all", "10 Hz", "slower"):
        x = ts[group]
        if x["scenes"]:
            rows.append((f"dt (s), {group} scenes", {"scenes": x["scenes"], **x["dt"]}))
    L.append(_table(rows, keys, ".5g"))
    L.append(
        "\n| scenes | dt - 0.1: mean | sd | rms | per-scene mean dt: median (range) | "
        "per-scene sd of dt: median | lag-1 autocorrelation of dt | verdict |\n"
        "|---|---|---|---|---|---|---|---|"
    )
    for group in ("all", "10 Hz", "slower"):
        x = ts[group]
        if not x["scenes"]:
            continue
        d, pm = x["dt_minus_0.1"], x["per_scene_mean_dt"]
        L.append(
            f"| {group} ({x['scenes']}) | {_f(d['mean'])} | {_f(d['sd'])} | {_f(d['rms'])} | "
            f"{_f(pm.get('q50'), '.4g')} ({_f(pm.get('min'), '.4g')} to "
            f"{_f(pm.get('max'), '.4g')}) | {_f(x['per_scene_sd_dt'].get('q50'))} | "
            f"{_f(x['dt_lag1_autocorrelation'], '.2f')} | {x['verdict']} |"
        )
    L.append(
        "\nThe lag-1 autocorrelation of dt (each scene centred on its own mean) is -0.5 for "
        "independent jitter around a fixed grid, 0 for independent step lengths and positive for "
        "a step length that wanders. Whether the deviation accumulates: the rms over scenes of "
        "t_k - (t_0 + 0.1 k), and about each scene's own fitted line t = a + b k (seconds):\n"
    )
    g = ts["all"]["rms_of_t_k_minus_t0_minus_0.1k_by_step"]
    L.append("| k | " + " | ".join(g) + " |\n|---|" + "---|" * len(g))
    for group in ("10 Hz", "slower"):
        x = ts[group]
        if not x["scenes"]:
            continue
        for key, label in (
            ("rms_of_t_k_minus_t0_minus_0.1k_by_step", "from the 0.1 s grid"),
            ("rms_about_own_line_by_step", "about own line"),
        ):
            L.append(f"| {group}, {label} | " + " | ".join(_f(v) for v in x[key].values()) + " |")
    slow = ts["slower_scenes_mean_dt"]
    L.append(
        "\nSlower scenes (mean dt, s): "
        + (", ".join(f"{k} {v:.3f}" for k, v in slow.items()) or "none")
        + ".\n"
    )

    L.append("## 2. Stale repeats\n")
    L.append(
        "A transition whose position is exactly the previous step's (x and y identical); near "
        "repeats: displacement under 1 cm (exact ones included). Run length: consecutive "
        "repeating transitions (a run of 2: the same position at three steps).\n"
    )
    L.append(
        "| type | tracks | transitions | exact repeats | near repeats < 1 cm | tracks with a "
        "repeat | run lengths | repeats at steps 1-19 / 20-49 |\n|---|---|---|---|---|---|---|---|"
    )
    for kind in TYPES:
        for group in ("all", "moving"):
            x = rep[kind][group]
            L.append(
                f"| {kind} {group} | {x['tracks']} | {x['transitions']} | {_pct(x['repeats'])} | "
                f"{_pct(x['near_repeats_under_1cm'])} | {_pct(x['tracks_with_a_repeat'])} | "
                f"{_hist(x['run_lengths'])} | {x['repeat_steps_1_19_vs_20_49'][0]} / "
                f"{x['repeat_steps_1_19_vs_20_49'][1]} |"
            )
    m = rep["moving_AGENT_and_OTHERS"]
    cu = m["catch_up_ratio"]
    L.append("")
    L.append(
        f"Moving AGENT and OTHERS tracks: the step after a repeat is {_f(cu.get('q50'))} times "
        f"the track's median step (median over {cu['n']} repeats; quartiles "
        f"{_f(cu.get('q25'))} to {_f(cu.get('q75'))}): about 2 if the true motion went on under "
        "a held position, about 1 if a step of motion was lost. dt at repeat transitions: "
        f"median {_f(m['dt_at_repeat_transitions'].get('q50'), '.4g')} s against "
        f"{_f(m['dt_at_all_transitions'].get('q50'), '.4g')} s at all. Repeat rate of a "
        "transition when another moving track of the scene repeats at the same transition: "
        f"{_pct(m['repeat_rate_given_another_track_repeats_same_transition'])}; when none does: "
        f"{_pct(m['repeat_rate_given_no_other_track_repeats'])}. By the scene's rate: "
        + "; ".join(f"{k} scenes {_pct(v)}" for k, v in m["repeat_rate_by_scene_rate"].items())
        + ".\n"
    )

    L.append("## 3. Position noise\n")
    L.append(
        f"Moving tracks: sliding windows of {WINDOW} consecutive observed steps, none a stale "
        f"copy, at least {MIN_WINDOWS} windows per track; residual sd of a per-coordinate "
        "polynomial fit (RSS / (2 (7 - parameters)), averaged over windows), on the timestamps "
        "or on the nominal 0.1 s steps, and split along / across the fit's heading; and "
        f"sd(second difference) / sqrt(6) (white noise), at least {MIN_D2} per track. Per-track "
        "values; the table gives their distribution over tracks (metres).\n"
    )
    keys = ("n", "q10", "q25", "q50", "q75", "q90")
    rows = []
    for kind in TYPES:
        for name, s in noise["moving"][kind].items():
            rows.append((f"{kind} moving: {name.replace('_', ' ')}", s))
    L.append(_table(rows, keys))
    L.append(
        f"\nStationary tracks (|last - first| < {STATIONARY:g} m, at least "
        f"{MIN_STATIONARY_OBS} non-stale observations): the sd around the track's mean position "
        "(a parked car's detection jitter) and the second-difference estimate.\n"
    )
    rows = []
    for kind in TYPES:
        for name, s in noise["stationary"][kind].items():
            rows.append((f"{kind} stationary: {name.replace('_', ' ')}", s))
    L.append(_table(rows, keys))

    L.append("\n## 4. Track coverage\n")
    L.append(
        f"AGENT: {cov['AGENT']['complete_50_steps']} of {cov['AGENT']['tracks']} tracks "
        f"observed at all 50 steps; AV: {cov['AV']['complete_50_steps']} of "
        f"{cov['AV']['tracks']}. OTHERS ({o['tracks']} tracks; {o['complete_50_steps']} complete, "
        f"{o['observed_at_step_19']} observed at step 19):\n"
    )
    fl, ll = o["first_step_of_late_tracks"], o["last_step_of_early_tracks"]
    L.append("| | tracks | distribution |\n|---|---|---|")
    L.append(
        f"| appear late (first step > 0) | {_pct(o['appear_late_first_step_after_0'])} | first "
        f"step of those: median {_f(fl.get('q50'))}, quartiles {_f(fl.get('q25'))}-"
        f"{_f(fl.get('q75'))}; all tracks' first step: {_hist(o['first_step_bins'])} |"
    )
    L.append(
        f"| leave early (last step < 49) | {_pct(o['leave_early_last_step_before_49'])} | last "
        f"step of those: median {_f(ll.get('q50'))}, quartiles {_f(ll.get('q25'))}-"
        f"{_f(ll.get('q75'))}; all tracks' last step: {_hist(o['last_step_bins'])} |"
    )
    L.append(f"| both late and early | {o['late_and_early']} | |")
    L.append(
        f"| dropouts (missing steps between first and last) | {_pct(o['with_dropouts'])} | gap "
        f"lengths (steps: count): {_hist(o['gap_lengths'])} |"
    )
    tl = o["track_length_steps"]
    L.append(
        f"| observed steps per track | {tl['n']} | median {_f(tl.get('q50'))}, quartiles "
        f"{_f(tl.get('q25'))}-{_f(tl.get('q75'))}; bins {_hist(o['track_length_bins'])} |"
    )
    L.append(f"| observed for fewer than {SHORT} steps | {_pct(o['shorter_than_5_steps'])} | |\n")

    L.append("## 5. Visibility around the AV\n")
    L.append("Distance (m) of OTHERS from the AV's position at the same step:\n")
    keys = ("n", "q05", "q25", "q50", "q75", "q90", "q95", "q99", "max")
    L.append(
        _table(
            [
                ("every observed OTHERS position", vis["OTHERS_distance_from_AV"]),
                (
                    "first observation, tracks appearing late",
                    vis["distance_at_first_observation_of_late_tracks"],
                ),
                (
                    "last observation, tracks leaving early",
                    vis["distance_at_last_observation_of_early_tracks"],
                ),
                ("AGENT at step 19", vis["AGENT_distance_from_AV_at_step_19"]),
            ],
            keys,
        )
    )
    L.append(f"\nBins (m: observations): {_hist(vis['OTHERS_distance_bins'])}.\n")
    L.append(
        _table(
            [
                ("OTHERS tracks per scene", vis["OTHERS_tracks_per_scene"]),
                (
                    "OTHERS observed at step 19 per scene",
                    vis["OTHERS_observed_at_step_19_per_scene"],
                ),
            ],
            ("n", "mean", "min", "q10", "q25", "q50", "q75", "q90", "max"),
        )
    )

    L.append("\n## 6. Stationary actors\n")
    L.append(
        f"Of {st['OTHERS_tracks']} OTHERS tracks, {st['single_observation']} are observed once; "
        "of the rest:\n"
    )
    L.append(f"- stationary (|last - first| < {STATIONARY:g} m): {_pct(st['stationary_under_1m'])}")
    L.append(
        f"- stationary and observed >= {LONG_LIVED} steps: "
        f"{_pct(st['stationary_and_long_lived_of_all'])}; among the tracks observed >= "
        f"{LONG_LIVED} steps: {_pct(st['stationary_among_long_lived'])}"
    )
    L.append(f"- moving (> {MOVING_SPEED:g} m/s, as above): {_pct(st['moving_over_1_m_per_s'])}\n")

    L.append("## 7. AGENT speed at step 19 (documentation only)\n")
    L.append("Not used to set the generator.\n")
    L.append(
        _table(
            [
                ("over the last step (m/s)", sp["over_last_step_m_per_s"]),
                ("over the last second (m/s)", sp["over_last_second_m_per_s"]),
            ],
            ("n", "min", "q05", "q25", "q50", "q75", "q95", "max"),
        )
    )
    text = "\n".join(L).rstrip() + "\n"
    while "\n\n\n" in text:
        text = text.replace("\n\n\n", "\n\n")
    return text


def write_atomic(path: Path, text: str) -> None:
    """Write to a temp file in the same folder, then os.replace it onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 -> what open() would have given
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def main(argv: Optional[Sequence[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--data",
        default=DEFAULT_DATA,
        help=f"folder of the scene CSVs; relative paths from the repository root "
        f"(default {DEFAULT_DATA})",
    )
    p.add_argument("--out", type=Path, help="write the measurements as JSON here")
    p.add_argument("--markdown", type=Path, help="write the readable doc here")
    args = p.parse_args(argv)
    folder = Path(args.data)
    if not folder.is_absolute():
        folder = REPO / folder
    if not folder.is_dir():
        p.error(f"--data {args.data}: no such folder ({folder})")
    try:
        scenes = load_scenes(folder)
    except ValueError as e:
        raise SystemExit(f"track_artefacts: {e}") from None
    digest = data_digest(folder)
    report = rounded(measure(scenes))
    doc = {
        "format": "cooptraj-track-artefacts",
        "version": 1,
        "note": "rates of tracking artefacts of the real scenes' tracks; not scores",
        "attribution": ATTRIBUTION,
        "command": COMMAND,
        # the folder's name alone: a committed record names no path outside the repository
        "data_folder": folder.name,
        "data_is_the_default": args.data == DEFAULT_DATA,
        "data_sha256": digest,
        "scene_files": [f"{s.name}.csv" for s in scenes],
        **report,
    }
    text = json.dumps(doc, indent=1, ensure_ascii=False) + "\n"
    if args.out:
        write_atomic(args.out, text)
    if args.markdown:
        write_atomic(args.markdown, to_markdown(report, args.data, digest))
    if not args.out and not args.markdown:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
