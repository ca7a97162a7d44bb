"""The exceptions cooptraj raises. Every message names the file (and line), array or argument.

``CooptrajError`` is the base of all of them; each also derives from the built-in exception a
caller would catch anyway (``ValueError``, ``FileNotFoundError``, ``OSError``).
"""

from __future__ import annotations

__all__ = [
    "CooptrajError",
    "SceneError",
    "MapError",
    "ArgumentError",
    "GraphError",
    "WeightsError",
    "DataFileNotFoundError",
    "DataIOError",
]


class CooptrajError(Exception):
    """Base class of every cooptraj error (also raised for internal errors, never a panic)."""


class SceneError(CooptrajError, ValueError):
    """A scene file is malformed: bad CSV shape or field, NaN, no AGENT, too few steps..."""


class MapError(CooptrajError, ValueError):
    """A map file is malformed, missing for a city, or paired with another city's scene."""


class ArgumentError(CooptrajError, ValueError):
    """An argument is out of its domain (theta outside [0, 1], an index out of range...)."""


class GraphError(CooptrajError, ValueError):
    """Graph arrays break the format of docs/graph-format.md (missing, wrong dtype or shape)."""


class WeightsError(CooptrajError, ValueError):
    """A weights file does not match the model (reserved for the model loader)."""


class DataFileNotFoundError(CooptrajError, FileNotFoundError):
    """A scene file, map file or folder does not exist (or holds no scene)."""


class DataIOError(CooptrajError, OSError):
    """A file could not be read or written."""
