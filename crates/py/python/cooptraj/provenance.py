"""How the records this package writes for others to read (``model.json``'s training
configuration, ``eval.json``) name files: relative to the folder the command ran in, never as an
absolute path of the machine that wrote them, so that a committed record holds no home, work or
temporary folder of its author's machine."""

from __future__ import annotations

import os
from typing import Any, Dict, Mapping, Optional, Union

__all__ = ["PATH_KEYS", "portable_config", "portable_path"]

#: The keys of a training configuration (``python -m cooptraj.train``'s arguments) that hold paths.
PATH_KEYS = ("data", "maps", "val_data", "val_maps", "out", "config", "resume")


def portable_path(path: Union[str, "os.PathLike[str]"]) -> str:
    """``path`` relative to the current folder (``os.path.relpath``) when it is absolute; a
    relative path as given. On Windows, a path on another drive keeps only its folder names."""
    text = os.fspath(path)
    if not os.path.isabs(text):
        return text
    try:
        return os.path.relpath(text)
    except ValueError:  # another drive
        return os.path.join(*os.path.normpath(text).split(os.sep)[1:])


def portable_config(config: Mapping[str, Any]) -> Dict[str, Any]:
    """A copy of a training configuration with each :data:`PATH_KEYS` value made portable."""
    out = dict(config)
    for key in PATH_KEYS:
        value: Optional[Any] = out.get(key)
        if isinstance(value, (str, os.PathLike)):
            out[key] = portable_path(value)
    return out
