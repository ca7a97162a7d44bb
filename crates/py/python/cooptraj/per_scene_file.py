"""Reading back ``per_scene.csv``, the per-scene AOI errors that ``python -m cooptraj.evaluate``
writes (:func:`cooptraj.evaluate.tables.per_scene_csv`), and the ``eval.json`` beside it, for
the analysis tools. Needs numpy only, so light tools stay light. Every failure is a
``ValueError`` that names the file (and the line or column)."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional

import numpy as np

from .atomic_io import write_text_atomic

__all__ = ["PerScene", "print_report", "read_eval_json", "read_per_scene"]


@dataclass
class PerScene:
    """One ``per_scene.csv``: the counted ``scenes`` in evaluation order, and each ``<config>
    <metric>`` column as float64 metres, finite, in that order."""

    path: Path
    scenes: List[str]
    columns: Dict[str, np.ndarray]

    def column(self, name: str, hint: str = "") -> np.ndarray:
        """The column ``name``; a ``ValueError`` naming the file (and ``hint``) if absent."""
        if name not in self.columns:
            raise ValueError(f"{self.path}: no column {name!r}{hint}")
        return self.columns[name]


def read_per_scene(path: Path) -> PerScene:
    """Reads and checks one ``per_scene.csv``: a ``scene`` column of distinct names, at least
    one row, every other cell a finite number."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            rows = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise ValueError(f"{path}: cannot be read as a per_scene.csv ({e})") from None
    if not header or header[0] != "scene":
        raise ValueError(f"{path}: not a per_scene.csv (its first column is not 'scene')")
    if not rows:
        raise ValueError(f"{path}: no scene rows")
    values = np.empty((len(rows), len(header) - 1))
    for line, row in enumerate(rows, start=2):
        if len(row) != len(header):
            raise ValueError(f"{path}: line {line} has {len(row)} fields, the header {len(header)}")
        for j, text in enumerate(row[1:]):
            try:
                values[line - 2, j] = float(text)
            except ValueError:
                raise ValueError(
                    f"{path}: line {line}, column {header[j + 1]!r}: {text!r} is not a number"
                ) from None
            if not np.isfinite(values[line - 2, j]):
                raise ValueError(f"{path}: line {line}, column {header[j + 1]!r} is {text}")
    scenes = [row[0] for row in rows]
    if len(set(scenes)) != len(scenes):
        twice = sorted({s for s in scenes if scenes.count(s) > 1})
        raise ValueError(f"{path}: scene {twice[0]!r} appears more than once")
    return PerScene(path, scenes, {c: values[:, j] for j, c in enumerate(header[1:])})


def read_eval_json(per_scene: Path) -> Optional[Dict[str, Any]]:
    """The ``eval.json`` beside ``per_scene`` (what was evaluated), or ``None`` if there is
    none."""
    path = per_scene.with_name("eval.json")
    if not path.exists():
        return None
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: cannot be read ({e})") from None
    if not isinstance(info, dict):
        raise ValueError(f"{path}: not an evaluate eval.json (not an object)")
    return info


def print_report(text: str, out: Optional[Path]) -> None:
    """Prints a tool's markdown report and, if ``out`` is given, writes it there atomically."""
    if out is not None:
        write_text_atomic(out, text)
    print(text, end="")
