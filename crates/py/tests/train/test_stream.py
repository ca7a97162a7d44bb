"""Training on a fresh generated scene per sample (``--synthetic-stream``, ``SyntheticStream``):
new scenes every epoch, samples independent of order and workers, bit-identical resumption, the
mixed draws, and clear errors for the arguments that do not go together."""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import List

import numpy as np
import pytest
from conftest import MAPS
from cooptraj import SyntheticDataset, SyntheticStream
from cooptraj.errors import ArgumentError
from cooptraj.train import TrainSetupError, run
from cooptraj.train.checkpoint import load_checkpoint
from cooptraj.train.data import DataError

STREAM = ["--family", "real-roads", "--maps", str(MAPS), "--synthetic-stream", "8"]


def _args(out: Path, *extra: str) -> List[str]:
    return ["--preset", "tiny", *STREAM, "--out", str(out), "--threads", "1", "--no-progress",
            "--batch-size", "4", "--val-every", "0", *extra]  # fmt: skip


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        np.array_equal(a[k], b[k]) if isinstance(a[k], np.ndarray) else a[k] == b[k] for k in a
    )


def test_every_epoch_brings_new_scenes_and_a_sample_depends_on_its_index_only() -> None:
    ds = SyntheticStream(maps=MAPS, generator_seed=3, samples_per_epoch=6)
    assert len(ds) == 6
    first = [ds[i] for i in range(3)]
    assert _same(ds[1], first[1]), "the same sample twice"
    again = SyntheticStream(maps=MAPS, generator_seed=3, samples_per_epoch=6)
    assert _same(again[2], first[2]), "another stream object, the same sample"
    ds.set_epoch(1)
    later = ds[1]
    assert not np.array_equal(later["actor_pos"], first[1]["actor_pos"]) or not np.array_equal(
        later["lane_ctr"], first[1]["lane_ctr"]
    ), "epoch 1 draws another scene"
    # A batch holds exactly its samples, in order.
    ds.set_epoch(0)
    batch = ds.batch([2, 0], threads=1)
    assert list(batch["scene_names"]) == [first[2]["scene_name"], first[0]["scene_name"]]
    assert len(batch["actor_pos"]) == len(first[2]["actor_pos"]) + len(first[0]["actor_pos"])


def test_a_grid_family_streams_too() -> None:
    ds = SyntheticStream(family="default", generator_seed=5, samples_per_epoch=3)
    assert ds[0]["city"] == "SYN"
    with pytest.raises(ArgumentError, match="cities"):
        SyntheticStream(family="default", cities=["PIT"], samples_per_epoch=3)


def test_a_stream_pickles_into_spawned_workers() -> None:
    ds = SyntheticStream(maps=MAPS, generator_seed=3, samples_per_epoch=5)
    ds.set_epoch(2)
    back = pickle.loads(pickle.dumps(ds))
    assert back.epoch == 2 and len(back) == 5
    assert _same(back[4], ds[4])


def test_resume_is_bit_identical_and_workers_train_the_same(tmp_path: Path) -> None:
    common = ["--steps", "6", "--train-draws", "mixed"]
    run(_args(tmp_path / "straight", *common))
    run(_args(tmp_path / "split", *common, "--stop-at", "3"))
    run(["--resume", str(tmp_path / "split" / "checkpoint.pt"), "--no-progress"])
    run(_args(tmp_path / "workers", *common, "--workers", "2"))
    a, b, c = (
        load_checkpoint(tmp_path / d / "checkpoint.pt") for d in ("straight", "split", "workers")
    )
    assert a["step"] == b["step"] == c["step"] == 6
    assert a["epoch"] == 3, "8 samples per epoch in batches of 4: two steps an epoch"
    for other in (b, c):
        for k in a["model"]:
            assert np.array_equal(a["model"][k].numpy(), other["model"][k].numpy()), k


def test_mixed_draws_give_half_the_samples_a_table_configuration() -> None:
    ds = SyntheticStream(maps=MAPS, generator_seed=1, samples_per_epoch=200, mode="mixed")
    aoi_path = sum(int(ds[i]["actor_kind"][0] == 1) for i in range(120))
    # A quarter of mixed samples are IV-VI (the AOI sends its path); the paper's draws make the
    # AOI a candidate as well, so more than a quarter, far less than all.
    assert 20 <= aoi_path <= 80, aoi_path
    with pytest.raises(ArgumentError, match="mixed"):
        SyntheticStream(maps=MAPS, samples_per_epoch=4, mode="mixed", beta=1.0)


def test_arguments_that_do_not_go_together_fail_before_training(tmp_path: Path) -> None:
    rr = STREAM[:4]  # --family real-roads --maps MAPS
    missing = str(tmp_path / "none")
    cases = [
        (["--family", "real-roads", "--synthetic-stream", "8"], DataError, "--maps"),
        ([*STREAM, "--val-split", "0.2"], TrainSetupError, "--val-split"),
        (["--synthetic-stream", "8", "--maps", str(MAPS)], DataError, "makes its own map"),
        ([*STREAM, "--synthetic", "8"], DataError, "--synthetic-stream"),
        ([*rr, "--synthetic-stream", "0"], DataError, ">= 1"),
        ([*rr, "--synthetic-stream", "2"], TrainSetupError, "a stream of 2 per epoch"),
        ([*STREAM[:2], "--maps", missing, "--synthetic-stream", "8"], DataError, "no such"),
        ([*STREAM, "--baseline", "--train-draws", "mixed"], DataError, "Baseline"),
    ]
    for argv, error, needle in cases:
        full = ["--preset", "tiny", *argv, "--out", str(tmp_path / "o"), "--no-progress"]
        with pytest.raises(error, match=needle):
            run(full)
        assert not (tmp_path / "o").exists()


def test_real_roads_data_sets_are_cached_per_map_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("COOPTRAJ_CACHE", str(tmp_path / "cache"))
    ds = SyntheticDataset(scenes=3, generator_seed=2, family="real-roads", maps=MAPS)
    assert len(ds) == 3 and ds.map_dir == MAPS
    assert {ds[i]["city"] for i in range(3)} <= {"MIA", "PIT"}
    # The second time, the complete folder is found (the key survives its JSON round trip).
    again = SyntheticDataset(scenes=3, generator_seed=2, family="real-roads", maps=MAPS)
    assert again.root == ds.root and len(list((tmp_path / "cache").iterdir())) == 1
    with pytest.raises(ValueError, match="maps"):
        SyntheticDataset(scenes=3, family="real-roads")
    with pytest.raises(ValueError, match="own map"):
        SyntheticDataset(scenes=3, family="default", maps=MAPS)
