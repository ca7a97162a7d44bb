#!/usr/bin/env python3
"""Independent lane-graph reference: LaneGCN's own preprocessing run on real Argoverse 1 scenes.

This driver contains no lane-graph logic of its own. It imports and executes, from checkouts given
on the command line, uber-research/LaneGCN's real code

* ``data.ArgoDataset.__getitem__`` (i.e. ``read_argo_data``, ``get_obj_feats``, ``get_lane_graph``
  with ``dilated_nbrs(num_scales=6)``), with the config of ``lanegcn.py`` plus the overrides that
  ``preprocess_data.main()`` applies (``preprocess=False``, ``cross_dist=6``,
  ``cross_angle=0.5*pi``),
* the data flow of ``preprocess_data.val()``/``modify()``: ``collate_fn`` -> ``to_numpy`` ->
  ``to_int16`` (what LaneGCN pickles) -> ``PreprocessDataset`` -> ``from_numpy`` -> ``to_long`` ->
  ``preprocess(graph, config['cross_dist'])``. Note that ``modify()`` passes only ``cross_dist``,
  so ``cross_angle`` is ``None`` and the angle mask inside ``preprocess`` is never applied
  (``config['cross_angle']`` is set but unused); the driver asserts that the checkout still says so,

and argoverse-api's real ``ArgoverseForecastingLoader``, ``load_lane_segments_from_xml`` and
``ArgoverseMap`` methods. It then hashes what LaneGCN produced and writes one TSV row per scene.

How LaneGCN's code is imported and run, and the deviations from running it verbatim (all
outside the lane-graph computation), are in ``tools/lanegcn_upstream.py``.

Output format (``tests/fixtures/lanegcn_lane_graphs.tsv``): a ``#`` line naming the commits and
command, a header line, then one row per scene (numeric order of the file stem). Hashes are FNV-1a
64 (offset 0xcbf29ce484222325, prime 0x100000001b3) as 16 lowercase hex digits: ``lane_ids`` over
the cropped lane ids in LaneGCN's order as u64 LE; ``ctrs feats turn control intersect`` over
LaneGCN's float32 arrays (LE, row-major); each edge column is ``<count>:<hash>`` over the SET of
LaneGCN's (u, v) pairs (u receives from v), sorted ascending by (u, v), duplicates removed, each
pair written as u64 LE u then u64 LE v. ``pre0``/``suc0`` are ``graph['pre'][0]``/
``graph['suc'][0]``, ``pre1..5``/``suc1..5`` the dilations 2, 4, 8, 16, 32, ``left``/``right``
come from ``preprocess()``.

Upstream code, at the commits of the checked-in fixtures (each fixture's first line repeats them):

* uber-research/LaneGCN at ``82e1bcc4206c4752833cae250dd61ad67db9dffb``
  ("fix argoid/idx mismatch issue by sorted files"),
* argoverse/argoverse-api at ``f886ac54fba9f06f8a7d109eb663c7f501b3aa8e`` ("Update README.md").

Reproduce, from the repository root (the checkouts and the venv may be anywhere)::

    export LANEGCN_DIR=$HOME/src/LaneGCN ARGOVERSE_API_DIR=$HOME/src/argoverse-api
    git clone https://github.com/uber-research/LaneGCN "$LANEGCN_DIR"
    git -C "$LANEGCN_DIR" checkout 82e1bcc4206c4752833cae250dd61ad67db9dffb
    git clone https://github.com/argoverse/argoverse-api "$ARGOVERSE_API_DIR"
    git -C "$ARGOVERSE_API_DIR" checkout f886ac54fba9f06f8a7d109eb663c7f501b3aa8e
    python3.11 -m venv .lanegcn-venv && . .lanegcn-venv/bin/activate
    pip install numpy==1.23.5 torch==2.15.0 scipy==1.15.3 pandas==2.3.3 shapely==2.1.2 \
        matplotlib==3.10.9 opencv-python-headless==4.11.0.86 scikit-image==0.24.0 colour==0.1.5 \
        descartes==1.1.0 omegaconf==2.4.0 tqdm threadpoolctl==3.8.0  # (torch pulls CUDA libs)
    python tools/lanegcn_parity.py --out tests/fixtures/lanegcn_lane_graphs.tsv
    OPENBLAS_CORETYPE=Sandybridge python tools/lanegcn_parity.py --scene 36 \
        --out tests/fixtures/lanegcn_lane_graphs_nonfma.tsv

``--lanegcn``/``--argoverse-api`` default to ``$LANEGCN_DIR``/``$ARGOVERSE_API_DIR``, ``--scenes``/
``--maps`` to ``../shared/data/argoverse1/{forecasting,map_files}`` beside the repository, and the
output to stdout; ``--time`` times LaneGCN's core per scene, ``--dump SCENE OUT_JSON`` writes one
scene's arrays. The header line records the command with the checkouts as ``$LANEGCN_DIR`` and
``$ARGOVERSE_API_DIR`` and other paths relative to the repository root. A checkout that is no git
work tree names its commit in a ``REVISION`` file (or pass ``--lanegcn-commit``/
``--argoverse-commit``): e.g. from a bare mirror that lacks a few large blobs (LaneGCN's
``misc/video.mp4``, an argoverse-api notebook and test file), where ``git archive`` fails, write out
every blob that is present::

    export GIT_DIR=$MIRROR   # the bare repository
    git ls-tree -r "$COMMIT" | while read -r mode type hash path; do
      mkdir -p "$DEST/$(dirname "$path")"
      git cat-file blob "$hash" > "$DEST/$path" 2>/dev/null || rm -f "$DEST/$path"
    done
    unset GIT_DIR
    echo "$COMMIT" > "$DEST/REVISION"

numpy < 1.24 is needed because LaneGCN uses ``np.bool``; every other import (cv2, skimage, tqdm,
omegaconf via argoverse-api's map module) is only needed so the real modules import unmodified;
threadpoolctl only names numpy's BLAS kernel in the header line.

BLAS caveat: LaneGCN rotates centerlines with ``np.matmul(rot, (centerline - orig).T)`` in float64,
which numpy hands to OpenBLAS dgemm. An FMA kernel (SkylakeX, Haswell: the default on current
x86-64) computes each coordinate as ``fma(r[j,1], dy, r[j,0] * dx)``; a non-FMA kernel
(``OPENBLAS_CORETYPE=Sandybridge``, ``Nehalem`` or ``Prescott``) as ``r[j,0] * dx + r[j,1] * dy``,
which is what cooptraj evaluates. The float64 values differ in ~25% of coordinates, but after
LaneGCN's float32 casts only ONE value of the 69 scenes differs: scene 36, ``feats`` node 693 y
(-0.0009498584 with FMA, -0.00094985845 without), so scene 36's ``feats`` hash is
``a56ef38b33bf450e`` with an FMA kernel and ``68b15f182be08af9`` without (a non-FMA run over all 69
scenes differs from the FMA one in that cell only). ``lanegcn_lane_graphs.tsv`` is the default
(FMA) run, ``lanegcn_lane_graphs_nonfma.tsv`` the non-FMA run of scene 36; the header line names
the kernel that produced each.

Data facts worth knowing (printed to stderr by the run): in scene 35 the AGENT does not move between
steps 18 and 19, so LaneGCN's heading ``pi - arctan2(traj[18] - orig)`` comes from the float32
rounding of ``orig`` alone (step 18 - orig = (-3.53e-05, -3.53e-05), theta = 5.498038439878284).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Dict, List, Optional, Sequence  # noqa: E402

import numpy as np  # noqa: E402
from lanegcn_upstream import LaneGCN  # noqa: E402

FNV_OFFSET = 0xCBF29CE484222325
FNV_PRIME = 0x100000001B3
MASK64 = (1 << 64) - 1
NUM_SCALES = 6
COLUMNS = (
    ["scene", "num_lanes", "num_nodes", "lane_ids", "ctrs", "feats", "turn"]
    + ["control", "intersect"]
    + [f"pre{i}" for i in range(NUM_SCALES)]
    + [f"suc{i}" for i in range(NUM_SCALES)]
    + ["left", "right"]
)


def fnv1a64(data: bytes) -> str:
    """FNV-1a 64 of ``data`` as 16 lowercase hex digits."""
    h = FNV_OFFSET
    for b in data:
        h = ((h ^ b) * FNV_PRIME) & MASK64
    return f"{h:016x}"


def f32_bytes(a: np.ndarray) -> bytes:
    """The float32 little-endian row-major bytes of a LaneGCN array (must already be float32)."""
    assert a.dtype == np.float32, a.dtype
    return np.ascontiguousarray(a).astype("<f4", copy=False).tobytes()


def edge_set(u: Any, v: Any) -> np.ndarray:
    """LaneGCN's (u, v) edge arrays as a sorted, duplicate-free [E, 2] int64 array."""
    u = np.asarray(u).astype(np.int64).reshape(-1)
    v = np.asarray(v).astype(np.int64).reshape(-1)
    assert len(u) == len(v)
    if len(u) == 0:
        return np.zeros((0, 2), np.int64)
    return np.unique(np.stack([u, v], 1), axis=0)


def edge_cell(pairs: np.ndarray) -> str:
    return f"{len(pairs)}:{fnv1a64(np.ascontiguousarray(pairs).astype('<u8').tobytes())}"


def blas_kernel() -> str:
    """numpy's BLAS and its kernel (e.g. 'openblas 0.3.20 SkylakeX'), via threadpoolctl."""
    try:
        import threadpoolctl
    except ImportError:
        return "unknown"
    for info in threadpoolctl.threadpool_info():
        if info.get("user_api") == "blas" and "numpy" in info.get("filepath", ""):
            arch = info.get("architecture") or "?"
            return f"{info.get('internal_api')} {info.get('version')} {arch}"
    return "unknown"


def git_commit(path: Path) -> str:
    """Commit of a checkout, if it is a git work tree; else the REVISION file or 'unknown'."""
    try:
        out = subprocess.run(
            ["git", "-C", str(path), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        )
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        rev = path / "REVISION"
        return rev.read_text().strip() if rev.exists() else "unknown"


def summarize(store: Dict[str, Any]) -> Dict[str, str]:
    g = store["graph"]
    lane_ids = store["lane_ids"]
    num_lanes = int(g["lane_idcs"][-1]) + 1
    assert num_lanes == len(lane_ids), (num_lanes, len(lane_ids))
    assert g["num_nodes"] == len(g["ctrs"]) == len(g["lane_idcs"])
    assert g["num_nodes"] < 2**15, "int16 storage would wrap"
    row = {
        "num_lanes": str(num_lanes),
        "num_nodes": str(int(g["num_nodes"])),
        "lane_ids": fnv1a64(np.asarray(lane_ids, "<u8").tobytes()),
    }
    for key in ["ctrs", "feats", "turn", "control", "intersect"]:
        row[key] = fnv1a64(f32_bytes(g[key]))
    for key in ["pre", "suc"]:
        assert len(g[key]) == NUM_SCALES
        for i, nbr in enumerate(g[key]):
            row[f"{key}{i}"] = edge_cell(edge_set(nbr["u"], nbr["v"]))
    for key in ["left", "right"]:
        row[key] = edge_cell(edge_set(g[key]["u"], g[key]["v"]))
    return row


def dump(store: Dict[str, Any], path: Path) -> None:
    """All arrays and edge lists of one scene as JSON (float32 values written exactly)."""
    g = store["graph"]

    def lst(a: Any) -> Any:
        return np.asarray(a).tolist()

    out: Dict[str, Any] = {
        "city": store["city"],
        "orig": lst(store["orig"]),
        "theta": float(store["theta"]),
        "rot": lst(store["rot"]),
        "lane_ids": [int(x) for x in store["lane_ids"]],
        "num_nodes": int(g["num_nodes"]),
        "lane_idcs": lst(g["lane_idcs"]),
    }
    for key in ["ctrs", "feats", "turn", "control", "intersect"]:
        out[key] = lst(g[key])
    for key in ["pre_pairs", "suc_pairs", "left_pairs", "right_pairs"]:
        out[key] = lst(g[key])
    for key in ["pre", "suc"]:
        for i, nbr in enumerate(g[key]):
            out[f"{key}{i}_raw"] = [lst(nbr["u"]), lst(nbr["v"])]
            out[f"{key}{i}"] = lst(edge_set(nbr["u"], nbr["v"]))
    for key in ["left", "right"]:
        out[f"{key}_raw"] = [lst(g[key]["u"]), lst(g[key]["v"])]
        out[key] = lst(edge_set(g[key]["u"], g[key]["v"]))
    path.write_text(json.dumps(out))


def diagnostics(ref: LaneGCN, store: Dict[str, Any]) -> List[str]:
    """Things a reimplementation must get right or may trip on (printed to stderr only)."""
    torch = ref.torch
    g = store["graph"]
    notes = []
    pre = store["agent_pre"]
    if math.hypot(pre[0], pre[1]) < 0.01:
        notes.append(f"AGENT step 18 - orig = {pre.tolist()}: theta {float(store['theta'])!r}")
    for key in ["ctrs", "feats"]:
        if not np.isfinite(g[key]).all():
            notes.append(f"non-finite {key}")
    zero = int((np.abs(g["feats"]).sum(1) == 0).sum())
    if zero:
        notes.append(f"{zero} zero-length segments")
    lanes = ref.am.city_lane_centerlines_dict[store["city"]]
    for lid in store["lane_ids"]:
        for what in ["predecessors", "successors"]:
            ids = getattr(lanes[lid], what) or []
            if len(set(ids)) != len(ids):
                notes.append(f"lane {lid} has duplicate {what} {ids}")
            if lid in ids:
                notes.append(f"lane {lid} is in its own {what}")
    for key in ["pre", "suc"]:
        n_raw = len(g[key][0]["u"])
        n_set = len(edge_set(g[key][0]["u"], g[key][0]["v"]))
        if n_raw != n_set:
            notes.append(f"{key}0 has {n_raw - n_set} duplicate pairs")
    # torch.min ties: rows of LaneGCN's masked distance matrix whose minimum (< cross_dist) is
    # attained more than once, so that the v it picks depends on min()'s tie rule.
    lane_idcs = torch.from_numpy(g["lane_idcs"].astype(np.int64))
    num_lanes = int(lane_idcs[-1]) + 1

    def lane_mat(key: str) -> Any:
        pairs = torch.from_numpy(g[key].astype(np.int64)).reshape(-1, 2)
        m = torch.zeros(num_lanes, num_lanes)
        m[pairs[:, 0], pairs[:, 1]] = 1
        return m

    ctrs = torch.from_numpy(g["ctrs"])
    dist = ctrs.unsqueeze(1) - ctrs.unsqueeze(0)
    dist = torch.sqrt((dist**2).sum(2))
    pre, suc = lane_mat("pre_pairs"), lane_mat("suc_pairs")
    for side in ["left", "right"]:
        if len(g[f"{side}_pairs"]) == 0:
            continue
        mat = lane_mat(f"{side}_pairs")
        mat = (torch.matmul(mat, pre) + torch.matmul(mat, suc) + mat) > 0.5
        ok = mat[lane_idcs.view(-1, 1), lane_idcs.view(1, -1)]
        d = torch.where(ok, dist, torch.full_like(dist, 1e6))
        mn = d.min(1).values
        ties = ((d == mn.view(-1, 1)).sum(1) > 1) & (mn < ref.config["cross_dist"])
        if bool(ties.any()):
            rows = torch.nonzero(ties).view(-1).tolist()
            notes.append(f"{side}: torch.min ties (< cross_dist) in rows {rows}")
    return notes


REPO = Path(__file__).resolve().parent.parent
SHARED_AV1 = REPO.parent / "shared" / "data" / "argoverse1"


def env_path(name: str) -> Optional[Path]:
    value = os.environ.get(name)
    return Path(value) if value else None


def repo_relative(path: Path) -> str:
    """``path`` relative to the repository root (where the recorded command is run)."""
    return os.path.relpath(os.path.abspath(path), REPO)


def recorded_command(args: argparse.Namespace) -> str:
    """The command that wrote this output, portable: checkouts as the recipe's variables."""
    parts = []
    if os.environ.get("OPENBLAS_CORETYPE"):
        parts.append(f"OPENBLAS_CORETYPE={os.environ['OPENBLAS_CORETYPE']}")
    parts += ["python", "tools/lanegcn_parity.py"]
    parts += ["--lanegcn", '"$LANEGCN_DIR"', "--argoverse-api", '"$ARGOVERSE_API_DIR"']
    parts += ["--scenes", repo_relative(args.scenes), "--maps", repo_relative(args.maps)]
    for scene in args.scene or []:
        parts += ["--scene", scene]
    if args.out:
        parts += ["--out", repo_relative(args.out)]
    return " ".join(parts)


def main(argv: Optional[Sequence[str]] = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--lanegcn",
        type=Path,
        default=env_path("LANEGCN_DIR"),
        help="LaneGCN checkout (default: $LANEGCN_DIR)",
    )
    ap.add_argument(
        "--argoverse-api",
        type=Path,
        default=env_path("ARGOVERSE_API_DIR"),
        help="argoverse-api checkout (default: $ARGOVERSE_API_DIR)",
    )
    ap.add_argument(
        "--scenes",
        type=Path,
        default=SHARED_AV1 / "forecasting",
        help="folder of forecasting CSVs (default: ../shared/data/argoverse1/forecasting)",
    )
    ap.add_argument(
        "--maps",
        type=Path,
        default=SHARED_AV1 / "map_files",
        help="folder of the AV1 map files (default: ../shared/data/argoverse1/map_files)",
    )
    ap.add_argument("--out", type=Path, help="TSV to write (default: stdout)")
    ap.add_argument("--scene", action="append", help="only these scenes (file stems)")
    ap.add_argument("--dump", nargs=2, metavar=("SCENE", "OUT_JSON"), help="dump one scene")
    ap.add_argument("--time", action="store_true", help="time the core per scene")
    ap.add_argument("--repeat", type=int, default=5, help="timing repetitions per scene")
    ap.add_argument("--lanegcn-commit", help="override the LaneGCN commit in the header")
    ap.add_argument("--argoverse-commit", help="override the argoverse-api commit in the header")
    args = ap.parse_args(argv)
    if args.lanegcn is None:
        ap.error("give --lanegcn or set LANEGCN_DIR")
    if args.argoverse_api is None:
        ap.error("give --argoverse-api or set ARGOVERSE_API_DIR")

    t0 = time.perf_counter()
    ref = LaneGCN(args.lanegcn, args.argoverse_api, args.scenes, args.maps)
    print(f"maps + imports loaded in {time.perf_counter() - t0:.1f} s", file=sys.stderr)

    if args.dump:
        scene, path = args.dump
        dump(ref.run(scene), Path(path))
        print(f"wrote {path}", file=sys.stderr)
        return

    scenes = args.scene or ref.scenes()
    rows = []
    nodes = []
    for scene in scenes:
        store = ref.run(scene)
        row = summarize(store)
        row["scene"] = scene
        rows.append(row)
        nodes.append(int(row["num_nodes"]))
        for note in diagnostics(ref, store):
            print(f"{scene}: {note}", file=sys.stderr)
    print(
        f"{len(rows)} scenes; num_nodes min/median/max = "
        f"{min(nodes)}/{float(np.median(nodes)):g}/{max(nodes)}",
        file=sys.stderr,
    )

    lc = args.lanegcn_commit or git_commit(args.lanegcn)
    ac = args.argoverse_commit or git_commit(args.argoverse_api)
    cmd = recorded_command(args)
    lines = [
        f"# LaneGCN preprocessing reference; uber-research/LaneGCN@{lc}"
        f" argoverse/argoverse-api@{ac}; torch {ref.torch.__version__.split('+')[0]}"
        f" numpy {np.__version__} (BLAS {blas_kernel()}, OPENBLAS_CORETYPE="
        f"{os.environ.get('OPENBLAS_CORETYPE', 'unset')}); command: {cmd}",
        "\t".join(COLUMNS),
    ]
    lines += ["\t".join(row[c] for c in COLUMNS) for row in rows]
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    else:
        sys.stdout.write(text)

    if args.time:
        per_scene = [float(np.median(ref.time_scene(s, args.repeat))) for s in scenes]
        print(
            f"LaneGCN core ms/scene (median of {args.repeat} per scene, 1 thread): "
            f"median {np.median(per_scene):.1f}, p95 {np.percentile(per_scene, 95):.1f}, "
            f"max {max(per_scene):.1f}",
            file=sys.stderr,
        )


if __name__ == "__main__":
    main()
