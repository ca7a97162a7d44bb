"""Which counted scenes ``python -m cooptraj.evaluate --plot-scenes N`` plots: the first N, or
the N worst (largest minFDE@6 at configuration I), so that a user looks at where a model fails."""

from __future__ import annotations

from typing import List, Sequence

import numpy as np

__all__ = ["PLOT_ORDERS", "scenes_to_plot"]

#: The values of ``--plot-order``.
PLOT_ORDERS = ("first", "worst")


def scenes_to_plot(names: Sequence[str], fde6_m: np.ndarray, n: int, order: str) -> List[str]:
    """``n`` of the counted scenes ``names`` (at most all of them). ``fde6_m`` holds each
    scene's minFDE@6 (m), in the order of ``names``. ``order`` ``"first"``: the first ``n`` in
    that order; ``"worst"``: the ``n`` of largest ``fde6_m``, largest first, ties kept in the
    order of ``names``."""
    if order not in PLOT_ORDERS:
        raise ValueError(f"plot order {order!r}: expected one of {', '.join(PLOT_ORDERS)}")
    if len(fde6_m) != len(names):
        raise ValueError(f"{len(fde6_m)} minFDE@6 values for {len(names)} scenes")
    if n < 0:
        raise ValueError(f"cannot plot {n} scenes")
    if order == "first":
        return list(names[:n])
    ranked = sorted(range(len(names)), key=lambda i: (-float(fde6_m[i]), i))
    return [names[i] for i in ranked[:n]]
