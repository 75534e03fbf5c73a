"""The seed rule of every AMPC study: evaluation seeds are never used for identification or
tuning."""

from __future__ import annotations

import sys

#: First tuning seed: seeds 0-49 are the evaluation's, so no identification or tuning uses them.
MIN_TUNING_SEED = 1000


def refuses_evaluation_seeds(first_seed: int) -> bool:
    """True (and a line on stderr) when a tuning command would start below MIN_TUNING_SEED."""
    if first_seed < MIN_TUNING_SEED:
        print(f"use tuning seeds >= {MIN_TUNING_SEED} (0-49 are the evaluation's)",
              file=sys.stderr)
        return True
    return False
