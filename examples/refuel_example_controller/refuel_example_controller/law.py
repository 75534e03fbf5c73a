"""A proportional docking law on the probe-to-drogue error, as a refuel plug-in controller.

Errors are taken in the tanker frame (X forward, Y left, Z up, :func:`refuel_core.frames.
ned_to_tanker`), e = probe tip - drogue [m], de = receiver velocity - drogue velocity [m/s]::

    X:  closure_ref = clip(-k_x e_x, 0, v_max)          throttle = t_0 + k_t (closure_ref + de_x)
    Z:  theta_ref = theta_0 - clip(k_z e_z + k_dz de_z)  elevator = d_e0 - k_th (theta_ref - theta)
                                                                          + k_q q
    Y:  phi_ref = clip(k_y e_y + k_dy de_y)              aileron = d_a0 - k_ph (phi_ref - phi)
                                                                          + k_p p
    yaw: rudder = d_r0 + k_r (r - g/V sin(phi) cos(theta))        (yaw damper about a coordinated
                                                                    turn)

The trim (t_0, theta_0, d_e0, d_a0, d_r0) is what the receiver holds when the controller is
reset at handover, so no trim table is needed. Signs follow :mod:`refuel_core.records`: positive
elevator pitches nose down, positive aileron rolls left, positive rudder yaws nose left; a probe
left of the drogue (e_y > 0) banks right (y'' ~ -g phi in a left-positive frame).

Every command is clipped to the paper's actuator limits (±25 deg, 60 deg/s, throttle 0..1) and
``saturated`` reports a request beyond them. A non-finite input yields ``INVALID_INPUT`` and the
last good command; the law never raises from :meth:`~ProportionalDockingController.step`.

It is deliberately simple (no integrators, no closure profile): an example of the interface, not
a controller to fly a real approach with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from refuel_core.constants import (
    G0_MPS2,
    SURFACE_LIMIT_RAD,
    SURFACE_RATE_LIMIT_RADPS,
)
from refuel_core.frames import ned_to_tanker
from refuel_core.records import (
    NEUTRAL_COMMAND,
    ActuatorCommand,
    AircraftState,
    ControllerStatus,
    ControlOutput,
    DrogueState,
)
from refuel_core.scenario import ScenarioParams

#: The controller's name: its graph topic ``/example_p/actuator_cmd`` and its label in reports.
CONTROLLER_NAME = "example_p"
#: Throttle range [-].
THROTTLE_MIN = 0.0
THROTTLE_MAX = 1.0
#: Airspeed below which the coordinated-turn yaw rate is not computed [m/s] (avoids 1/V blow-up).
MIN_AIRSPEED_MPS = 10.0


@dataclass(frozen=True)
class ProportionalGains:
    """Gains and limits of the law (units in brackets)."""

    #: Commanded closure speed per metre of X gap [1/s], and its cap [m/s].
    closure_per_m: float = 0.2
    max_closure_mps: float = 1.0
    #: Throttle per m/s of closure-speed error [s/m].
    throttle_per_mps: float = 0.5
    #: Pitch offset per metre of Z error [rad/m] and per m/s of Z rate [rad s/m]; its cap [rad].
    pitch_per_m: float = 0.05
    pitch_per_mps: float = 0.04
    max_pitch_offset_rad: float = 0.1
    #: Elevator per radian of pitch error [-] and per rad/s of pitch rate [s].
    elevator_per_rad: float = 2.0
    elevator_per_radps: float = 0.3
    #: Bank per metre of Y error [rad/m] and per m/s of Y rate [rad s/m]; its cap [rad].
    bank_per_m: float = 0.04
    bank_per_mps: float = 0.08
    max_bank_rad: float = 0.3
    #: Aileron per radian of bank error [-] and per rad/s of roll rate [s].
    aileron_per_rad: float = 1.5
    aileron_per_radps: float = 0.3
    #: Rudder per rad/s of yaw rate beyond the coordinated turn's [s].
    rudder_per_radps: float = 0.5


def _clip(value: float, limit: float) -> float:
    return min(max(value, -limit), limit)


class ProportionalDockingController:
    """A :class:`refuel_core.records.Controller`: the law of the module docstring."""

    name = CONTROLLER_NAME

    def __init__(
        self,
        tanker_track_rad: float,
        control_period_s: float,
        gains: ProportionalGains | None = None,
    ) -> None:
        """``tanker_track_rad``: the tanker's ground track, clockwise from north [rad];
        ``control_period_s``: time between steps [s] (for the surface rate limit)."""
        if not (math.isfinite(control_period_s) and control_period_s > 0.0):
            raise ValueError(f"control_period_s = {control_period_s} must be positive")
        self.tanker_track_rad = tanker_track_rad
        self.control_period_s = control_period_s
        self.gains = gains if gains is not None else ProportionalGains()
        self._trim = NEUTRAL_COMMAND
        self._theta0_rad = 0.0
        self._last = NEUTRAL_COMMAND

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Take the surfaces, throttle and pitch the receiver holds now as the trim."""
        del drogue  # the law keeps no drogue state
        e, a, r = (float(v) for v in receiver.surfaces_rad)
        self._trim = ActuatorCommand(e, a, r, float(receiver.throttle))
        self._theta0_rad = float(receiver.euler_rad[1])
        self._last = self._trim

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        """One command from the measured states; INVALID_INPUT and the last command for bad
        numbers."""
        if not (receiver.is_finite() and drogue.is_finite()):
            return ControlOutput(self._last, ControllerStatus.INVALID_INPUT, detail="non-finite")
        request = self._law(receiver, drogue)
        command, saturated = self._limit(request)
        self._last = command
        return ControlOutput(command, ControllerStatus.OK, saturated=saturated)

    def _law(self, receiver: AircraftState, drogue: DrogueState) -> ActuatorCommand:
        g, trim = self.gains, self._trim
        err = ned_to_tanker(receiver.probe_tip_ned_m - drogue.pos_ned_m, self.tanker_track_rad)
        rate = ned_to_tanker(receiver.vel_ned_mps - drogue.vel_ned_mps, self.tanker_track_rad)
        phi, theta, _psi = (float(v) for v in receiver.euler_rad)
        p, q, r = (float(v) for v in receiver.rates_body_radps)

        closure_ref = min(max(-g.closure_per_m * err[0], 0.0), g.max_closure_mps)
        throttle = trim.throttle + g.throttle_per_mps * (closure_ref - rate[0])

        pitch_offset = _clip(g.pitch_per_m * err[2] + g.pitch_per_mps * rate[2],
                             g.max_pitch_offset_rad)
        theta_ref = self._theta0_rad - pitch_offset
        elevator = (trim.elevator_rad - g.elevator_per_rad * (theta_ref - theta)
                    + g.elevator_per_radps * q)

        phi_ref = _clip(g.bank_per_m * err[1] + g.bank_per_mps * rate[1], g.max_bank_rad)
        aileron = trim.aileron_rad - g.aileron_per_rad * (phi_ref - phi) + g.aileron_per_radps * p

        speed = max(float(receiver.airspeed_mps), MIN_AIRSPEED_MPS)
        r_turn = G0_MPS2 / speed * math.sin(phi) * math.cos(theta)
        rudder = trim.rudder_rad + g.rudder_per_radps * (r - r_turn)
        return ActuatorCommand(float(elevator), float(aileron), float(rudder), float(throttle))

    def _limit(self, request: ActuatorCommand) -> tuple[ActuatorCommand, bool]:
        """``request`` clipped to the surface magnitude and rate limits and the throttle range,
        and whether any limit was hit."""
        step_limit = SURFACE_RATE_LIMIT_RADPS * self.control_period_s
        wanted = request.as_array()
        previous = self._last.as_array()
        limited = wanted.copy()
        limited[:3] = np.clip(limited[:3], previous[:3] - step_limit, previous[:3] + step_limit)
        limited[:3] = np.clip(limited[:3], -SURFACE_LIMIT_RAD, SURFACE_LIMIT_RAD)
        limited[3] = min(max(limited[3], THROTTLE_MIN), THROTTLE_MAX)
        saturated = bool(np.any(np.abs(limited - wanted) > 0.0))
        return ActuatorCommand.from_array(limited), saturated


def make(scenario: ScenarioParams) -> ProportionalDockingController:
    """The entry point of ``refuel.controllers``: the law for ``scenario``'s tanker track and
    control period."""
    return ProportionalDockingController(scenario.tanker_track_rad, scenario.control_period_s)
