"""Conventional cascaded PID docking controller (the paper's "Conventional PID", §5.3 Table 2).

Structure (tanker frame X fwd, Y left, Z up; error e = probe tip - reference, see
:mod:`refuel_baseline_node.reference`; surface signs as :mod:`refuel_core.records`)::

    X:  throttle        = PID_x(-e_x, -de_x)                                 0..1
    Z:  dtheta_cmd      = PID_z(-e_z, -de_z)                 |dtheta_cmd| <= max_pitch_offset
        theta_cmd       = theta_0 + dtheta_cmd
        -elevator       = PID_theta(theta_cmd - theta, -q)                    +-25 deg
    Y:  phi_cmd         = PID_y(e_y, de_y)                   |phi_cmd| <= max_bank
        -aileron        = PID_phi(phi_cmd - phi, -p)                          +-25 deg
    yaw: -rudder        = PID_beta(beta, -(r - r_turn)),  r_turn = g/V sin(phi) cos(theta)

Signs: a probe above its reference (e_z > 0) asks for nose down; a probe left of it (e_y > 0)
asks for a right bank (phi > 0), since y'' ~ -g phi in a left-positive frame; positive elevator
pitches nose down, positive aileron rolls left and positive rudder yaws nose left (JSBSim), hence
the minus signs on the surface outputs. The derivative terms use measured rates (error rates,
body rates) rather than differentiated errors, so a step in the reference gives no derivative
kick; each is low-passed with ``derivative_tau_s``. The yaw loop is a yaw damper about the
coordinated-turn rate r_turn with sideslip feedback.

Integrators (as usually implemented): each loop integrates ki * e (not e) so that scheduled gains
(fuzzy PID) do not bump the output. At :meth:`PidController.reset` the integrators of the
innermost loops are set to the surfaces and throttle the aircraft holds at handover and theta_0
to its pitch (bumpless transfer), so trim comes from the aircraft, not from a table.

Anti-windup (:class:`AntiWindup`), selectable per controller, default ``clamping``:

* ``off``: the integrator integrates whatever the actuators do (the textbook windup the paper
  describes for its fuzzy PID in §5.3.2);
* ``clamping`` (conditional integration; Åström & Hägglund, *Advanced PID Control*, ISA 2006,
  §3.5): no integration while the loop's output is beyond its limit and the error pushes it
  further, or while the loop it commands is saturated; the integrator is also bounded to the
  output range;
* ``back_calculation`` (same source): dI/dt = ki e + (u_clipped - u) / T_t with tracking time
  T_t = sqrt(T_i T_d) (T_i = kp/ki, T_d = kd/kp; T_t = T_i when kd = 0), or the stated
  ``tracking_time_s`` when positive.

The returned surfaces are what the loops ask for, not clipped (DESIGN §5): the actuators clip,
and the saturation rate counts requests beyond the limits. The throttle is sent within the
engine's range 0..1 (the X loop's own clip; the saturation flag still counts the request): a
throttle request outside it means nothing more to the engine, and far outside it (-1.01 seen
after windup) the mode switch would refuse it as implausible and break away.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt
from refuel_core.constants import G0_MPS2
from refuel_core.params import ParameterError, param
from refuel_core.records import (
    NEUTRAL_COMMAND,
    ActuatorCommand,
    AircraftState,
    ControllerStatus,
    ControlOutput,
    DrogueState,
)

from refuel_baseline_node.limits import ActuatorLimitParams, SaturationMonitor
from refuel_baseline_node.reference import DockingReference, ReferenceParams, TrackingError

FloatArray = npt.NDArray[np.float64]

#: Axis order of the outer position loops and of every gain-scale array: X, Y, Z (tanker frame).
AXES = ("x", "y", "z")
#: Gain order within a loop and in a gain-scale array: kp, ki, kd.
GAIN_NAMES = ("kp", "ki", "kd")
#: Default control period [s]: the 50 Hz lockstep period of the graph (DESIGN §4).
DEFAULT_DT_S = 0.02
#: Airspeed below which the coordinated-turn rate is not computed [m/s] (guard against a
#: division by a near-zero airspeed in a bad state; any flying receiver is far above it).
MIN_AIRSPEED_FOR_TURN_MPS = 10.0


class AntiWindup(enum.Enum):
    """How an integrator behaves while its loop saturates (see module docstring)."""

    OFF = "off"
    CLAMPING = "clamping"
    BACK_CALCULATION = "back_calculation"


@dataclass(frozen=True)
class LoopGains:
    """Gains of one loop: u = kp e + ki int(e) + kd de/dt, units per loop (see PidParams)."""

    kp: float = param(0.0, "proportional gain", low=0.0, high=1e4)
    ki: float = param(0.0, "integral gain", low=0.0, high=1e4)
    kd: float = param(0.0, "derivative gain", low=0.0, high=1e4)

    def __post_init__(self) -> None:
        for name in GAIN_NAMES:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(name, f"must be finite and >= 0, got {value!r}")

    def as_array(self) -> FloatArray:
        """(3,) [kp, ki, kd]."""
        return np.array([self.kp, self.ki, self.kd])


@dataclass(frozen=True)
class PidLoopStep:
    """One loop tick: ``output`` the unclipped request, ``clipped`` it within the loop's limits,
    ``saturated`` whether they differ."""

    output: float
    clipped: float
    saturated: bool


class PidLoop:
    """One PID loop with a selectable anti-windup (see module docstring).

    ``out_min``/``out_max`` are the limits the loop's output is clipped to downstream (used by the
    anti-windup and the saturation flag); ``dt_s`` [s] the period; ``derivative_tau_s`` [s] the
    first-order low-pass on the derivative input (0: none); ``tracking_time_s`` [s] the
    back-calculation time (0: the sqrt(T_i T_d) rule).
    """

    def __init__(self, out_min: float, out_max: float, anti_windup: AntiWindup, dt_s: float,
                 derivative_tau_s: float = 0.0, tracking_time_s: float = 0.0) -> None:
        if not (math.isfinite(out_min) and math.isfinite(out_max) and out_min < out_max):
            raise ValueError(
                f"PID loop limits must be finite with min < max, got {out_min}, {out_max}")
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"PID loop dt_s must be positive, got {dt_s!r}")
        if not (math.isfinite(derivative_tau_s) and derivative_tau_s >= 0.0):
            raise ValueError(f"derivative_tau_s must be >= 0, got {derivative_tau_s!r}")
        if not (math.isfinite(tracking_time_s) and tracking_time_s >= 0.0):
            raise ValueError(f"tracking_time_s must be >= 0, got {tracking_time_s!r}")
        self.out_min = float(out_min)
        self.out_max = float(out_max)
        self.anti_windup = anti_windup
        self.dt_s = float(dt_s)
        self.tracking_time_s = float(tracking_time_s)
        # Exact discretisation of the low-pass for a held input: y+ = a y + (1 - a) x.
        self._alpha = math.exp(-dt_s / derivative_tau_s) if derivative_tau_s > 0.0 else 0.0
        self.integrator = 0.0
        self._rate_f: float | None = None

    def reset(self, integrator: float = 0.0) -> None:
        """Set the integrator (units of the output) and forget the derivative filter."""
        self.integrator = float(integrator)
        self._rate_f = None

    def _tracking_time(self, kp: float, ki: float, kd: float) -> float:
        if self.tracking_time_s > 0.0:
            return self.tracking_time_s
        t_i = kp / ki if kp > 0.0 else self.dt_s
        if kd > 0.0 and kp > 0.0:
            return max(math.sqrt(t_i * kd / kp), self.dt_s)
        return max(t_i, self.dt_s)

    def step(self, error: float, error_rate: float, kp: float, ki: float, kd: float,
             feedforward: float = 0.0, freeze: bool = False) -> PidLoopStep:
        """One tick: u = ff + kp e + I + kd filt(de); then advance I (forward Euler).

        ``freeze`` asks a clamping integrator to hold (the loop downstream is saturated).
        """
        if self._rate_f is None:
            self._rate_f = float(error_rate)
        else:
            self._rate_f = self._alpha * self._rate_f + (1.0 - self._alpha) * float(error_rate)
        u = feedforward + kp * error + self.integrator + kd * self._rate_f
        clipped = min(max(u, self.out_min), self.out_max)
        saturated = clipped != u
        increment = ki * error * self.dt_s
        if self.anti_windup is AntiWindup.OFF:
            self.integrator += increment
        elif self.anti_windup is AntiWindup.CLAMPING:
            pushing_out = (u > self.out_max and increment > 0.0) or (
                u < self.out_min and increment < 0.0
            )
            if not (freeze or pushing_out):
                self.integrator += increment
            self.integrator = min(max(self.integrator, self.out_min), self.out_max)
        elif ki > 0.0:
            t_t = self._tracking_time(kp, ki, kd)
            self.integrator += increment + (clipped - u) * self.dt_s / t_t
        else:
            self.integrator += increment
        return PidLoopStep(u, clipped, saturated)


@dataclass(frozen=True)
class PidGainsParams:
    """Gains of the cascade (YAML group ``pid``/``fuzzy_pid``: ``gains``). Units:
    x_throttle [1/m, 1/(m s), s/m]; z_pitch and y_roll [rad/m, rad/(m s), rad s/m];
    pitch_elevator and roll_aileron [rad/rad, rad/(rad s), rad s/rad]; yaw_rudder acts on beta
    [rad/rad, rad/(rad s)] with kd on the yaw-rate error [rad s/rad]."""

    x_throttle: LoopGains = param(LoopGains(0.08, 0.01, 0.35), "X error -> throttle")
    z_pitch: LoopGains = param(LoopGains(0.02, 0.002, 0.04), "Z error -> pitch offset")
    y_roll: LoopGains = param(LoopGains(0.04, 0.002, 0.08), "Y error -> bank angle")
    pitch_elevator: LoopGains = param(LoopGains(2.0, 1.0, 0.4), "pitch error -> elevator")
    roll_aileron: LoopGains = param(LoopGains(1.5, 0.5, 0.3), "roll error -> aileron")
    yaw_rudder: LoopGains = param(LoopGains(1.0, 0.2, 0.5), "sideslip, yaw rate -> rudder")

    def outer(self) -> tuple[LoopGains, LoopGains, LoopGains]:
        """The outer position loops in AXES order (X, Y, Z)."""
        return (self.x_throttle, self.y_roll, self.z_pitch)


@dataclass(frozen=True)
class PidParams:
    """Conventional cascaded PID (YAML group ``pid``)."""

    dt_s: float = param(DEFAULT_DT_S, "control period [s]", low=1e-4, high=1.0)
    anti_windup: AntiWindup = param(AntiWindup.CLAMPING, "off | clamping | back_calculation")
    tracking_time_s: float = param(0.0, "back-calculation tracking time T_t [s] (0: sqrt(Ti Td))",
                                   low=0.0, high=100.0)
    derivative_tau_s: float = param(0.05, "low-pass on every derivative input [s]", low=0.0,
                                    high=10.0)
    max_pitch_offset_rad: float = param(0.15, "limit of the pitch command about theta_0 [rad]",
                                        low=0.01, high=0.6)
    max_bank_rad: float = param(0.35, "limit of the bank command [rad]", low=0.01, high=1.0)
    gains: PidGainsParams = param(PidGainsParams(), "loop gains")
    reference: ReferenceParams = param(ReferenceParams(), "closure profile and tanker frame")
    limits: ActuatorLimitParams = param(ActuatorLimitParams(), "limits for the saturation count")

    def __post_init__(self) -> None:
        for name in ("dt_s", "tracking_time_s", "derivative_tau_s", "max_pitch_offset_rad",
                     "max_bank_rad"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(name, "must be finite")
        if self.dt_s <= 0.0:
            raise ParameterError("dt_s", "must be positive")
        if not isinstance(self.anti_windup, AntiWindup):
            raise ParameterError("anti_windup", f"expected AntiWindup, got {self.anti_windup!r}")


class GainScheduler(Protocol):
    """Scales the outer loops' gains each tick (the fuzzy PID's hook)."""

    def reset(self) -> None:
        """Forget any internal state before a run."""
        ...

    def scales(self, err: TrackingError) -> FloatArray:
        """Multipliers (3, 3) on [kp, ki, kd] (columns) of the X, Y, Z loops (rows)."""
        ...


class FixedGains:
    """The conventional PID: every scale is one."""

    def reset(self) -> None:
        """Nothing to forget."""

    def scales(self, err: TrackingError) -> FloatArray:
        """Ones (3, 3)."""
        return np.ones((3, 3))


def _safe_command(previous: ActuatorCommand | None) -> ActuatorCommand:
    """Held command for a bad tick: the last good request (clipped by the caller), else
    :data:`~refuel_core.records.NEUTRAL_COMMAND`."""
    return previous if previous is not None else NEUTRAL_COMMAND


class PidController:
    """Cascaded PID docking controller; a :class:`refuel_core.records.Controller`.

    ``scheduler`` scales the outer gains each tick (``FixedGains`` for the conventional PID, the
    fuzzy scheduler for ``fuzzy_pid``); ``name`` is the report/topic name.
    """

    def __init__(self, params: PidParams, scheduler: GainScheduler | None = None,
                 name: str = "pid") -> None:
        self.params = params
        self.name = name
        self.scheduler: GainScheduler = scheduler if scheduler is not None else FixedGains()
        self.reference = DockingReference(params.reference)
        self.monitor = SaturationMonitor(params.limits, params.dt_s)
        dt, aw = params.dt_s, params.anti_windup
        tau, tt = params.derivative_tau_s, params.tracking_time_s
        s = params.limits.surface_limit_rad
        self.loop_x = PidLoop(0.0, 1.0, aw, dt, tau, tt)
        self.loop_y = PidLoop(-params.max_bank_rad, params.max_bank_rad, aw, dt, tau, tt)
        self.loop_z = PidLoop(-params.max_pitch_offset_rad, params.max_pitch_offset_rad, aw, dt,
                              tau, tt)
        self.loop_pitch = PidLoop(-s, s, aw, dt, tau, tt)
        self.loop_roll = PidLoop(-s, s, aw, dt, tau, tt)
        self.loop_yaw = PidLoop(-s, s, aw, dt, tau, tt)
        self._theta0_rad = 0.0
        self._last: ActuatorCommand | None = None
        self._inner_saturated = {"pitch": False, "roll": False}
        self.last_error: TrackingError | None = None
        self.last_scales: FloatArray = np.ones((3, 3))
        self.invalid_inputs = 0

    @property
    def loops(self) -> dict[str, PidLoop]:
        """Every loop by name (for inspection and tests)."""
        return {"x": self.loop_x, "y": self.loop_y, "z": self.loop_z, "pitch": self.loop_pitch,
                "roll": self.loop_roll, "yaw": self.loop_yaw}

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Bumpless start from the aircraft's current surfaces, throttle and pitch."""
        self.scheduler.reset()
        self.invalid_inputs = 0
        self._inner_saturated = {"pitch": False, "roll": False}
        self.last_error = None
        if not (receiver.is_finite() and drogue.is_finite()):
            # Nothing to anchor on: a neutral start; step() reports the bad input.
            for loop in self.loops.values():
                loop.reset()
            self._last = None
            self.monitor.reset(None)
            return
        self.reference.reset(receiver, drogue)
        elevator, aileron, rudder = (float(x) for x in receiver.surfaces_rad)
        self._theta0_rad = float(receiver.euler_rad[1])
        self.loop_x.reset(float(receiver.throttle))
        self.loop_y.reset(0.0)
        self.loop_z.reset(0.0)
        self.loop_pitch.reset(-elevator)
        self.loop_roll.reset(-aileron)
        self.loop_yaw.reset(-rudder)
        held = ActuatorCommand(elevator, aileron, rudder, float(receiver.throttle))
        self._last = held
        self.monitor.reset(held)

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        """One control tick (never raises for bad input)."""
        if not (receiver.is_finite() and drogue.is_finite()):
            self.invalid_inputs += 1
            held = _safe_command(self._last)
            return ControlOutput(held, ControllerStatus.INVALID_INPUT, False, "non-finite state")
        err = self.reference.error(receiver, drogue)
        self.last_error = err
        scales = np.asarray(self.scheduler.scales(err), dtype=float)
        if scales.shape != (3, 3) or not np.all(np.isfinite(scales)):
            scales = np.ones((3, 3))
        self.last_scales = scales
        gains = self.params.gains
        outer = [g.as_array() * scales[i] for i, g in enumerate(gains.outer())]
        e, de = err.error_m, err.error_rate_mps
        p_rate, q_rate, r_rate = (float(x) for x in receiver.rates_body_radps)
        phi, theta = float(receiver.euler_rad[0]), float(receiver.euler_rad[1])

        gx, gy, gz = outer
        thr = self.loop_x.step(-e[0], -de[0], gx[0], gx[1], gx[2])
        bank = self.loop_y.step(e[1], de[1], gy[0], gy[1], gy[2],
                                freeze=self._inner_saturated["roll"])
        dpitch = self.loop_z.step(-e[2], -de[2], gz[0], gz[1], gz[2],
                                  freeze=self._inner_saturated["pitch"])

        theta_cmd = self._theta0_rad + dpitch.clipped
        g_pe, g_ra, g_yr = gains.pitch_elevator, gains.roll_aileron, gains.yaw_rudder
        pitch = self.loop_pitch.step(theta_cmd - theta, -q_rate, g_pe.kp, g_pe.ki, g_pe.kd)
        roll = self.loop_roll.step(bank.clipped - phi, -p_rate, g_ra.kp, g_ra.ki, g_ra.kd)
        r_turn = 0.0
        if receiver.airspeed_mps > MIN_AIRSPEED_FOR_TURN_MPS:
            r_turn = G0_MPS2 / receiver.airspeed_mps * math.sin(phi) * math.cos(theta)
        yaw = self.loop_yaw.step(receiver.beta_rad, -(r_rate - r_turn), g_yr.kp, g_yr.ki, g_yr.kd)
        self._inner_saturated = {"pitch": pitch.saturated, "roll": roll.saturated}

        request = ActuatorCommand(-pitch.output, -roll.output, -yaw.output, thr.output)
        if not request.is_finite():
            held = _safe_command(self._last)
            return ControlOutput(held, ControllerStatus.INVALID_OUTPUT, False,
                                 "non-finite command")
        saturated = self.monitor.update(request)
        command = ActuatorCommand(request.elevator_rad, request.aileron_rad, request.rudder_rad,
                                  thr.clipped)
        self._last = ActuatorCommand.from_array(self.params.limits.clip(command.as_array()))
        return ControlOutput(command, ControllerStatus.OK, saturated)
