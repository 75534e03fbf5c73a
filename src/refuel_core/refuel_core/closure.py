"""The planned closure profile of the docking phase, shared by the controllers and the metrics.

The probe tip's X relative to the drogue (tanker frame, X forward) starts where it is at the
handover, x0 (about -10 m), and advances at a closure speed that ramps from the initial closure
speed v0 (clipped to 0..V_c) to V_c at a constant acceleration a, then holds V_c through the
capture plane (DESIGN §5: "X against the planned closure profile"):

    v_ref(tau) = min(v_s + a tau, V_c),     v_s = clip(v0, 0, V_c),  tau = t - t0 >= 0
    x_ref(tau) = x0 + v_s min(tau, t_r) + a/2 min(tau, t_r)^2 + V_c max(tau - t_r, 0),
    t_r = (V_c - v_s) / a.

The AMPC's gated planner (:class:`refuel_ampc_node.reference.ClosurePlanner`) is this profile
with a hold while the radial error is large; the baselines track this profile itself; the
mission metrics (:mod:`refuel_evaluation.metrics`) measure every controller's X against it with
the planned values below.

Moved here from ``refuel_ampc_node.reference`` (which re-exports it) so that the evaluation and
the baselines need not import a controller package for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

#: Planned closure speed V_c of the docking phase [m/s]: the AMPC's shipped value
#: (``refuel_ampc_node`` config ``closure_speed_mps``; 0.3 m/s above the DESIGN §5 window's lower
#: end 0.5 m/s, leaving room below 1.5 m/s for the drogue's own fore-aft motion).
PLANNED_CLOSURE_SPEED_MPS = 0.8
#: Planned ramp of the closure speed [m/s^2]: the AMPC's shipped ``closure_accel_mps2``
#: (from rest, V_c is reached 1.6 s after the handover).
PLANNED_CLOSURE_ACCEL_MPS2 = 0.5


@dataclass(frozen=True)
class ClosureProfile:
    """X of the probe tip relative to the drogue [m] and its rate [m/s] as functions of time.

    ``t0_s`` start [s], ``x0_m`` X at the start [m], ``v0_mps`` initial closure speed [m/s]
    (clipped to 0..V_c), ``closure_speed_mps`` V_c [m/s], ``accel_mps2`` ramp [m/s^2].
    """

    t0_s: float
    x0_m: float
    v0_mps: float
    closure_speed_mps: float
    accel_mps2: float

    def __post_init__(self) -> None:
        for name in ("t0_s", "x0_m", "v0_mps", "closure_speed_mps", "accel_mps2"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"closure profile {name} must be finite")
        if self.closure_speed_mps <= 0.0 or self.accel_mps2 <= 0.0:
            raise ValueError("closure_speed_mps and accel_mps2 must be positive")

    @property
    def _v_start(self) -> float:
        return min(max(self.v0_mps, 0.0), self.closure_speed_mps)

    @property
    def ramp_end_s(self) -> float:
        """Time after t0 at which the profile reaches the closure speed [s]."""
        return (self.closure_speed_mps - self._v_start) / self.accel_mps2

    def velocity_mps(self, t_s: FloatArray) -> FloatArray:
        """dX_ref/dt at times ``t_s`` (any shape) [m/s]."""
        tau = np.clip(np.asarray(t_s, dtype=float) - self.t0_s, 0.0, None)
        return np.minimum(self._v_start + self.accel_mps2 * tau, self.closure_speed_mps)

    def position_m(self, t_s: FloatArray) -> FloatArray:
        """X_ref at times ``t_s`` (any shape) [m]."""
        tau = np.clip(np.asarray(t_s, dtype=float) - self.t0_s, 0.0, None)
        t_r = self.ramp_end_s
        v_s, a = self._v_start, self.accel_mps2
        ramp = v_s * np.minimum(tau, t_r) + 0.5 * a * np.minimum(tau, t_r) ** 2
        cruise = self.closure_speed_mps * np.maximum(tau - t_r, 0.0)
        return self.x0_m + ramp + cruise


__all__ = ["PLANNED_CLOSURE_ACCEL_MPS2", "PLANNED_CLOSURE_SPEED_MPS", "ClosureProfile"]
