"""The Python loader against independent truth: the CLI's .npz files, the separate samples
(batch offsets), PyG's own batching, pickling round trips, and worker-count independence."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import cooptraj
import numpy as np
import pytest
from conftest import MAPS, SCENES, pyg_or_skip

EDGE_SETS = {  # array -> (source type, target type)
    **{f"lane_{d}{k}": ("lane", "lane") for d in ("pre", "suc") for k in range(6)},
    "lane_left": ("lane", "lane"),
    "lane_right": ("lane", "lane"),
    **{f"path_{d}{k}": ("path", "path") for d in ("pre", "suc") for k in range(4)},
    "edge_l2p": ("lane", "path"),
    "edge_p2a": ("path", "actor"),
    "edge_a2l": ("actor", "lane"),
    "edge_t2l": ("traj", "lane"),
    "edge_l2a": ("lane", "actor"),
    "edge_a2a": ("actor", "actor"),
    "edge_t2a": ("traj", "actor"),
}
NODE_ARRAY = {"actor": "actor_pos", "lane": "lane_ctr", "path": "path_pos", "traj": "traj_pos"}


def train(**kw: object) -> cooptraj.ArgoverseDataset:
    return cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train", seed=3, **kw)


def assert_same(a: dict, b: dict) -> None:
    assert sorted(a) == sorted(b)
    for k in a:
        x, y = a[k], b[k]
        if isinstance(x, np.ndarray):
            assert x.dtype == np.asarray(y).dtype and x.shape == np.asarray(y).shape, k
            assert np.array_equal(x, y), k
        else:
            assert x == y, k


def test_arrays_equal_the_cli_npz(cli: Path, tmp_path: Path) -> None:
    ds = train()
    for scene in ("2645", "7"):
        out = tmp_path / f"{scene}.npz"
        subprocess.run(
            [
                cli,
                "graph",
                SCENES / f"{scene}.csv",
                "--maps",
                MAPS,
                "--mode",
                "train",
                "--seed",
                "3",
                "--out",
                out,
            ],
            check=True,
        )
        npz = np.load(out)
        sample = ds[[Path(p).stem for p in ds.scene_paths].index(scene)]
        assert sorted(npz.files) == sorted(sample)
        for k in npz.files:
            want = npz[k]
            got = np.asarray(sample[k])
            assert got.dtype == want.dtype, k
            assert got.shape == want.shape, k
            assert np.array_equal(got, want), k


def test_arrays_are_moved_from_rust_not_copied() -> None:
    sample = train()[1]
    for k in ("lane_ctr", "actor_seq", "edge_l2a", "gt_valid"):
        a = sample[k]
        assert not a.flags["OWNDATA"], k  # a view on the Rust vector NumPy now owns
        root = a
        while isinstance(root, np.ndarray) and root.base is not None:
            root = root.base
        assert type(root).__name__ == "PySliceContainer", k
    torch = pytest.importorskip("torch")
    t = cooptraj.to_torch(sample)
    assert t["lane_ctr"].data_ptr() == sample["lane_ctr"].ctypes.data
    assert t["edge_a2a"].dtype == torch.int64 and t["edge_a2a"].shape[0] == 2


def check_offsets(batch: dict, samples: list) -> None:
    ptr = {n: batch[f"{n}_ptr"] for n in NODE_ARRAY}
    for n, arr in NODE_ARRAY.items():
        assert list(ptr[n]) == list(np.cumsum([0] + [len(s[arr]) for s in samples])), n
    for name, (src, dst) in EDGE_SETS.items():
        want = np.concatenate(
            [s[name] + np.array([[ptr[src][i]], [ptr[dst][i]]]) for i, s in enumerate(samples)],
            axis=1,
        )
        assert np.array_equal(batch[name], want), name
        if f"{name}_attr" in batch:
            assert np.array_equal(
                batch[f"{name}_attr"], np.concatenate([s[f"{name}_attr"] for s in samples])
            )
    for k in ("path_owner", "traj_owner"):
        want = np.concatenate([s[k] + ptr["actor"][i] for i, s in enumerate(samples)])
        assert np.array_equal(batch[k], want), k
    assert list(batch["scene_names"]) == [s["scene_name"] for s in samples]
    assert np.array_equal(batch["actor_seq"], np.concatenate([s["actor_seq"] for s in samples]))


def test_batch_offsets_are_correct() -> None:
    ds = train()
    idx = [4, 0, 2, 2, 1, 3]
    samples = [ds[i] for i in idx]
    for threads in (1, 2):
        check_offsets(ds.batch(idx, threads=threads), samples)
    assert_same(ds.batch(idx, threads=1), ds.batch(idx, threads=2))
    assert_same(cooptraj.collate(samples), ds.batch(idx))


def test_pyg_batching_increments_every_index() -> None:
    pyg = pyg_or_skip()
    import torch

    ds = train()
    idx = [0, 1, 2, 3, 4]
    samples = [ds[i] for i in idx]
    ours = cooptraj.to_hetero_data(ds.batch(idx))
    theirs = pyg.data.Batch.from_data_list([cooptraj.to_hetero_data(s) for s in samples])
    for name, (src, dst) in EDGE_SETS.items():
        rel = name.split("_", 1)[1]
        edge_type = (src, rel, dst)
        assert torch.equal(theirs[edge_type].edge_index, ours[edge_type].edge_index), name
        if "edge_attr" in ours[edge_type]:
            assert torch.equal(theirs[edge_type].edge_attr, ours[edge_type].edge_attr), name
    for node in ("path", "traj"):
        assert torch.equal(theirs[node].owner_index, ours[node].owner_index), node
    for node in NODE_ARRAY:
        assert theirs[node].num_nodes == ours[node].num_nodes


def test_pickling_round_trips() -> None:
    ds = train(theta_type=0.5)
    ds.set_epoch(7)
    clone = pickle.loads(pickle.dumps(ds))
    assert clone.epoch == 7 and len(clone) == len(ds) and repr(clone) == repr(ds)
    for i in range(len(ds)):
        assert_same(clone[i], ds[i])
    sample = ds[0]
    assert_same(pickle.loads(pickle.dumps(sample)), sample)


def test_epochs_change_the_draws_and_nothing_else_does() -> None:
    ds = train()
    first = [ds[i] for i in range(len(ds))]
    assert all(
        np.array_equal(a["actor_kind"], b["actor_kind"])
        for a, b in zip(first, [ds[i] for i in range(len(ds))])
    )
    ds.set_epoch(1)
    other = [ds[i] for i in range(len(ds))]
    assert any(
        not np.array_equal(a["actor_kind"], b["actor_kind"])
        or len(a["path_pos"]) != len(b["path_pos"])
        for a, b in zip(first, other)
    )
    assert all(np.array_equal(a["lane_ctr"], b["lane_ctr"]) for a, b in zip(first, other))


WORKERS_SCRIPT = textwrap.dedent(
    """
    import pickle, sys
    import torch
    import cooptraj
    ds = cooptraj.ArgoverseDataset(sys.argv[1], sys.argv[2], mode="train", seed=5)
    ds.set_epoch(2)
    ds.batch(range(len(ds)), threads=2)  # the parent now holds a rayon pool; workers fork after it
    out = {}
    for workers in (0, 2, 4):
        loader = torch.utils.data.DataLoader(
            ds, batch_size=2, num_workers=workers, collate_fn=cooptraj.collate,
            multiprocessing_context="fork" if workers else None,
        )
        plain = lambda b: {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in b.items()}
        out[workers] = [plain(b) for b in loader]
    assert out[0] == out[2] == out[4], "sampling depends on the worker count"
    assert len(out[0]) == 3
    # A forked child that asks for a parallel batch gets its own pool (the inherited one has
    # no threads).
    import multiprocessing as mp
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=lambda: q.put(ds.batch([0, 1, 2], threads=2)["actor_ptr"].tolist()))
    p.start()
    got = q.get(timeout=60)
    p.join(60)
    assert got == ds.batch([0, 1, 2], threads=2)["actor_ptr"].tolist()
    print("ok")
    """
)


def test_dataloader_workers_agree_and_never_hang(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    script = tmp_path / "workers.py"
    script.write_text(WORKERS_SCRIPT)
    # A deadlock after fork (rayon#708) would hang: the timeout turns it into a failure.
    r = subprocess.run(
        [sys.executable, script, SCENES, MAPS], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().endswith("ok")


def test_real_fixture_scenes_load() -> None:
    ds = cooptraj.ArgoverseDataset(
        SCENES, MAPS, mode="eval", theta_gt=1.0, theta_type=1.0, theta_aoi=True
    )
    assert len(ds) == 5
    for i in range(len(ds)):
        s = ds[i]
        assert s["actor_is_aoi"][0] and s["actor_kind"][0] == 1  # theta_AOI: the AOI sends a path
        assert (s["actor_kind"][1:] != 1).all()  # theta_type = 1: the others send trajectories
        assert s["lane_ctr"].shape[0] > 0 and s["lane_pre0"].shape[0] == 2
        assert s["gt_future"].shape == (len(s["actor_pos"]), 30, 2)


def test_synthetic_twin(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COOPTRAJ_CACHE", str(tmp_path))
    ds = cooptraj.SyntheticDataset(scenes=4, generator_seed=11, mode="train")
    assert len(ds) == 4
    assert ds.root.parent == tmp_path
    again = cooptraj.SyntheticDataset(ds.root, mode="train")
    for i in range(4):
        assert_same(ds[i], again[i])
    b = ds.batch(range(4))
    assert b["actor_ptr"][-1] == sum(len(ds[i]["actor_pos"]) for i in range(4))


def test_batch_loader_prefetches_the_same_batches() -> None:
    ds = train()
    loader = ds.loader(2, shuffle=True, prefetch=2, torch=False)
    idx = loader.batch_indices()
    assert len(loader) == len(idx) == 3
    assert sorted(i for b in idx for i in b) == list(range(len(ds)))
    assert loader.batch_indices() == idx, "the order is seeded by (seed, epoch)"
    got = list(loader)
    assert len(got) == 3
    for b, i in zip(got, idx):
        assert_same(b, ds.batch(i))
    assert len(ds.loader(2, drop_last=True)) == 2
    assert [b for b in ds.loader(2, shuffle=False).batch_indices()] == [[0, 1], [2, 3], [4]]
    ds.set_epoch(1)
    assert ds.loader(2).batch_indices() != idx
    pytest.importorskip("torch")
    first = next(iter(ds.loader(2)))
    assert first["edge_l2a"].dtype.is_floating_point is False and first["edge_l2a"].shape[0] == 2
    # Leaving early stops the background thread.
    import threading

    for _ in ds.loader(1, prefetch=1):
        break
    assert not any(t.name == "cooptraj-loader" and t.is_alive() for t in threading.enumerate())
