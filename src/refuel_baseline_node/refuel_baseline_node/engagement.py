"""Bumpless engagement of a baseline behind the SAC rendezvous (a whole mission).

In a whole mission every controller computes every step from the start (so that the docking
controller's command stream is live at the handover; ``refuel_mission.inprocess.run_mission``
and the graph's ``ControllerHost``), and a controller is reset on its first valid inputs, 50 m
out. A baseline started there integrates a 50 m error through the rendezvous (its integrators
clamp at their limits) and anchors its closure profile 50 m out, so it hands the plant a
wound-up request at the handover (on tuning seeds: throttle at 0, the closure reference some
30 m behind the probe).

:class:`BumplessEngagement` gives a baseline what the AMPC does for itself (its
``restart_arm_range_m``): having been farther than ``restart_arm_range_m`` from the drogue it
**stands by**, and at its entry into ``handover_range_m`` it **restarts** from the state at that
tick and flies from there:

* standing by, the baseline computes nothing (its integrators stay as its reset left them, its
  filters and the drogue estimate are not advanced) and sends the command the plant is flying
  (the receiver's actual surfaces and throttle): a finite, plausible command, so a mode switch
  that hands over a tick before the baseline sees the range fall (a measured drogue is late
  and noisy, the switch judges the truth) flies on unchanged for that tick;
* restarting is the controller's own reset at that tick, exactly as a docking-phase run starts
  at 10 m: the outer integrators zero, the inner loops' integrators and the saturation
  monitor's rate test initialised from the surfaces and throttle the aircraft holds, the
  derivative filters and the drogue estimate (filter and predictor) started afresh, the
  closure profile anchored at the current offset and closure speed. The first command after
  the restart is the first command of a fresh docking start from that state (the unit tests
  check it to the bit).

The range is the probe tip's distance from the drogue as the controller sees it (the measured
drogue, before any drogue estimate), as the AMPC judges its own restart. ``restart_arm_range_m``
is the mode switch's hand-back range (handover plus hysteresis, 12 m), so a probe that fell
back past it, and flew behind the SAC again, is restarted at its next entry too.

Only in a whole mission: ``enabled`` is set by the mission (``refuel_mission.registry.
node_parameters``: true for a scenario of phase ``full``). A docking-phase run, in which the
baseline is the only controller and flies from its start whatever the range (the crosswind case
starts 16 m out), builds no gate at all and flies exactly as before.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from refuel_core.constants import HANDOVER_RANGE_M, MODE_SWITCH_HYSTERESIS_M
from refuel_core.controller_guard import fallback_command_of
from refuel_core.params import ParameterError, param
from refuel_core.records import (
    ActuatorCommand,
    AircraftState,
    Controller,
    ControllerStatus,
    ControlOutput,
    DrogueState,
)

#: Detail of a standby command (``ControlOutput.detail``).
STANDBY_DETAIL = "standby: not engaged since beyond restart_arm_range_m"


@dataclass(frozen=True)
class EngagementParams:
    """Engagement behind a rendezvous controller (YAML group ``engagement``)."""

    enabled: bool = param(
        False, "stand by while far and restart at the handover range (set by the mission: "
        "true in a whole mission, false for the docking phase alone)")
    handover_range_m: float = param(
        HANDOVER_RANGE_M, "probe-drogue range at whose entry the baseline restarts [m] (the "
        "mode switch's handover range)", low=0.5, high=1000.0)
    restart_arm_range_m: float = param(
        HANDOVER_RANGE_M + MODE_SWITCH_HYSTERESIS_M, "beyond this range the baseline stands by "
        "until its next entry into handover_range_m [m] (the mode switch's hand-back range)",
        low=0.5, high=1000.0)

    def __post_init__(self) -> None:
        for name in ("handover_range_m", "restart_arm_range_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f"must be positive and finite, got {value!r}")
        if self.restart_arm_range_m < self.handover_range_m:
            raise ParameterError("restart_arm_range_m", "must be >= handover_range_m")


class EngagementState(enum.Enum):
    """Where the gate stands after a tick."""

    #: Flying: the wrapped controller computes the command.
    ENGAGED = "engaged"
    #: Beyond the arm range since the last (re)start: the plant's own command is sent.
    STANDBY = "standby"


def probe_range_m(receiver: AircraftState, drogue: DrogueState) -> float:
    """Distance [m] of the probe tip from the drogue."""
    return float(np.linalg.norm(receiver.probe_tip_ned_m - drogue.pos_ned_m))


def plant_command(receiver: AircraftState) -> ActuatorCommand:
    """The command the plant is flying now: its actual surfaces and its throttle."""
    elevator, aileron, rudder = (float(s) for s in receiver.surfaces_rad)
    return ActuatorCommand(elevator, aileron, rudder, float(receiver.throttle))


class BumplessEngagement:
    """``inner`` standing by while far and restarted at the handover range (module docstring).

    Keeps ``inner``'s name (its topic and reports) and fallback command. A non-finite input goes
    to ``inner`` unchanged, which answers it as it always does (INVALID_INPUT).
    """

    def __init__(self, inner: Controller, params: EngagementParams) -> None:
        self.inner = inner
        self.params = params
        self.name = inner.name
        self.state = EngagementState.ENGAGED
        #: Restarts at the entry into the handover range in this run.
        self.restarts = 0

    @property
    def fallback_command(self) -> ActuatorCommand:
        """The inner controller's command before its first finite one."""
        return fallback_command_of(self.inner)

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Start a run: the inner controller from these states; engaged until the range first
        exceeds the arm range."""
        self.state = EngagementState.ENGAGED
        self.restarts = 0
        self.inner.reset(receiver, drogue)

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        """One tick: the plant's command while standing by, else the inner controller's (after
        a restart at the entry into the handover range)."""
        if not (receiver.is_finite() and drogue.is_finite()):
            return self.inner.step(receiver, drogue)
        range_m = probe_range_m(receiver, drogue)
        if range_m > self.params.restart_arm_range_m:
            self.state = EngagementState.STANDBY
        elif self.state is EngagementState.STANDBY and range_m <= self.params.handover_range_m:
            self.restarts += 1
            self.state = EngagementState.ENGAGED
            self.inner.reset(receiver, drogue)
        if self.state is EngagementState.STANDBY:
            return ControlOutput(plant_command(receiver), ControllerStatus.OK, False,
                                 STANDBY_DETAIL)
        return self.inner.step(receiver, drogue)


__all__ = [
    "BumplessEngagement",
    "EngagementParams",
    "EngagementState",
    "plant_command",
    "probe_range_m",
]
