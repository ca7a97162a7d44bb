"""SyntheticDataset's cache: an interrupted or concurrent generation is never taken for a data
set, the folder is keyed by every generator setting, and leftovers of a killed run do no harm."""

from __future__ import annotations

import os
import re
import stat
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import cooptraj
import pytest
from cooptraj import _native
from cooptraj.data import synth_cache
from cooptraj.errors import ArgumentError


def root_of(ds: cooptraj.SyntheticDataset) -> Path:
    """The data set folder, from the scene paths (the tests do not rely on ``ds.root``)."""
    return Path(ds.scene_paths[0]).parents[1]


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("COOPTRAJ_CACHE", str(tmp_path))
    return tmp_path


def test_interrupted_generation_is_not_taken_as_complete(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = _native.synth

    def dies_midway(out: str, scenes: int, seed: int, family: str = "default") -> int:
        real(out, 1, seed, family)  # forecasting/ and map_files/ exist, one scene of three written
        raise KeyboardInterrupt

    monkeypatch.setattr(_native, "synth", dies_midway)
    with pytest.raises(KeyboardInterrupt):
        cooptraj.SyntheticDataset(scenes=3, generator_seed=5)
    monkeypatch.setattr(_native, "synth", real)
    ds = cooptraj.SyntheticDataset(scenes=3, generator_seed=5)
    assert len(ds) == 3
    assert list(cache.iterdir()) == [root_of(ds)], "the partial folder was removed"


def test_killed_generation_leaves_nothing_that_breaks_the_next_run(cache: Path) -> None:
    # A generator killed with SIGKILL cannot clean up: its partial temporary folder stays.
    script = textwrap.dedent(
        """
        import os, signal
        import cooptraj
        from cooptraj import _native
        real = _native.synth
        def killed(out, scenes, seed, family="default"):
            real(out, 1, seed, family)
            os.kill(os.getpid(), signal.SIGKILL)
        _native.synth = killed
        cooptraj.SyntheticDataset(scenes=3, generator_seed=6)
        """
    )
    env = {**os.environ, "COOPTRAJ_CACHE": str(cache)}
    run = subprocess.run([sys.executable, "-c", script], env=env)
    assert run.returncode != 0
    left = list(cache.iterdir())
    assert len(left) == 1 and (left[0] / "forecasting").is_dir(), "a partial folder stays"
    # A live generator's temporary folder (this process's pid) is left alone.
    live = cache / re.sub(r"-\d+-[^-]+$", f"-{os.getpid()}-live", left[0].name)
    (live / "forecasting").mkdir(parents=True, exist_ok=True)

    ds = cooptraj.SyntheticDataset(scenes=3, generator_seed=6)
    assert len(ds) == 3
    assert not left[0].exists(), "the dead generator's folder is cleaned up"
    assert live.is_dir(), "a live generator's folder is not touched"
    assert sorted(p.name for p in cache.iterdir()) == sorted([live.name, root_of(ds).name])


def test_concurrent_generation_one_folder_wins(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """While one process is midway, another opens the same settings: it must not read the
    partial set; the one that finishes second discards its folder and uses the winner's."""
    real = _native.synth
    winner = {}

    def slow(out: str, scenes: int, seed: int, family: str = "default") -> int:
        real(out, 1, seed, family)  # midway
        monkeypatch.setattr(_native, "synth", real)
        winner["ds"] = ds = cooptraj.SyntheticDataset(scenes=scenes, generator_seed=seed)
        winner["inode"] = os.stat(root_of(ds)).st_ino
        return real(out, scenes, seed, family)  # finishes after the winner

    monkeypatch.setattr(_native, "synth", slow)
    loser = cooptraj.SyntheticDataset(scenes=3, generator_seed=7)
    assert len(winner["ds"]) == 3 and len(loser) == 3
    assert loser.scene_paths == winner["ds"].scene_paths
    assert os.stat(root_of(loser)).st_ino == winner["inode"], "the winner's folder stays"
    assert [p.name for p in cache.iterdir()] == [root_of(loser).name], "the loser's is gone"


def test_cache_folder_is_keyed_by_every_setting(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = _native.synth
    calls = []

    def counted(out: str, scenes: int, seed: int, family: str = "default") -> int:
        calls.append((scenes, seed, family))
        return real(out, scenes, seed, family)

    monkeypatch.setattr(_native, "synth", counted)
    base = cooptraj.SyntheticDataset(scenes=2, generator_seed=1)
    same = cooptraj.SyntheticDataset(scenes=2, generator_seed=1, family="default")
    assert calls == [(2, 1, "default")], "the same settings reuse the folder"
    # The default family's folder is named as before families existed.
    assert root_of(base).name.endswith("-scenes2-seed1")
    assert same.scene_paths == base.scene_paths

    roots = {root_of(base)}
    roots.add(root_of(cooptraj.SyntheticDataset(scenes=3, generator_seed=1)))
    roots.add(root_of(cooptraj.SyntheticDataset(scenes=2, generator_seed=2)))
    leader = cooptraj.SyntheticDataset(scenes=2, generator_seed=1, family="leader-event")
    assert root_of(leader).name.endswith("-scenes2-seed1-leader-event")
    assert calls[-1] == (2, 1, "leader-event")
    roots.add(root_of(leader))
    monkeypatch.setattr(synth_cache, "SYNTH_FORMAT_VERSION", synth_cache.SYNTH_FORMAT_VERSION + 1)
    newer = cooptraj.SyntheticDataset(scenes=2, generator_seed=1)
    roots.add(root_of(newer))
    assert len(calls) == 5, "another scene count, seed, family or format generates anew"
    assert len(roots) == 5 and {p.parent for p in roots} == {cache}
    assert len(newer) == 2 and newer.scene_paths != base.scene_paths
    assert sorted(p.name for p in cache.iterdir()) == sorted(p.name for p in roots)


def test_default_cache_is_per_user(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    if not hasattr(os, "getuid"):
        pytest.skip("POSIX users")
    monkeypatch.delenv("COOPTRAJ_CACHE", raising=False)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    ds = cooptraj.SyntheticDataset(scenes=1, generator_seed=3)
    mine = tmp_path / f"cooptraj-cache-{os.getuid()}"
    assert root_of(ds).parent == mine and len(ds) == 1
    assert ds.root == root_of(ds)
    assert stat.S_IMODE(mine.stat().st_mode) == 0o700
    # A folder planted in its place (here a link to someone else's folder) is refused.
    mine.rename(tmp_path / "elsewhere")
    mine.symlink_to(tmp_path / "elsewhere")
    with pytest.raises(cooptraj.DataIOError, match="not a folder owned by this user"):
        cooptraj.SyntheticDataset(scenes=1, generator_seed=3)


def test_an_unknown_family_is_an_error_naming_it(cache: Path) -> None:
    with pytest.raises(ValueError, match="family must be one of"):
        cooptraj.SyntheticDataset(scenes=2, family="leader")
    with pytest.raises(ArgumentError, match="family"):
        _native.synth(os.fspath(cache / "x"), 2, 0, "leader")
