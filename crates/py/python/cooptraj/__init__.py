"""cooptraj: graph-based trajectory prediction with cooperative information.

The Rust graph builder (``cooptraj._native``) as a PyTorch / PyG data loader:
:class:`ArgoverseDataset`, :class:`SyntheticDataset`, :func:`collate`, :func:`collate_torch`,
:func:`to_torch` and :func:`to_hetero_data`, and the exceptions of :mod:`cooptraj.errors`.
Array names follow ``docs/graph-format.md``.
"""

from . import data, errors
from ._native import __version__
from .data import *  # noqa: F403
from .errors import *  # noqa: F403

__all__ = ["__version__", *data.__all__, *errors.__all__]
