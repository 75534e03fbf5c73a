"""Actuator limits and the saturation count of DESIGN §5, shared by every baseline controller.

The baselines return what they *ask for* (``ControlOutput.command`` may exceed the limits); the
actuators (JSBSim's surface and engine models) clip. A tick counts as saturated when the request
exceeds a magnitude limit (surfaces outside +-25 deg, throttle outside 0..1; paper Table 1) or a
rate limit: a surface request that moves more than 60 deg/s times the control period away from
the previous request *as the actuator could follow it* (the previous request clipped to the
magnitude limits). The rate test uses the previous clipped request, not the measured surface
position, so that the count depends on the controller only and not on the actuator's lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.constants import SURFACE_LIMIT_RAD, SURFACE_RATE_LIMIT_RADPS
from refuel_core.params import ParameterError, param
from refuel_core.records import ActuatorCommand

FloatArray = npt.NDArray[np.float64]

#: Throttle range [-] (DESIGN §3: throttle 0..1).
THROTTLE_MIN = 0.0
THROTTLE_MAX = 1.0
#: Relative slack on the rate test so that a request exactly at the limit, after float round-off,
#: is not counted (1e-9 of the per-tick step, far below any physical meaning).
RATE_TEST_RELATIVE_SLACK = 1e-9


@dataclass(frozen=True)
class ActuatorLimitParams:
    """Magnitude and rate limits the saturation count is measured against (paper Table 1)."""

    surface_limit_rad: float = param(
        SURFACE_LIMIT_RAD, "surface deflection limit, symmetric [rad] (+-25 deg, paper Table 1)",
        low=1e-3, high=math.pi / 2.0,
    )
    surface_rate_limit_radps: float = param(
        SURFACE_RATE_LIMIT_RADPS, "surface rate limit [rad/s] (60 deg/s, paper Table 1)",
        low=1e-3, high=100.0,
    )

    def __post_init__(self) -> None:
        for name in ("surface_limit_rad", "surface_rate_limit_radps"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f"must be positive and finite, got {value!r}")

    @property
    def lower(self) -> FloatArray:
        """Lower bounds (4,) of [elevator, aileron, rudder, throttle]."""
        s = self.surface_limit_rad
        return np.array([-s, -s, -s, THROTTLE_MIN])

    @property
    def upper(self) -> FloatArray:
        """Upper bounds (4,) of [elevator, aileron, rudder, throttle]."""
        s = self.surface_limit_rad
        return np.array([s, s, s, THROTTLE_MAX])

    def clip(self, u: FloatArray) -> FloatArray:
        """The request (4,) clipped to the magnitude limits (what a saturating actuator aims at)."""
        return np.clip(u, self.lower, self.upper)


class SaturationMonitor:
    """Per-tick saturation test (magnitude or rate) with the previous request as its state.

    ``dt_s`` is the control period [s]. :meth:`reset` starts from a command (4,) the actuators are
    known to hold (e.g. the measured surfaces at handover).
    """

    def __init__(self, limits: ActuatorLimitParams, dt_s: float) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be positive and finite, got {dt_s!r}")
        self.limits = limits
        self.dt_s = dt_s
        # The bounds once, not two new arrays per test (the tests run every control period).
        self._lower = limits.lower
        self._upper = limits.upper
        self._max_step_rad = limits.surface_rate_limit_radps * dt_s
        self._prev: FloatArray | None = None
        self.ticks = 0
        self.saturated_ticks = 0

    def reset(self, held: ActuatorCommand | None) -> None:
        """Forget the history; ``held`` (if given) is the command the actuators hold now."""
        self._prev = None if held is None else self.limits.clip(held.as_array())
        self.ticks = 0
        self.saturated_ticks = 0

    def magnitude_exceeded(self, u: FloatArray) -> bool:
        """True when any component of ``u`` (4,) lies outside its magnitude limit."""
        return bool((u < self._lower).any() or (u > self._upper).any())

    def rate_exceeded(self, u: FloatArray) -> bool:
        """True when a surface request moves farther than one rate-limited step from the previous
        clipped request (False on the first tick after a reset without a held command)."""
        if self._prev is None:
            return False
        step = np.abs(u[:3] - self._prev[:3])
        return bool((step > self._max_step_rad * (1.0 + RATE_TEST_RELATIVE_SLACK)).any())

    def update(self, command: ActuatorCommand) -> bool:
        """Test one request, remember it, count it; returns True when it saturates."""
        u = command.as_array()
        saturated = self.magnitude_exceeded(u) or self.rate_exceeded(u)
        self._prev = np.clip(u, self._lower, self._upper)
        self.ticks += 1
        self.saturated_ticks += int(saturated)
        return saturated

    @property
    def rate(self) -> float:
        """Share of counted ticks that saturated (0 before any tick)."""
        return self.saturated_ticks / self.ticks if self.ticks else 0.0
