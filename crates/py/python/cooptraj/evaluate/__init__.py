"""Evaluation as in the paper: Table I, the theta and beta sweeps and scene plots of a model.

``python -m cooptraj.evaluate`` (:mod:`.cli`) runs a model (:mod:`.runs`) on the settings of
:mod:`.configs`, and two training-free predictors (:mod:`.baselines`: constant velocity and a
lane follower), scores the AOI with :mod:`cooptraj.nn.metrics`, and writes the tables
(:mod:`.tables`), the sweeps (:mod:`.sweeps`) and the scene plots (:mod:`.scene_plot`).
"""

from .cli import main, parse_args, run
from .tables import format_table, per_scene_csv, table_csv, table_markdown

__all__ = [
    "main",
    "parse_args",
    "run",
    "format_table",
    "per_scene_csv",
    "table_csv",
    "table_markdown",
]
