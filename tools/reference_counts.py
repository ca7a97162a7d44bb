#!/usr/bin/env python3
"""Independent reference for the scene readers: kept actors, lanes and lane nodes per scene.

Written from SPEC section 1 with the Python standard library only (csv, xml.etree, struct), sharing
no code with the Rust readers. Its output, tests/fixtures/real_scene_counts.tsv, is what the Rust
test `tests/real_scenes.rs` compares against.

    python3 tools/reference_counts.py ../shared/data/argoverse1/forecasting \
        ../shared/data/argoverse1/map_files > tests/fixtures/real_scene_counts.tsv
"""

import csv
import math
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET


def f32(x: float) -> float:
    """Round a float to the nearest float32, as numpy's astype(np.float32)."""
    return struct.unpack("f", struct.pack("f", x))[0]


def load_map(path: str):
    root = ET.parse(path).getroot()
    nodes = {n.get("id"): (float(n.get("x")), float(n.get("y"))) for n in root.iter("node")}
    lanes = []
    for way in root.iter("way"):
        lanes.append([nodes[nd.get("ref")] for nd in way.iter("nd")])
    return lanes


def read_scene(path: str):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    stamps = sorted({float(r["TIMESTAMP"]) for r in rows})
    step = {t: i for i, t in enumerate(stamps)}
    tracks = {}
    for r in rows:
        key = (r["TRACK_ID"], r["OBJECT_TYPE"])
        tracks.setdefault(key, {})[step[float(r["TIMESTAMP"])]] = (float(r["X"]), float(r["Y"]))
    return rows[0]["CITY_NAME"], tracks


def main() -> None:
    scene_dir, map_dir = sys.argv[1], sys.argv[2]
    maps = {}
    for name in os.listdir(map_dir):
        m = re.fullmatch(r"pruned_argoverse_(.+)_(\d+)_vector_map\.xml", name)
        if m:
            maps[m.group(1)] = load_map(os.path.join(map_dir, name))
    print("scene\ttracks\tactors\tlanes\tlane_nodes")
    for name in sorted(os.listdir(scene_dir), key=lambda n: (len(n), n)):
        if not name.endswith(".csv"):
            continue
        city, tracks = read_scene(os.path.join(scene_dir, name))
        agent = next(v for (tid, kind), v in tracks.items() if kind == "AGENT")
        o = (f32(agent[19][0]), f32(agent[19][1]))
        theta = 0.0
        for s in range(18, -1, -1):
            if s not in agent:
                break
            dx, dy = agent[s][0] - o[0], agent[s][1] - o[1]
            if math.hypot(dx, dy) >= 0.01:
                theta = math.pi - math.atan2(dy, dx)
                break
        c, s_ = f32(math.cos(theta)), f32(math.sin(theta))
        rot = ((c, f32(-math.sin(theta))), (s_, c))

        def local(p):
            dx, dy = p[0] - o[0], p[1] - o[1]
            return (rot[0][0] * dx + rot[0][1] * dy, rot[1][0] * dx + rot[1][1] * dy)

        actors = 0
        for steps in tracks.values():
            if 19 in steps:
                x, y = (f32(v) for v in local(steps[19]))
                actors += -100 <= x <= 100 and -100 <= y <= 100
        qx0, qx1 = f32(o[0] - 200), f32(o[0] + 200)
        qy0, qy1 = f32(o[1] - 200), f32(o[1] + 200)
        lanes = nodes = 0
        for line in maps[city]:
            xs, ys = [p[0] for p in line], [p[1] for p in line]
            if (
                min(xs) - 1.9 > qx1
                or max(xs) + 1.9 < qx0
                or min(ys) - 1.9 > qy1
                or max(ys) + 1.9 < qy0
            ):
                continue
            loc = [local(p) for p in line]
            lx, ly = [p[0] for p in loc], [p[1] for p in loc]
            if max(lx) < -100 or min(lx) > 100 or max(ly) < -100 or min(ly) > 100:
                continue
            lanes += 1
            nodes += len(line) - 1
        print(f"{name[:-4]}\t{len(tracks)}\t{actors}\t{lanes}\t{nodes}")


if __name__ == "__main__":
    main()
