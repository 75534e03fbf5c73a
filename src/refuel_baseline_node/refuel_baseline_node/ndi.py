"""Nonlinear dynamic inversion (NDI) docking controller, with incremental NDI (INDI) as an option
(the paper's "NDI Control" baseline, §1 ref. [2] and §5.3).

The model inverted is the NumPy 6-DOF model the MPC linearises
(:class:`refuel_sim_node.rigid_body_model.RigidBodyModel`, built from the one parameter source
:data:`refuel_sim_node.aircraft_params.RECEIVER`), evaluated at the measured state and the
measured wind at the CG. The wake's rolling moment (its equivalent roll rate) is not known to the
controller; the integral terms and, with INDI, the measured angular acceleration absorb it.

Loops, slowest to fastest (time-scale separation; Snell, Enns and Garrard, "Nonlinear inversion
flight control for a supermaneuverable aircraft", JGCD 15(4), 1992)
------------------------------------------------------------------------------------------------
1. **Position, linear error dynamics** (tanker frame, per axis i = X, Y, Z; error e as in
   :mod:`refuel_baseline_node.reference`)::

       a_cmd,i = -(w_i^2 e_i + 2 zeta_i w_i de_i + k_i,i int(e_i)),   |a_cmd,i| <= a_max,i

   so that e'' + 2 zeta w e' + w^2 e = 0 (plus integral action) for the probe tip relative to
   its reference, given the acceleration. Rotated to NED.
2. **Acceleration -> attitude and thrust (kinematic inversion)**. With a_cur the model's
   inertial acceleration at the current state, da = a_cmd - a_cur in body axes:

   * thrust: T_des = T + m da_x; engine lag inverted, throttle = (T + tau_e k_T (T_des - T)) /
     T_max (the model's first-order lag T' = (T_max delta_t - T) / tau_e with T' = k_T (T_des -
     T));
   * normal acceleration by angle of attack: alpha_cmd = alpha + da_n / (d a_n / d alpha), with
     d a_n / d alpha = -V_a d(w_dot)/dw from the model's Jacobian (|alpha_cmd - alpha| limited);
   * lateral acceleration by bank (coordinated turn):
     phi_cmd = atan2(a_cmd,right, g - a_cmd,down), a_cmd,right along the heading's right
     horizontal.
3. **Attitude -> body rates** (first-order error dynamics): phi' = k_phi (phi_cmd - phi);
   alpha' = k_alpha (alpha_cmd - alpha); the sideslip is driven to zero,
   beta' = -k_beta beta. The demanded rates invert the kinematics with the model's own
   derivatives: p_des = p + (phi'_des - phi'_model), q_des = q + (alpha'_des - alpha'_model),
   r_des = r - (beta'_des - beta'_model) (d(beta')/dr = -1 to first order).
4. **Body rates -> surfaces (dynamic inversion of the moment equations)**::

       omega'_des = K_w (omega_des - omega) + I,   I' = K_wi (omega_des - omega), |I| bounded
       NDI:   delta = delta_0 + G^-1 (omega'_des - f_omega(x, delta_0))
       INDI:  delta = delta_meas + G^-1 (omega'_des - omega'_meas)

   with G = d(omega')/d(delta) (3, 3) from the model's Jacobian at the current state. The model
   is affine in the surfaces (all moments are linear in them), so NDI reproduces omega'_des on
   the model exactly (tested). INDI (Sieberling, Chu and Mulder, JGCD 33(6), 2010) replaces the
   model's f by the measured angular acceleration (body rates differentiated and low-passed with
   ``indi_filter_tau_s``) and the model's delta_0 by the measured surface positions, so only G
   comes from the model: less sensitive to the model's moment errors and to the wake.

The request is returned unclipped (DESIGN §5); the actuators clip. A singular G, a non-finite
model evaluation or a non-finite state yields a held command and a non-OK status, never an
exception.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.frames import dcm_body_to_ned, tanker_to_ned
from refuel_core.params import ParameterError, param
from refuel_core.records import (
    NEUTRAL_COMMAND,
    ActuatorCommand,
    AircraftState,
    ControllerStatus,
    ControlOutput,
    DrogueState,
)
from refuel_sim_node.rigid_body_model import RigidBodyModel, StateIndex

from refuel_baseline_node.limits import (
    THROTTLE_MAX,
    THROTTLE_MIN,
    ActuatorLimitParams,
    SaturationMonitor,
)
from refuel_baseline_node.pid import DEFAULT_DT_S, AntiWindup, PidLoop
from refuel_baseline_node.reference import (
    DockingReference,
    ReferenceParams,
    TrackingError,
    cross3,
)

FloatArray = npt.NDArray[np.float64]

#: Below this |det G| [(rad/s^2)^3 / rad^3] the surface-effectiveness matrix counts as singular:
#: at the flight condition det G is about 3e2 (roll -8.7, pitch -18.6, yaw -2.1 rad/s^2 per rad),
#: so 1e-6 only catches a broken evaluation.
SINGULAR_DET = 1e-6
#: Airspeed below which the inversion is not attempted [m/s] (the model divides by V).
MIN_AIRSPEED_MPS = 10.0


class InversionMode(enum.Enum):
    """Which inner-loop law: model-based NDI or incremental NDI."""

    NDI = "ndi"
    INDI = "indi"


@dataclass(frozen=True)
class NdiParams:
    """NDI controller (YAML group ``ndi``). Bandwidths in rad/s (1/s for first-order loops)."""

    dt_s: float = param(DEFAULT_DT_S, "control period [s]", low=1e-4, high=1.0)
    mode: InversionMode = param(InversionMode.NDI, "ndi | indi (inner rate loop)")
    position_omega_radps: tuple[float, ...] = param(
        [0.35, 0.6, 0.7], "natural frequency w of the X, Y, Z error dynamics [rad/s]",
        low=0.01, high=10.0)
    position_zeta: tuple[float, ...] = param(
        [0.9, 0.9, 0.9], "damping ratio zeta of the X, Y, Z error dynamics [-]", low=0.1, high=3.0)
    position_ki: tuple[float, ...] = param(
        [0.01, 0.03, 0.04], "integral gain of the X, Y, Z error dynamics [1/s^3]",
        low=0.0, high=10.0)
    max_accel_mps2: tuple[float, ...] = param(
        [1.5, 4.0, 4.0], "limit of the commanded X, Y, Z acceleration [m/s^2]", low=0.1, high=30.0)
    thrust_bandwidth_radps: float = param(2.0, "k_T of the thrust inversion [1/s]", low=0.05,
                                          high=50.0)
    max_delta_alpha_rad: float = param(0.07, "limit of alpha_cmd - alpha [rad]", low=0.005,
                                       high=0.3)
    max_bank_rad: float = param(0.5, "limit of the bank command [rad]", low=0.01, high=1.2)
    k_phi: float = param(2.5, "bank error dynamics [1/s]", low=0.05, high=50.0)
    k_alpha: float = param(3.0, "angle-of-attack error dynamics [1/s]", low=0.05, high=50.0)
    k_beta: float = param(2.0, "sideslip error dynamics [1/s]", low=0.0, high=50.0)
    rate_bandwidth_radps: tuple[float, ...] = param(
        [8.0, 8.0, 4.0], "K_w of the p, q, r rate loops [1/s]", low=0.1, high=100.0)
    rate_ki: tuple[float, ...] = param(
        [4.0, 2.0, 1.0], "K_wi of the p, q, r rate loops [1/s^2]", low=0.0, high=100.0)
    rate_integral_limit_radps2: float = param(
        3.0, "bound of the rate integrators' angular-acceleration share [rad/s^2]", low=0.0,
        high=100.0)
    indi_filter_tau_s: float = param(0.04, "low-pass on the differentiated rates (INDI) [s]",
                                     low=0.0, high=1.0)
    reference: ReferenceParams = param(ReferenceParams(), "closure profile and tanker frame")
    limits: ActuatorLimitParams = param(ActuatorLimitParams(), "limits for the saturation count")

    def __post_init__(self) -> None:
        for name in ("position_omega_radps", "position_zeta", "position_ki", "max_accel_mps2",
                     "rate_bandwidth_radps", "rate_ki"):
            values = getattr(self, name)
            if len(values) != 3:
                raise ParameterError(name, f"needs 3 values, got {len(values)}")
            if not all(math.isfinite(v) and v >= 0.0 for v in values):
                raise ParameterError(name, "values must be finite and >= 0")
        if not isinstance(self.mode, InversionMode):
            raise ParameterError("mode", f"expected InversionMode, got {self.mode!r}")
        if not (math.isfinite(self.dt_s) and self.dt_s > 0.0):
            raise ParameterError("dt_s", "must be positive and finite")


@dataclass(frozen=True)
class NdiInternals:
    """Intermediate commands of one tick (for plots and tests): accelerations NED (3,) [m/s^2],
    attitude and rate demands, the demanded angular acceleration (3,) [rad/s^2]."""

    accel_cmd_ned_mps2: FloatArray
    phi_cmd_rad: float
    alpha_cmd_rad: float
    rates_cmd_radps: FloatArray
    omega_dot_cmd_radps2: FloatArray


def rate_inversion(model: RigidBodyModel, x: FloatArray, u0: FloatArray, wind_ned_mps: FloatArray,
                   omega_dot_des: FloatArray) -> FloatArray | None:
    """Surfaces (3,) that give angular acceleration ``omega_dot_des`` (3,) [rad/s^2] on the model
    at state ``x`` (13,) with the other inputs of ``u0`` (4,); None when G is singular.

    The model is affine in the surfaces, so one Newton step from u0 is exact.
    """
    lin = model.linearize(x, u0, wind_ned_mps)
    g_mat = lin.b[StateIndex.P:StateIndex.R + 1, 0:3]
    if not np.all(np.isfinite(g_mat)) or abs(float(np.linalg.det(g_mat))) < SINGULAR_DET:
        return None
    f = lin.xdot[StateIndex.P:StateIndex.R + 1]
    return np.asarray(u0[0:3] + np.linalg.solve(g_mat, omega_dot_des - f), dtype=float)


class NdiController:
    """NDI / INDI docking controller; a :class:`refuel_core.records.Controller`."""

    def __init__(self, params: NdiParams, model: RigidBodyModel | None = None,
                 name: str = "ndi") -> None:
        self.params = params
        self.name = name
        self.model = model if model is not None else RigidBodyModel()
        self.reference = DockingReference(params.reference)
        self.monitor = SaturationMonitor(params.limits, params.dt_s)
        aircraft = self.model.aircraft
        self._mass_kg = aircraft.mass.mass_kg
        self._t_max_n = aircraft.propulsion.max_thrust_n
        self._tau_engine_s = aircraft.propulsion.time_constant_s
        dt = params.dt_s
        self._pos_loops = [
            PidLoop(-a, a, AntiWindup.CLAMPING, dt) for a in params.max_accel_mps2
        ]
        self._omega2 = np.asarray(params.position_omega_radps, dtype=float) ** 2
        self._kd = 2.0 * np.asarray(params.position_zeta) * np.asarray(params.position_omega_radps)
        self._ki = np.asarray(params.position_ki, dtype=float)
        self._k_w = np.asarray(params.rate_bandwidth_radps, dtype=float)
        self._k_wi = np.asarray(params.rate_ki, dtype=float)
        self._rate_int = np.zeros(3)
        self._alpha_f = (math.exp(-dt / params.indi_filter_tau_s)
                         if params.indi_filter_tau_s > 0.0 else 0.0)
        self._prev_rates: FloatArray | None = None
        self._omega_dot_f = np.zeros(3)
        self._last: ActuatorCommand | None = None
        self._saturated_prev = False
        self.last_error: TrackingError | None = None
        self.last_internals: NdiInternals | None = None
        self.invalid_inputs = 0
        self.numerical_faults = 0

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Forget integrators and filters; hold the current surfaces until the first step."""
        for loop in self._pos_loops:
            loop.reset()
        self._rate_int = np.zeros(3)
        self._prev_rates = None
        self._omega_dot_f = np.zeros(3)
        self._saturated_prev = False
        self.invalid_inputs = 0
        self.numerical_faults = 0
        self.last_error = None
        self.last_internals = None
        if receiver.is_finite() and drogue.is_finite():
            self.reference.reset(receiver, drogue)
            de, da, dr = (float(s) for s in receiver.surfaces_rad)
            held = ActuatorCommand(de, da, dr, float(receiver.throttle))
            self._last = held
            self.monitor.reset(held)
        else:
            self._last = None
            self.monitor.reset(None)

    def _held(self, status: ControllerStatus, detail: str) -> ControlOutput:
        held = self._last if self._last is not None else NEUTRAL_COMMAND
        return ControlOutput(held, status, False, detail)

    def _measured_omega_dot(self, rates: FloatArray) -> FloatArray:
        if self._prev_rates is None:
            self._prev_rates = rates.copy()
            return self._omega_dot_f
        raw = (rates - self._prev_rates) / self.params.dt_s
        self._prev_rates = rates.copy()
        self._omega_dot_f = self._alpha_f * self._omega_dot_f + (1.0 - self._alpha_f) * raw
        return self._omega_dot_f

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        """One control tick (never raises for bad input)."""
        if not (receiver.is_finite() and drogue.is_finite()):
            self.invalid_inputs += 1
            return self._held(ControllerStatus.INVALID_INPUT, "non-finite state")
        if receiver.airspeed_mps < MIN_AIRSPEED_MPS:
            self.invalid_inputs += 1
            return self._held(ControllerStatus.INVALID_INPUT, "airspeed too low to invert")
        p = self.params
        err = self.reference.error(receiver, drogue)
        self.last_error = err
        rates = np.asarray(receiver.rates_body_radps, dtype=float)
        omega_dot_meas = self._measured_omega_dot(rates)

        # 1. Position error dynamics -> commanded acceleration (tanker frame, then NED).
        accel_t = np.empty(3)
        for i, loop in enumerate(self._pos_loops):
            step = loop.step(-err.error_m[i], -err.error_rate_mps[i], self._omega2[i],
                             self._ki[i], self._kd[i], freeze=self._saturated_prev)
            accel_t[i] = step.clipped
        a_cmd = tanker_to_ned(accel_t, p.reference.tanker_track_rad)

        # 2. Model at the measured state and wind.
        model = self.model
        x = model.state_from_record(receiver)
        wind = np.asarray(receiver.wind_ned_mps, dtype=float)
        u_meas = np.array([*receiver.surfaces_rad, receiver.throttle])
        lin = model.linearize(x, u_meas, wind)
        if not (np.all(np.isfinite(lin.xdot)) and np.all(np.isfinite(lin.a))):
            self.numerical_faults += 1
            return self._held(ControllerStatus.FAILED, "model evaluation not finite")
        phi, theta, psi = (float(a) for a in receiver.euler_rad)
        dcm = dcm_body_to_ned(phi, theta, psi)
        vel_b = x[0:3]
        a_cur = dcm @ (lin.xdot[0:3] + cross3(rates, vel_b))
        da_b = dcm.T @ (a_cmd - a_cur)

        thrust = float(x[StateIndex.THRUST])
        thrust_des = thrust + self._mass_kg * float(da_b[0])
        throttle = (thrust + self._tau_engine_s * p.thrust_bandwidth_radps
                    * (thrust_des - thrust)) / self._t_max_n

        v_air = receiver.airspeed_mps
        dan_dalpha = -float(lin.a[StateIndex.W, StateIndex.W]) * v_air
        alpha = receiver.alpha_rad
        d_alpha = 0.0
        if dan_dalpha > 0.0:
            d_alpha = -float(da_b[2]) / dan_dalpha
        d_alpha = min(max(d_alpha, -p.max_delta_alpha_rad), p.max_delta_alpha_rad)
        alpha_cmd = alpha + d_alpha

        right = np.array([-math.sin(psi), math.cos(psi), 0.0])
        g = model.gravity_mps2
        phi_cmd = math.atan2(float(a_cmd @ right), g - float(a_cmd[2]))
        phi_cmd = min(max(phi_cmd, -p.max_bank_rad), p.max_bank_rad)

        # 3. Attitude -> rates, inverting the model's kinematics.
        xdot = lin.xdot
        wind_b = dcm.T @ wind
        ua, va, wa = (float(c) for c in vel_b - wind_b)
        # Air-relative body acceleration in a wind constant in NED: V_a' = V' + omega x R^T w.
        uad, vad, wad = (float(c) for c in xdot[0:3] + cross3(rates, wind_b))
        alpha_dot_model = (ua * wad - wa * uad) / (ua * ua + wa * wa)
        vt2 = ua * ua + va * va + wa * wa
        vuw = math.sqrt(ua * ua + wa * wa)
        beta_dot_model = (vt2 * vad - va * (ua * uad + va * vad + wa * wad)) / (vt2 * vuw)
        phi_dot_model = float(xdot[StateIndex.PHI])
        rates_cmd = np.array([
            rates[0] + (p.k_phi * (phi_cmd - phi) - phi_dot_model),
            rates[1] + (p.k_alpha * (alpha_cmd - alpha) - alpha_dot_model),
            rates[2] - (-p.k_beta * receiver.beta_rad - beta_dot_model),
        ])

        # 4. Rate loop and inversion of the moment equations.
        rate_err = rates_cmd - rates
        omega_dot_des = self._k_w * rate_err + self._rate_int
        g_mat = lin.b[StateIndex.P:StateIndex.R + 1, 0:3]
        if not np.all(np.isfinite(g_mat)) or abs(float(np.linalg.det(g_mat))) < SINGULAR_DET:
            self.numerical_faults += 1
            return self._held(ControllerStatus.FAILED, "singular control effectiveness")
        if p.mode is InversionMode.NDI:
            f_omega = xdot[StateIndex.P:StateIndex.R + 1]
            surfaces = u_meas[0:3] + np.linalg.solve(g_mat, omega_dot_des - f_omega)
        else:
            surfaces = u_meas[0:3] + np.linalg.solve(g_mat, omega_dot_des - omega_dot_meas)

        request = ActuatorCommand(float(surfaces[0]), float(surfaces[1]), float(surfaces[2]),
                                  float(throttle))
        # Throttle within the engine's range, as the PID's (the saturation counts the request).
        command = ActuatorCommand(request.elevator_rad, request.aileron_rad, request.rudder_rad,
                                  min(max(request.throttle, THROTTLE_MIN), THROTTLE_MAX))
        if not request.is_finite():
            self.numerical_faults += 1
            return self._held(ControllerStatus.INVALID_OUTPUT, "non-finite command")
        limit = p.limits.surface_limit_rad
        surf_sat = bool(np.any(np.abs(surfaces) > limit))
        thr_sat = not (0.0 <= throttle <= 1.0)
        # Integrators (clamping): hold while the request is beyond the surface limits.
        if not surf_sat:
            bound = p.rate_integral_limit_radps2
            self._rate_int = np.clip(self._rate_int + self._k_wi * rate_err * p.dt_s,
                                     -bound, bound)
        self._saturated_prev = surf_sat or thr_sat
        saturated = self.monitor.update(request)
        self._last = ActuatorCommand.from_array(p.limits.clip(command.as_array()))
        self.last_internals = NdiInternals(a_cmd, phi_cmd, alpha_cmd, rates_cmd, omega_dot_des)
        return ControlOutput(command, ControllerStatus.OK, saturated)
