"""``cooptraj.paired_interval``, the paired gaps and 95 % intervals the analysis tools report,
against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
from cooptraj.paired_interval import paired_interval


def test_paired_gap_and_interval_by_hand() -> None:
    a, b = np.array([1.0, 2.0, 4.0]), np.array([2.0, 2.0, 2.0])
    mean, half = paired_interval(a, b)
    # d = (-1, 0, 2): mean 1/3, sample std sqrt(((4/3)^2 + (1/3)^2 + (5/3)^2) / 2) = sqrt(7/3)
    assert math.isclose(mean, 1 / 3)
    assert math.isclose(half, 1.96 * math.sqrt(7 / 3) / math.sqrt(3))


def test_one_pair_gives_no_interval_and_none_no_mean() -> None:
    mean, half = paired_interval(np.array([3.0]), np.array([1.0]))
    assert mean == 2.0 and math.isnan(half)
    mean, half = paired_interval(np.array([]), np.array([]))
    assert math.isnan(mean) and math.isnan(half)
