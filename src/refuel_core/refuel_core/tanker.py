"""Kinematic tanker: straight, level flight at constant true airspeed (DESIGN §3: kinematic is
fine).

The air mass is at rest in the NED frame (turbulence and wake are perturbations), so the tanker's
ground velocity equals its airspeed along its track.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from refuel_core.constants import FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M
from refuel_core.frames import tanker_to_ned

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TankerTrack:
    """Tanker flying along ``track_rad`` (clockwise from north) at ``airspeed_mps``.

    At t = 0 its reference point (the wing's aerodynamic centre on the centreline) is at
    north = east = 0 and altitude ``altitude_m``.
    """

    airspeed_mps: float = FLIGHT_AIRSPEED_MPS
    altitude_m: float = FLIGHT_ALTITUDE_M
    track_rad: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.airspeed_mps) and self.airspeed_mps > 0.0):
            raise ValueError(
                f"tanker airspeed_mps must be positive and finite, got {self.airspeed_mps!r}"
            )
        if not np.isfinite(self.altitude_m) or not np.isfinite(self.track_rad):
            raise ValueError("tanker altitude_m and track_rad must be finite")

    @property
    def velocity_ned_mps(self) -> FloatArray:
        """Ground velocity (3,) [m/s] in NED."""
        return np.array(
            [np.cos(self.track_rad), np.sin(self.track_rad), 0.0]
        ) * self.airspeed_mps

    def position_ned_m(self, t_s: float) -> FloatArray:
        """Reference point position (3,) [m] in NED at time ``t_s``."""
        return np.array([0.0, 0.0, -self.altitude_m]) + self.velocity_ned_mps * t_s

    def point_ned_m(self, offset_tanker_m: npt.ArrayLike, t_s: float) -> FloatArray:
        """World position (3,) of a point given in the tanker frame (X fwd, Y left, Z up) [m]."""
        return self.position_ned_m(t_s) + tanker_to_ned(offset_tanker_m, self.track_rad)
