"""The composite reward of paper §3.2, term by term.

    R_t = -c1 ||P_uav - P_drogue||_2 + c2 exp(-c3 |dpsi|) - c4 ||A_t - A_{t-1}||_2 + R_safe

P_uav is the probe tip (docking is about the probe, DESIGN §3), dpsi the heading error about the
tanker's track [rad], A the normalised action in [-1, 1]^3. R_safe (negative) is paid once, on
the step that breaches the collision envelope, leaves the corridor or misses the gate, and ends
the episode. Our two additions, documented in :class:`~refuel_sac_node.config.RewardParams`: a
terminal ``gate_bonus`` and the potential-based progress term F = gamma Phi(s') - Phi(s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_sac_node.geometry import Outcome

from refuel_sac_node.config import RewardParams

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class RewardTerms:
    """The reward's parts for one decision step; ``total`` is their sum."""

    distance: float
    heading: float
    smoothness: float
    safety: float
    gate: float
    progress: float

    @property
    def total(self) -> float:
        """Sum of the terms."""
        return (
            self.distance + self.heading + self.smoothness + self.safety + self.gate + self.progress
        )


def shaping_potential(rel_pos_m: npt.ArrayLike, params: RewardParams) -> float:
    """Phi(s) = -progress_per_m * sqrt(dx^2 + (w dy)^2 + (w dz)^2) for (dx, dy, dz) [m]."""
    dx, dy, dz = (float(v) for v in np.asarray(rel_pos_m, dtype=np.float64).reshape(3))
    w = params.progress_cross_weight
    return -params.progress_per_m * math.sqrt(dx * dx + (w * dy) ** 2 + (w * dz) ** 2)


def reward_terms(
    rel_pos_m: npt.ArrayLike,
    previous_rel_pos_m: npt.ArrayLike,
    heading_error_rad: float,
    action: npt.ArrayLike,
    previous_action: npt.ArrayLike,
    outcome: Outcome,
    params: RewardParams,
) -> RewardTerms:
    """Evaluate each term of R_t for one step.

    ``rel_pos_m`` (3,) is the probe minus the drogue after the step, ``previous_rel_pos_m``
    before it (tanker frame) [m]; ``action``/``previous_action`` the normalised actions (3,);
    ``outcome`` how the step ended (a safety failure adds ``r_safe``, the gate ``gate_bonus``).
    """
    delta = np.asarray(action, dtype=np.float64) - np.asarray(previous_action, dtype=np.float64)
    safety = params.r_safe if outcome.is_safety_failure else 0.0
    gate = params.gate_bonus if outcome is Outcome.GATE else 0.0
    distance = float(np.linalg.norm(np.asarray(rel_pos_m, dtype=np.float64)))
    progress = params.shaping_gamma * shaping_potential(rel_pos_m, params) - shaping_potential(
        previous_rel_pos_m, params
    )
    return RewardTerms(
        distance=-params.c1_per_m * distance,
        heading=params.c2 * math.exp(-params.c3_per_rad * abs(float(heading_error_rad))),
        smoothness=-params.c4 * float(np.linalg.norm(delta)),
        safety=safety,
        gate=gate,
        progress=progress,
    )
