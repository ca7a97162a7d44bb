"""Graph arrays as torch tensors (imports torch on first call only)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Dict, Mapping, Optional, Union

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import torch

__all__ = ["to_torch"]


def to_torch(
    arrays: Mapping[str, Any], device: Optional[Union[str, "torch.device"]] = None
) -> Dict[str, Any]:
    """The numeric arrays of a sample or batch as torch tensors (sharing memory on CPU); string
    arrays stay as they are."""
    import torch

    out: Dict[str, Any] = {}
    for key, value in arrays.items():
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            t = torch.from_numpy(value)
            out[key] = t if device is None else t.to(device)
        else:
            out[key] = value
    return out
