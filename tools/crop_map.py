#!/usr/bin/env python3
"""Writes the part of an Argoverse 1 vector map that some scenes can reach, for test fixtures.

Keeps every lane whose centerline box (grown by 1.9 m) overlaps the box origin +- HALF (default
260 m, more than the 200 m lane query) around the AGENT's step-19 position of any given scene, so
the lane crop of those scenes is the same as with the whole map. Lanes are written unchanged
(same ids, geometry text, tags and references; references to dropped lanes stay, as in a
pruned map), nodes renumbered 0, 1, ... in lane order.

    python3 tools/crop_map.py MAP.xml OUT.xml SCENE.csv [SCENE.csv ...] [--half 260]
"""

import csv
import sys
import xml.etree.ElementTree as ET


def agent_now(path: str):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    stamps = sorted({float(r["TIMESTAMP"]) for r in rows})
    t19 = stamps[19]
    r = next(r for r in rows if r["OBJECT_TYPE"] == "AGENT" and float(r["TIMESTAMP"]) == t19)
    return float(r["X"]), float(r["Y"])


def main() -> None:
    args = sys.argv[1:]
    half = 260.0
    if "--half" in args:
        i = args.index("--half")
        half = float(args[i + 1])
        del args[i : i + 2]
    src, out, scenes = args[0], args[1], args[2:]
    centres = [agent_now(s) for s in scenes]
    root = ET.parse(src).getroot()
    nodes = {n.get("id"): (n.get("x"), n.get("y")) for n in root.iter("node")}
    kept = []
    for way in root.iter("way"):
        pts = [nodes[nd.get("ref")] for nd in way.iter("nd")]
        xs = [float(p[0]) for p in pts]
        ys = [float(p[1]) for p in pts]
        if any(
            min(xs) - 1.9 <= cx + half
            and max(xs) + 1.9 >= cx - half
            and min(ys) - 1.9 <= cy + half
            and max(ys) + 1.9 >= cy - half
            for cx, cy in centres
        ):
            kept.append((way, pts))
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', "<ArgoverseVectorMap>"]
    n = 0
    for _, pts in kept:
        for x, y in pts:
            lines.append(f'  <node id="{n}" x="{x}" y="{y}" />')
            n += 1
    n = 0
    for way, pts in kept:
        lines.append(f'  <way lane_id="{way.get("lane_id")}">')
        for child in way:
            if child.tag == "nd":
                lines.append(f'    <nd ref="{n}" />')
                n += 1
            else:
                lines.append(f'    <tag k="{child.get("k")}" v="{child.get("v")}" />')
        lines.append("  </way>")
    lines.append("</ArgoverseVectorMap>")
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"{out}: {len(kept)} lanes", file=sys.stderr)


if __name__ == "__main__":
    main()
