"""cooptraj: graph-based trajectory prediction with cooperative information.

The Rust graph builder (``cooptraj._native``) as a PyTorch / PyG data loader:
:class:`ArgoverseDataset`, :class:`SyntheticDataset`, :func:`collate`, :func:`to_torch` and
:func:`to_hetero_data`. Array names follow ``docs/graph-format.md``.
"""

from ._native import __version__
from .data import (
    ArgoverseDataset,
    SyntheticDataset,
    collate,
    collate_torch,
    to_hetero_data,
    to_torch,
)
from .errors import (
    ArgumentError,
    CooptrajError,
    DataFileNotFoundError,
    DataIOError,
    GraphError,
    MapError,
    SceneError,
    WeightsError,
)

__all__ = [
    "__version__",
    "ArgoverseDataset",
    "SyntheticDataset",
    "collate",
    "collate_torch",
    "to_torch",
    "to_hetero_data",
    "CooptrajError",
    "SceneError",
    "MapError",
    "ArgumentError",
    "GraphError",
    "WeightsError",
    "DataFileNotFoundError",
    "DataIOError",
]
