"""SPEC 7's Table I configurations as cooperative draws, the one definition that training
(``--train-draws I`` ... ``VI``, validation) and evaluation (the table's rows) share."""

from __future__ import annotations

from typing import Dict, Tuple

__all__ = ["TABLE_DRAWS"]

#: Configuration name -> (theta_gt, theta_type, theta_aoi), all at beta 1: theta_gt is the
#: fraction of the other candidates made cooperative (0 or 1), theta_type the fraction of those
#: sending trajectories rather than paths (0 or 1), theta_aoi whether the AOI sends its path.
TABLE_DRAWS: Dict[str, Tuple[float, float, bool]] = {
    "I": (0.0, 0.0, False),
    "II": (1.0, 0.0, False),
    "III": (1.0, 1.0, False),
    "IV": (0.0, 0.0, True),
    "V": (1.0, 0.0, True),
    "VI": (1.0, 1.0, True),
}
