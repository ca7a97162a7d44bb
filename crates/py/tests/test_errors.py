"""Rust errors arrive as typed Python exceptions naming the file, line, array or argument."""

from __future__ import annotations

import shutil
from pathlib import Path

import cooptraj
import numpy as np
import pytest
from conftest import MAPS, SCENES


def test_missing_folders_are_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope"):
        cooptraj.ArgoverseDataset(tmp_path / "nope", MAPS)
    with pytest.raises(cooptraj.DataFileNotFoundError, match="no .csv"):
        cooptraj.ArgoverseDataset(tmp_path, MAPS)
    with pytest.raises(FileNotFoundError, match="maps-nope"):
        cooptraj.ArgoverseDataset(SCENES, tmp_path / "maps-nope")


def test_bad_arguments_are_value_errors() -> None:
    with pytest.raises(ValueError, match="theta_gt"):
        cooptraj.ArgoverseDataset(SCENES, MAPS, theta_gt=1.5)
    with pytest.raises(cooptraj.ArgumentError, match="theta_aoi"):
        cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train", theta_aoi=True)
    with pytest.raises(ValueError, match="mode"):
        cooptraj.ArgoverseDataset(SCENES, MAPS, mode="test")
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS)
    with pytest.raises(IndexError):
        ds[5]
    with pytest.raises(IndexError):
        ds.batch([0, 9])


def test_malformed_scene_names_file_and_line(tmp_path: Path) -> None:
    shutil.copy(SCENES / "1.csv", tmp_path / "1.csv")
    lines = (SCENES / "3861.csv").read_text().splitlines()
    lines[4] = lines[4].replace(",", ",NaN-ish,", 1)
    (tmp_path / "3861.csv").write_text("\n".join(lines) + "\n")
    ds = cooptraj.ArgoverseDataset(tmp_path, MAPS)
    ds[0]
    with pytest.raises(cooptraj.SceneError, match=r"3861\.csv:5"):
        ds[1]
    with pytest.raises(ValueError):  # SceneError is a ValueError
        ds.batch([0, 1], threads=2)


def test_unknown_city_is_a_map_error(tmp_path: Path) -> None:
    (tmp_path / "maps").mkdir()
    shutil.copy(next(MAPS.glob("*PIT*")), tmp_path / "maps")
    ds = cooptraj.ArgoverseDataset(SCENES, tmp_path / "maps")
    with pytest.raises(cooptraj.MapError, match="MIA"):
        ds.batch(range(len(ds)))


def test_collate_rejects_broken_samples() -> None:
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS)
    s = ds[0]
    broken = dict(s, actor_kind=s["actor_kind"].astype(np.int64))
    with pytest.raises(cooptraj.GraphError, match="actor_kind"):
        cooptraj.collate([s, broken])
    missing = {k: v for k, v in s.items() if k != "edge_a2a"}
    with pytest.raises(ValueError, match="edge_a2a"):
        cooptraj.collate([missing])
    oob = dict(s, edge_l2a=s["edge_l2a"] + 10_000)
    with pytest.raises(cooptraj.GraphError, match="edge_l2a"):
        cooptraj.collate([oob])
    with pytest.raises(cooptraj.GraphError, match="lane_ctr"):
        cooptraj.collate([dict(s, lane_ctr="not an array")])


def test_every_error_is_a_cooptraj_error() -> None:
    for cls in (
        cooptraj.SceneError,
        cooptraj.MapError,
        cooptraj.ArgumentError,
        cooptraj.GraphError,
        cooptraj.DataFileNotFoundError,
        cooptraj.DataIOError,
        cooptraj.WeightsError,
    ):
        assert issubclass(cls, cooptraj.CooptrajError)


def test_a_rust_panic_arrives_as_cooptraj_error() -> None:
    import cooptraj._native as native

    with pytest.raises(cooptraj.CooptrajError, match="deliberate panic"):
        native._panic_for_tests()


def test_batch_loader_raises_build_errors(tmp_path: Path) -> None:
    shutil.copy(SCENES / "1.csv", tmp_path / "1.csv")
    (tmp_path / "2.csv").write_text("TIMESTAMP,TRACK_ID,OBJECT_TYPE,X,Y,CITY_NAME\n")
    ds = cooptraj.ArgoverseDataset(tmp_path, MAPS)
    batches = iter(ds.loader(1, shuffle=False, torch=False))
    next(batches)
    with pytest.raises(cooptraj.SceneError, match="2.csv"):
        next(batches)


def test_beta_and_coordinate_bounds(tmp_path: Path) -> None:
    for beta in (4.0001, 1e9, -0.5, float("nan")):
        with pytest.raises(cooptraj.ArgumentError, match="beta"):
            cooptraj.ArgoverseDataset(SCENES, MAPS, theta_gt=1.0, beta=beta)[0]
    cooptraj.ArgoverseDataset(SCENES, MAPS, theta_gt=1.0, beta=4.0)[0]
    lines = (SCENES / "1.csv").read_text().splitlines()
    fields = lines[3].split(",")
    fields[3] = "1e39"
    lines[3] = ",".join(fields)
    (tmp_path / "1.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(cooptraj.SceneError, match=r"1\.csv:4: column X: .*outside"):
        cooptraj.ArgoverseDataset(tmp_path, MAPS)[0]


def test_empty_batch_and_mismatched_levels() -> None:
    ds = cooptraj.ArgoverseDataset(SCENES, MAPS, mode="train")
    empty = ds.batch([])
    one = ds.batch([0])
    assert sorted(empty) == sorted(one)
    assert empty["actor_ptr"].tolist() == [0]
    assert empty["edge_t2a_attr"].shape == (0, 4)
    assert empty["lane_pre5"].shape == (2, 0)
    assert sorted(cooptraj.collate([])) == sorted(one)
    a, b = ds[0], ds[1]
    del b["lane_pre5"], b["lane_suc5"]
    with pytest.raises(cooptraj.GraphError, match=r"lane_pre\*"):
        cooptraj.collate([a, b])
