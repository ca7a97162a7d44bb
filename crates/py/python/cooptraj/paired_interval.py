"""The paired comparison of two per-scene error columns that the analysis tools report (over the
same scenes, e.g. minFDE at III and at I): the mean difference and the half width of its 95 %
interval, mean +- 1.96 standard errors. Needs numpy only, so light tools stay light."""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

__all__ = ["paired_interval"]


def paired_interval(a: np.ndarray, b: np.ndarray) -> Tuple[float, float]:
    """Mean of ``a - b`` and the half width of its 95 % interval, in the unit of ``a`` and
    ``b``. ``a`` and ``b`` are paired, of one length; with fewer than two pairs the half width
    is NaN (one scene gives no interval), with none the mean is NaN too."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    if len(d) == 0:
        return math.nan, math.nan
    half = 1.96 * float(d.std(ddof=1)) / math.sqrt(len(d)) if len(d) > 1 else math.nan
    return float(d.mean()), half
