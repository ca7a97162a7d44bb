"""Writing output files atomically: into a temporary file next to the target, renamed into place
with ``os.replace``, so a reader never sees a partial file and an interrupted run leaves the old
file (or none)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Union

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["write_bytes_atomic", "write_text_atomic", "save_figure_atomic"]

PathLike = Union[str, "os.PathLike[str]"]


def _temp_next_to(path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    os.close(fd)
    return Path(tmp)


def write_bytes_atomic(path: PathLike, data: bytes) -> None:
    """Writes ``data`` to ``path`` atomically (the parent folder must exist)."""
    path = Path(path)
    tmp = _temp_next_to(path)
    try:
        tmp.write_bytes(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: PathLike, text: str) -> None:
    """Writes ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""
    write_bytes_atomic(path, text.encode("utf-8"))


def save_figure_atomic(fig: "Figure", path: PathLike, dpi: int = 120) -> None:
    """Saves a matplotlib figure as PNG to ``path`` atomically."""
    path = Path(path)
    tmp = _temp_next_to(path)
    try:
        fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight", metadata={"Software": None})
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
