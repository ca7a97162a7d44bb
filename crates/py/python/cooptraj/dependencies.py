"""The optional dependencies, their supported ranges and a clear error when one fails to import.

The ranges are read from the installed package's metadata (``crates/py/pyproject.toml``'s
extras, README "Dependencies"), so the message a user reads is the range pip was given."""

from __future__ import annotations

import importlib
import re
from importlib import metadata
from types import ModuleType
from typing import List, Optional

__all__ = ["DependencyError", "import_optional", "installed_version", "supported_range"]


class DependencyError(ImportError):
    """An optional dependency is missing or fails to import; the message names the installed
    versions, the supported range and the extra to install. ``original`` is the exception the
    import raised."""

    original: Optional[BaseException] = None


def _normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def installed_version(distribution: str) -> Optional[str]:
    """The installed version of ``distribution`` (e.g. ``"2.16.0"``), or None."""
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def supported_range(extra: str) -> List[str]:
    """The requirements of cooptraj's ``extra`` as its metadata lists them (e.g.
    ``["torch>=2.11,<2.17"]``); empty where cooptraj's metadata is not installed."""
    try:
        requires = metadata.requires("cooptraj") or []
    except metadata.PackageNotFoundError:
        return []
    out = []
    for line in requires:
        spec, _, marker = line.partition(";")
        if re.search(rf"extra\s*==\s*['\"]{re.escape(extra)}['\"]", marker):
            out.append(re.sub(r"\s+", "", spec))
    return out


def import_optional(module: str, extra: str, needed_by: str) -> ModuleType:
    """``importlib.import_module(module)``, or a :class:`DependencyError` that says which
    versions are installed, which are supported and what failed, without the traceback from
    inside the dependency (that exception is kept as the error's ``original``)."""
    try:
        return importlib.import_module(module)
    except Exception as e:  # noqa: BLE001 (PyG raises AttributeError under torch 2.16)
        wanted = supported_range(extra)
        named = {_normalise(re.split(r"[<>=!~ ]", w, maxsplit=1)[0]) for w in wanted}
        names = sorted(named | {_normalise(module.split(".")[0])})
        installed = ", ".join(f"{n} {installed_version(n) or 'not installed'}" for n in names)
        error = DependencyError(
            f"{needed_by} needs {module}, which failed to import: {type(e).__name__}: {e}\n"
            f"  installed: {installed}\n"
            f"  supported (cooptraj[{extra}]): {', '.join(wanted) or 'unknown (no metadata)'}\n"
            f"  install a supported set with: pip install 'cooptraj[{extra}]' "
            f"(from a checkout: pip install './crates/py[{extra}]')"
        )
        error.original = e
        raise error from None
