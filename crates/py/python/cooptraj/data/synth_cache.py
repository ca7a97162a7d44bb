"""The cache of generated data sets behind :class:`~cooptraj.SyntheticDataset`: one folder per
(scenes, generator seed, scenario family, map folder for real-roads, generator format, cooptraj
version), generated into a
temporary folder and renamed into place when complete (a marker file written last), so that no
reader ever sees a partial data set; temporary folders of dead generators on this host are
removed."""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import socket
import stat
import tempfile
from pathlib import Path
from typing import Any, Dict, Mapping, Optional, Union

from .. import _native
from ..errors import DataIOError

__all__ = ["FAMILIES", "REAL_ROADS", "SYNTH_FORMAT_VERSION", "synth_cache_folder"]

PathLike = Union[str, "os.PathLike[str]"]

# The generator's output format: bump it whenever `cooptraj synth` writes other files for the same
# (scenes, seed), so that cache folders of the old generator are not reused. The package version
# is part of the cache key as well, so a new release never reads an older release's folder.
SYNTH_FORMAT_VERSION = 1
_SYNTH_MARKER = "cooptraj-synth.json"  # written last, inside the temporary folder
_SYNTH_PREFIX = "cooptraj-synth-"
_TMP_INFIX = ".tmp-"


#: The generator's scenario families (``cooptraj synth --family``).
FAMILIES = ("default", "leader-event", "real-roads")
#: The family simulated on a map folder of real city maps (``maps=``).
REAL_ROADS = "real-roads"


def _maps_key(maps: Optional[PathLike]) -> Optional[Dict[str, Any]]:
    """The map folder of a real-roads set as it enters the key: its absolute path and its map
    files' names, sizes and modification times (another folder, or an edited map, is another
    data set)."""
    if maps is None:
        return None
    folder = Path(maps).resolve()
    if not folder.is_dir():
        raise DataIOError(f"maps {maps}: no such folder")
    # Lists, not tuples: the key is compared with its JSON round trip (the marker file).
    files = sorted(
        [p.name, p.stat().st_size, p.stat().st_mtime_ns] for p in folder.glob("*_vector_map.xml")
    )
    return {"folder": os.fspath(folder), "files": files}


def _synth_key(
    scenes: int, generator_seed: int, family: str = "default", maps: Optional[PathLike] = None
) -> Dict[str, Any]:
    key: Dict[str, Any] = {
        "format": SYNTH_FORMAT_VERSION,
        "cooptraj": _native.__version__,
        "scenes": scenes,
        "seed": generator_seed,
    }
    if family != "default":  # the default family's key (and folder) is the one before families
        key["family"] = family
    if family == REAL_ROADS:
        key["maps"] = _maps_key(maps)
    return key


def _default_cache() -> Path:
    """``$COOPTRAJ_CACHE``, else a folder of this user's own in the temp folder (created with
    mode 0700; refused when it is a link or belongs to someone else)."""
    if os.environ.get("COOPTRAJ_CACHE"):
        return Path(os.environ["COOPTRAJ_CACHE"])
    getuid = getattr(os, "getuid", None)
    if getuid is None:  # not POSIX: the temp folder is per user already
        import getpass

        return Path(tempfile.gettempdir()) / f"cooptraj-cache-{getpass.getuser()}"
    uid = getuid()
    folder = Path(tempfile.gettempdir()) / f"cooptraj-cache-{uid}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
    except OSError as e:
        raise DataIOError(f"{folder}: cannot create the synthetic data cache: {e}") from e
    st = os.lstat(folder)
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != uid:
        raise DataIOError(
            f"{folder}: the synthetic data cache is not a folder owned by this user (uid {uid}); "
            "remove it or set COOPTRAJ_CACHE"
        )
    return folder


def synth_cache_folder(
    scenes: int,
    generator_seed: int,
    cache: Optional[PathLike] = None,
    *,
    family: str = "default",
    maps: Optional[PathLike] = None,
) -> Path:
    """The folder :class:`SyntheticDataset` generates ``scenes`` scenes of ``generator_seed``
    and ``family`` into: ``cooptraj-synth-v<format>-<cooptraj version>-scenes<N>-seed<S>`` (and
    ``-<family>`` for a family other than ``"default"``, then for real-roads ``-<12 hex digits>``
    of the map folder's key) under ``cache`` (default ``$COOPTRAJ_CACHE``, else a per-user folder
    in the temp folder). ``maps`` (the map folder) is required for real-roads and refused
    otherwise."""
    _check_family(family, maps)
    k = _synth_key(int(scenes), int(generator_seed), family, maps)
    root = Path(cache) if cache is not None else _default_cache()
    tail = "" if family == "default" else f"-{family}"
    if family == REAL_ROADS:
        digest = hashlib.sha256(json.dumps(k["maps"], sort_keys=True).encode()).hexdigest()
        tail += f"-{digest[:12]}"
    return root / (
        f"{_SYNTH_PREFIX}v{k['format']}-{k['cooptraj']}-scenes{k['scenes']}-seed{k['seed']}{tail}"
    )


def _check_family(family: str, maps: Optional[PathLike] = None) -> None:
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {FAMILIES}, not {family!r}")
    if family == REAL_ROADS and maps is None:
        raise ValueError(
            "family 'real-roads' simulates traffic on real city maps: give maps=DIR, an "
            "Argoverse 1 map folder such as ../shared/data/argoverse1/map_files"
        )
    if family != REAL_ROADS and maps is not None:
        raise ValueError(f"family {family!r} makes its own map: give no maps")


def _is_complete(folder: Path, key: Mapping[str, Any]) -> bool:
    try:
        return json.loads((folder / _SYNTH_MARKER).read_text()) == key
    except (OSError, ValueError):
        return False


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9.]", "_", socket.gethostname()) or "host"


def _remove_dead_temps(cache: Path) -> None:
    """Removes the temporary folders that generators on this host left behind when they died
    (killed before they could clean up). A live generator's folder is left alone."""
    if os.name != "posix":  # os.kill(pid, 0) would not be a probe there
        return
    pattern = re.compile(
        rf"^\.{re.escape(_SYNTH_PREFIX)}.*{re.escape(_TMP_INFIX)}"
        rf"{re.escape(_host())}-(\d+)-[^-]+$"
    )
    try:
        entries = list(os.scandir(cache))
    except OSError:
        return
    for entry in entries:
        m = pattern.match(entry.name)
        if not m:
            continue
        try:
            os.kill(int(m.group(1)), 0)
        except ProcessLookupError:
            shutil.rmtree(entry.path, ignore_errors=True)
        except OSError:  # alive, someone else's
            pass


def _generate_cached(
    scenes: int, generator_seed: int, family: str = "default", maps: Optional[PathLike] = None
) -> Path:
    """Generates into a temporary folder next to the target and renames it into place when
    complete, so that no reader ever sees a partial data set. When another process wins the
    race, its folder is used and this one's is discarded."""
    final = synth_cache_folder(scenes, generator_seed, family=family, maps=maps)
    key = _synth_key(scenes, generator_seed, family, maps)
    if _is_complete(final, key):
        return final
    cache = final.parent
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise DataIOError(f"{cache}: cannot create the synthetic data cache: {e}") from e
    _remove_dead_temps(cache)
    if _is_complete(final, key):  # another process finished meanwhile
        return final
    if final.exists():  # not made by this code (only a complete folder is renamed into place)
        raise DataIOError(
            f"{final}: exists but is not a complete synthetic data set ({_SYNTH_MARKER} "
            "missing or different); remove it"
        )
    tmp = Path(
        tempfile.mkdtemp(prefix=f".{final.name}{_TMP_INFIX}{_host()}-{os.getpid()}-", dir=cache)
    )
    try:
        on_maps = () if maps is None else (os.fspath(maps),)
        written = _native.synth(os.fspath(tmp), scenes, generator_seed, family, *on_maps)
        if written != scenes:
            raise DataIOError(f"{tmp}: the generator wrote {written} of {scenes} scenes")
        (tmp / _SYNTH_MARKER).write_text(json.dumps(key))
        # mkdtemp made it 0700: give it the mode of the folders the generator made (umask's)
        os.chmod(tmp, stat.S_IMODE(os.stat(tmp / "forecasting").st_mode))
        try:
            os.rename(tmp, final)
        except OSError:
            if not _is_complete(final, key):
                raise
            # lost the race: the winner's folder is complete, ours goes
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final
