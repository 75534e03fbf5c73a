"""The time series of one run, as the in-process runner and a recorded bag both give it.

A typed record shared by the mission (which produces it), the evaluation (which scores it) and
the studies; it holds no logic beyond counting the controller's own commands.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: ``source`` of the commands the mode switch issues itself during a breakaway.
BREAKAWAY_SOURCE = "breakaway"


@dataclass(frozen=True)
class RunTrace:
    """Time series of one run. t_s (T,); rel_tanker_m (T, 3); pitch_rad (T,);
    command_t_s (C,); surfaces_cmd_rad (C, 3) commanded (elevator, aileron, rudder);
    controller_commands: how many of the C commands (the first ones) a controller issued before
    the mode switch's own breakaway commands took over (saturation counts only those)."""

    t_s: FloatArray
    rel_tanker_m: FloatArray
    pitch_rad: FloatArray
    command_t_s: FloatArray
    surfaces_cmd_rad: FloatArray
    contact: bool
    crossed: bool
    miss_distance_m: float
    closure_speed_mps: float
    breakaway: bool
    breakaway_reason: str
    crossing_t_s: float
    controller_commands: int = -1

    def n_controller_commands(self) -> int:
        """Commands issued by a controller (all of them when not recorded)."""
        n = len(self.surfaces_cmd_rad)
        return n if self.controller_commands < 0 else min(self.controller_commands, n)
