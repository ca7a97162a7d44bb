#!/usr/bin/env python3
"""Median and p95 over scenes of the per-scene criterion benches.

Reads ``target/criterion/<group>/<scene>/new/estimates.json`` (written by
``cargo bench --bench graph_build``) and prints, per group matching ``*_per_scene``, the median
and p95 (linear interpolation, as numpy's default) of the per-scene median times.
Standard library only.

    cargo bench --bench graph_build && python3 tools/bench_quantiles.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def quantile(sorted_values: list[float], q: float) -> float:
    pos = q * (len(sorted_values) - 1)
    lo, hi = int(pos), min(int(pos) + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (pos - lo) * (sorted_values[hi] - sorted_values[lo])


def main() -> int:
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("target/criterion")
    groups = sorted(p for p in root.glob("*_per_scene") if p.is_dir())
    if not groups:
        print(f"no *_per_scene group under {root}; run `cargo bench --bench graph_build` first")
        return 1
    for group in groups:
        times_ms = []
        for est in sorted(group.glob("*/new/estimates.json")):
            times_ms.append(json.loads(est.read_text())["median"]["point_estimate"] / 1e6)
        times_ms.sort()
        print(
            f"{group.name}: scenes={len(times_ms)} median_ms={quantile(times_ms, 0.5):.3f} "
            f"p95_ms={quantile(times_ms, 0.95):.3f} "
            f"min_ms={times_ms[0]:.3f} max_ms={times_ms[-1]:.3f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
