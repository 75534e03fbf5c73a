"""The rendezvous target: the drogue low-passed, so that the rendezvous ignores the hose's swing.

Why: the drogue swings at the hose's first modes (0.22 Hz lateral, 0.31 Hz vertical, about
0.8 m sigma and up to 3 m/s in the paper scenario; ``refuel_drogue_node`` README). From 50 m
out, a guidance law that steers on the instantaneous drogue chases that swing: its climb-rate
loop reads the drogue's vertical velocity as its own error, the receiver heaves by several
metres and leaves the corridor (environment v4: most failures were ceiling exits). The last
10 m, where the swing matters, belong to the AMPC, which predicts the drogue itself. The
rendezvous therefore steers on a low-passed target; the gate, the corridor and the collision
envelope are still checked against the true drogue.

Filter (per update, dt = t_k - t_{k-1}, a = dt / (tau + dt), the backward-Euler first-order
low-pass with time constant tau):

    v_f <- v_f + a (v - v_f)
    p_pred = p_f + v_f dt
    p_f <- p_pred + a (p - p_pred)

The position is predicted with the filtered velocity before it is blended, so a drogue moving
at constant velocity (120 m/s with the tanker, in NED) is followed without lag; only the
deviations from it are low-passed. In continuous time the deviation passes through
(1 + 2 tau s) / (1 + tau s)^2: with tau = 1.5 s and 0.2 s updates the gain is 0.74 at the
0.22 Hz lateral mode and 0.37 at 0.5 Hz, and the swing's velocity, which the climb-rate loop
reads, is cut more (the velocity alone goes through 1 / (1 + tau s): 0.44 at 0.22 Hz).
No tanker track is needed, so the same filter runs in the environment and on
``/drogue_pose`` in the node. ``time_constant_s = 0`` passes the drogue
through unchanged (the v4 observation).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from refuel_core.records import DrogueState


class DrogueTargetFilter:
    """Low-passed drogue position and velocity (module docstring); time constant tau [s] >= 0."""

    def __init__(self, time_constant_s: float) -> None:
        if not (math.isfinite(time_constant_s) and time_constant_s >= 0.0):
            raise ValueError(
                f"DrogueTargetFilter: time_constant_s must be finite and >= 0, "
                f"got {time_constant_s!r}"
            )
        self.time_constant_s = float(time_constant_s)
        self._estimate: DrogueState | None = None

    @property
    def estimate(self) -> DrogueState | None:
        """The current target (None before :meth:`reset`)."""
        return self._estimate

    def clear(self) -> None:
        """Forget the estimate; the next :meth:`update` starts afresh from its record."""
        self._estimate = None

    def reset(self, drogue: DrogueState) -> DrogueState:
        """Start the estimate at ``drogue`` (a finite record); returns it."""
        if not drogue.is_finite():
            raise ValueError("DrogueTargetFilter.reset: the drogue state must be finite")
        self._estimate = dataclasses.replace(
            drogue,
            pos_ned_m=np.array(drogue.pos_ned_m, dtype=np.float64),
            vel_ned_mps=np.array(drogue.vel_ned_mps, dtype=np.float64),
        )
        return self._estimate

    def update(self, drogue: DrogueState) -> DrogueState:
        """Blend in ``drogue`` and return the target. A non-finite record, or one not later
        than the last, leaves the estimate unchanged (the caller counts the rejection); the
        first call after construction resets."""
        if self._estimate is None:
            return self.reset(drogue)
        est = self._estimate
        dt = float(drogue.t_s) - float(est.t_s)
        if not drogue.is_finite() or not dt > 0.0:
            return est
        if self.time_constant_s == 0.0:
            return self.reset(drogue)
        a = dt / (self.time_constant_s + dt)
        vel = est.vel_ned_mps + a * (np.asarray(drogue.vel_ned_mps, np.float64) - est.vel_ned_mps)
        predicted = est.pos_ned_m + vel * dt
        pos = predicted + a * (np.asarray(drogue.pos_ned_m, np.float64) - predicted)
        self._estimate = dataclasses.replace(drogue, pos_ned_m=pos, vel_ned_mps=vel)
        return self._estimate
