"""NumPy 6-DOF rigid-body model of the receiver (paper §2.1), the model the MPC linearises.

Equations (paper §2.1; Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed., eqs. 1.7-18
to 1.7-21, flat non-rotating Earth):

    V_dot     = (F_aero + F_thrust) / m + R_b^n^T g - Omega x V          (body FRD)
    Omega_dot = J^-1 (M_aero - Omega x J Omega)
    P_dot     = R_b^n V                                                  (NED)
    Theta_dot = S(Theta) Omega                                           (3-2-1 Euler)
    T_dot     = (T_max delta_t - T) / tau                                (engine lag)

State vector x, shape (13,) — see :class:`StateIndex`:
``[u, v, w, p, q, r, north, east, down, phi, theta, psi, thrust]`` with (u, v, w) the
ground-relative body velocity [m/s], (p, q, r) body rates [rad/s], NED position [m], Euler angles
[rad] and engine thrust [N].

Input vector u, shape (4,) — see :class:`InputIndex`: ``[elevator, aileron, rudder, throttle]``,
the *actual* surface deflections [rad] (what the rate-limited actuators deliver; the MPC treats
magnitude and rate limits as constraints) and the throttle lever 0..1 (the engine lag is the
thrust state). :class:`SurfaceActuators` reproduces JSBSim's actuators for simulation.

The aerodynamics are the same terms, from the same :class:`~refuel_sim_node.aircraft_params.
ReceiverParams`, as the JSBSim file written by :mod:`refuel_sim_node.jsbsim_model`, including
JSBSim's definitions: alpha = atan2(w_a, u_a), beta = atan2(v_a, sqrt(u_a^2 + w_a^2)) of the
air-relative body velocity, lift/drag/side force in wind axes (F_body = T_w2b [-D, Y, -L]),
alphadot = (u_a w_dot - w_a u_dot) / (u_a^2 + w_a^2) from the body accelerations. The alphadot
lift term makes the force implicit in alphadot; it is solved exactly (a scalar linear equation,
see :func:`refuel_sim_node.rigid_body_equations.state_derivatives`, where the equations are
written once and compiled).

Wind: a uniform air velocity ``wind_ned_mps`` (3,) [m/s] (the wind at the CG, assumed constant
over the step) and the wake's equivalent roll rate ``wake_p_radps`` [rad/s]
(:mod:`refuel_sim_node.wake_coupling`).

Jacobians: :meth:`RigidBodyModel.jacobians` by complex-step differentiation (Squire & Trapp,
SIAM Review 40(1), 1998): all 17 perturbed points in one compiled loop, exact to machine
precision (no subtractive cancellation), about 0.01 ms a point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import scipy.linalg
from refuel_core.atmosphere import isa
from refuel_core.constants import FLIGHT_ALTITUDE_M, G0_MPS2
from refuel_core.frames import dcm_body_to_ned
from refuel_core.records import ActuatorCommand, AircraftState

from refuel_sim_node.aircraft_params import RECEIVER, ReceiverParams
from refuel_sim_node.rigid_body_equations import (
    N_INPUTS,
    N_STATES,
    PointLinearization,
    airframe_constants,
    compile_kernels,
    complex_step_jacobians,
    derivatives_point,
    derivatives_rows,
)

# The state and input orders belong to the equations; they are re-exported here, where the rest
# of the project has always imported them from.
from refuel_sim_node.rigid_body_equations import InputIndex as InputIndex
from refuel_sim_node.rigid_body_equations import StateIndex as StateIndex

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

#: Complex-step size [-]: far below any state's scale, so the truncation error O(h^2) vanishes,
#: and the imaginary part never meets a rounding error (Squire & Trapp 1998).
COMPLEX_STEP = 1e-30




class Linearization(NamedTuple):
    """x_dot = f(x0, u0) + A (x - x0) + B (u - u0): xdot (13,), a (13, 13), b (13, 4)."""

    xdot: FloatArray
    a: FloatArray
    b: FloatArray


class AirData(NamedTuple):
    """Air-relative quantities of a state: airspeed [m/s], alpha, beta [rad]."""

    airspeed_mps: float
    alpha_rad: float
    beta_rad: float


def discretize_zoh(a: FloatArray, b: FloatArray, dt_s: float) -> tuple[FloatArray, FloatArray]:
    """Zero-order-hold discretisation: (Ad, Bd) with x[k+1] = Ad x[k] + Bd u[k] (Van Loan)."""
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be positive and finite, got {dt_s!r}")
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a * dt_s
    block[:n, n:] = b * dt_s
    e = scipy.linalg.expm(block)
    return e[:n, :n], e[:n, n:]


class RigidBodyModel:
    """Continuous-time receiver dynamics x_dot = f(x, u, wind) built from ``aircraft``.

    ``density_kgpm3`` is the (constant) air density; by default the ISA density at
    ``altitude_m`` (refuel_core.atmosphere). Density changes by about 1e-4 per metre of height at
    6000 m, so the model is meant for flight within a few hundred metres of that altitude.
    """

    def __init__(
        self,
        aircraft: ReceiverParams = RECEIVER,
        *,
        altitude_m: float = FLIGHT_ALTITUDE_M,
        density_kgpm3: float | None = None,
        gravity_mps2: float = G0_MPS2,
    ) -> None:
        rho = isa(altitude_m).density_kgpm3 if density_kgpm3 is None else density_kgpm3
        if not (math.isfinite(rho) and rho > 0.0):
            raise ValueError(f"density_kgpm3 must be positive and finite, got {rho!r}")
        if not (math.isfinite(gravity_mps2) and gravity_mps2 > 0.0):
            raise ValueError(f"gravity_mps2 must be positive and finite, got {gravity_mps2!r}")
        self.aircraft = aircraft
        self.altitude_m = float(altitude_m)
        self.density_kgpm3 = float(rho)
        self.gravity_mps2 = float(gravity_mps2)
        m = aircraft.mass
        ixx, iyy, izz, ixz = m.ixx_kgm2, m.iyy_kgm2, m.izz_kgm2, m.ixz_kgm2
        self._inertia = np.array([[ixx, 0.0, -ixz], [0.0, iyy, 0.0], [-ixz, 0.0, izz]])
        self._constants = airframe_constants(aircraft, self.density_kgpm3, self.gravity_mps2)
        # Compile (or load) the equations' kernels now, not in the first control cycle.
        compile_kernels(self._constants)

    @property
    def inertia_kgm2(self) -> FloatArray:
        """Inertia matrix J (3, 3) [kg m^2] about the CG, FRD."""
        return self._inertia.copy()

    # ----------------------------------------------------------------------------------------
    def derivatives(
        self,
        x: npt.ArrayLike,
        u: npt.ArrayLike,
        wind_ned_mps: npt.ArrayLike | None = None,
        wake_p_radps: float = 0.0,
    ) -> FloatArray:
        """x_dot (13,) for state x (13,), input u (4,), uniform wind (3,) NED [m/s]."""
        wind = np.zeros(3) if wind_ned_mps is None else np.asarray(wind_ned_mps, dtype=float)
        return derivatives_point(self._constants, np.asarray(x, dtype=float),
                                 np.asarray(u, dtype=float), wind, float(wake_p_radps))

    def derivatives_batch(
        self,
        x: FloatArray | ComplexArray,
        u: FloatArray | ComplexArray,
        wind_ned_mps: FloatArray | ComplexArray,
        wake_p_radps: FloatArray | ComplexArray,
    ) -> FloatArray | ComplexArray:
        """x_dot (k, 13) for k rows of x (k, 13), u (k, 4), wind (k, 3), p_wake (k,).

        Works on float or complex arrays (complex-step differentiation). Uses only analytic
        operations (no abs, clip or atan2), valid for u_a > 0 (flying forwards through the air).
        """
        return derivatives_rows(self._constants, x, u, wind_ned_mps, wake_p_radps)

    # ----------------------------------------------------------------------------------------
    def linearize(
        self,
        x: npt.ArrayLike,
        u: npt.ArrayLike,
        wind_ned_mps: npt.ArrayLike | None = None,
        wake_p_radps: float = 0.0,
    ) -> Linearization:
        """f(x, u), A = df/dx (13, 13) and B = df/du (13, 4) by complex step, in one evaluation."""
        xdot, a, b = self.linearize_many(
            np.asarray(x, dtype=float).reshape(1, N_STATES),
            np.asarray(u, dtype=float).reshape(1, N_INPUTS), wind_ned_mps, wake_p_radps)
        return Linearization(xdot[0], a[0], b[0])

    def linearize_many(
        self,
        x: FloatArray,
        u: FloatArray,
        wind_ned_mps: npt.ArrayLike | None = None,
        wake_p_radps: float = 0.0,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`linearize` at k points in one batched evaluation: x (k, 13), u (k, 4), one
        uniform wind (3,) NED [m/s] for all; returns xdot (k, 13), A (k, 13, 13), B (k, 13, 4).

        All k x 17 complex-step rows go through one compiled loop
        (:func:`~refuel_sim_node.rigid_body_equations.complex_step_jacobians`; the MPC's
        successive linearisation needs seven points per cycle)."""
        lin = self.linearize_many_with_point(x, u, wind_ned_mps, wake_p_radps)
        return lin.xdot, lin.a, lin.b

    def linearize_many_with_point(
        self,
        x: FloatArray,
        u: FloatArray,
        wind_ned_mps: npt.ArrayLike | None = None,
        wake_p_radps: float = 0.0,
        point_body_m: FloatArray | None = None,
    ) -> PointLinearization:
        """:meth:`linearize_many` plus the NED velocity and offset of the body point
        ``point_body_m`` (3,) FRD [m] (e.g. the probe tip) and their state partials, from the
        same complex-step evaluations (see :class:`~refuel_sim_node.rigid_body_equations.
        PointLinearization`)."""
        x0 = np.asarray(x, dtype=float)
        u0 = np.asarray(u, dtype=float)
        if x0.ndim != 2 or x0.shape[1] != N_STATES or u0.shape != (x0.shape[0], N_INPUTS):
            raise ValueError(f"x must be (k, {N_STATES}) and u (k, {N_INPUTS}); got "
                             f"{x0.shape} and {u0.shape}")
        wind = np.zeros(3) if wind_ned_mps is None else np.asarray(wind_ned_mps, float).reshape(3)
        return complex_step_jacobians(self._constants, x0, u0, wind, float(wake_p_radps),
                                      COMPLEX_STEP, point_body_m)

    def jacobians(
        self,
        x: npt.ArrayLike,
        u: npt.ArrayLike,
        wind_ned_mps: npt.ArrayLike | None = None,
        wake_p_radps: float = 0.0,
    ) -> tuple[FloatArray, FloatArray]:
        """(A (13, 13), B (13, 4)) of x_dot = f(x, u, wind) at (x, u, wind)."""
        lin = self.linearize(x, u, wind_ned_mps, wake_p_radps)
        return lin.a, lin.b

    # ----------------------------------------------------------------------------------------
    def step_rk4(
        self,
        x: npt.ArrayLike,
        u: npt.ArrayLike,
        dt_s: float,
        wind_ned_mps: npt.ArrayLike | None = None,
        wake_p_radps: float = 0.0,
    ) -> FloatArray:
        """One classical Runge-Kutta step of ``dt_s`` [s] with u and wind held constant."""
        x0 = np.asarray(x, dtype=float).reshape(N_STATES)
        k1 = self.derivatives(x0, u, wind_ned_mps, wake_p_radps)
        k2 = self.derivatives(x0 + 0.5 * dt_s * k1, u, wind_ned_mps, wake_p_radps)
        k3 = self.derivatives(x0 + 0.5 * dt_s * k2, u, wind_ned_mps, wake_p_radps)
        k4 = self.derivatives(x0 + dt_s * k3, u, wind_ned_mps, wake_p_radps)
        return x0 + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    def air_data(self, x: npt.ArrayLike, wind_ned_mps: npt.ArrayLike | None = None) -> AirData:
        """Airspeed [m/s], alpha and beta [rad] of state x (13,) in the uniform wind (3,)."""
        xs = np.asarray(x, dtype=float).reshape(N_STATES)
        wind = np.zeros(3) if wind_ned_mps is None else np.asarray(wind_ned_mps, float).reshape(3)
        r = dcm_body_to_ned_of(xs)
        va = xs[0:3] - r.T @ wind
        vuw = math.hypot(va[0], va[2])
        return AirData(
            float(np.linalg.norm(va)), math.atan2(va[2], va[0]), math.atan2(va[1], vuw)
        )

    def probe_tip_ned_m(self, x: npt.ArrayLike) -> FloatArray:
        """World position (3,) [m] of the probe tip for state x (13,)."""
        xs = np.asarray(x, dtype=float).reshape(N_STATES)
        tip = np.asarray(self.aircraft.geometry.probe_tip_body_m, dtype=float)
        return xs[6:9] + dcm_body_to_ned_of(xs) @ tip

    def state_from_record(self, state: AircraftState) -> FloatArray:
        """State vector (13,) of an :class:`AircraftState` (thrust = throttle * T_max).

        ``AircraftState.throttle`` from :class:`~refuel_sim_node.jsbsim_plant.JSBSimPlant` is
        the engine's actual (lagged) thrust fraction, so this recovers the thrust state.
        """
        x = np.empty(N_STATES)
        x[0:3] = state.vel_body_mps
        x[3:6] = state.rates_body_radps
        x[6:9] = state.pos_ned_m
        x[9:12] = state.euler_rad
        x[12] = state.throttle * self.aircraft.propulsion.max_thrust_n
        return x


def dcm_body_to_ned_of(x: FloatArray) -> FloatArray:
    """R_b^n (3, 3) of the Euler angles in state x (13,)."""
    return dcm_body_to_ned(float(x[9]), float(x[10]), float(x[11]))


@dataclass
class SurfaceActuators:
    """Discrete actuators as JSBSim runs them: clip the demand, rate-limit, clip again.

    Per step of ``dt_s``: each surface moves toward its clipped demand by at most
    rate_limit * dt_s; the throttle is clipped to its range (its lag is the thrust state).
    A non-finite demand is ignored (the previous demand is kept) and counted.
    """

    aircraft: ReceiverParams
    surfaces_rad: FloatArray
    throttle: float
    demand: FloatArray
    rejected_commands: int = 0

    @classmethod
    def at(cls, aircraft: ReceiverParams, command: ActuatorCommand) -> SurfaceActuators:
        """Actuators resting at ``command`` (clipped), e.g. a trim."""
        act = aircraft.actuators
        lim = act.surface_limit_rad
        arr = command.as_array()
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"initial actuator command must be finite, got {command}")
        surfaces = np.clip(arr[:3], -lim, lim)
        throttle = float(np.clip(arr[3], act.throttle_min, act.throttle_max))
        return cls(aircraft, surfaces, throttle, arr.copy())

    def command(self, command: ActuatorCommand) -> bool:
        """Set a new demand; False (and counted) when it is not finite, which keeps the old one."""
        arr = command.as_array()
        if not np.all(np.isfinite(arr)):
            self.rejected_commands += 1
            return False
        self.demand = arr
        return True

    def update(self, dt_s: float) -> FloatArray:
        """Advance ``dt_s`` [s]; returns the model input u (4,) [de, da, dr, throttle]."""
        act = self.aircraft.actuators
        lim = act.surface_limit_rad
        target = np.clip(self.demand[:3], -lim, lim)
        step = act.surface_rate_limit_radps * dt_s
        self.surfaces_rad = np.clip(
            self.surfaces_rad + np.clip(target - self.surfaces_rad, -step, step), -lim, lim
        )
        self.throttle = float(np.clip(self.demand[3], act.throttle_min, act.throttle_max))
        return np.array([*self.surfaces_rad, self.throttle])
