"""The AMPC's prediction model (paper §4.1): Jacobian linearisation of the receiver's NumPy 6-DOF
model (:class:`refuel_sim_node.rigid_body_model.RigidBodyModel`) at the current operating point,
every cycle, in docking error coordinates, discretised by forward Euler (as the paper) or ZOH.

Error state (n = 13), deviations from the straight-and-level trim except the last three::

    x = [du, dv, dw, dp, dq, dr, dphi, dtheta, dpsi, dT, e_X, e_Y, e_Z]

* (du, dv, dw) [m/s] body FRD ground-relative velocity minus its trim value, (dp, dq, dr)
  [rad/s] body rates, (dphi, dtheta, dpsi) [rad] Euler angles minus trim (psi relative to the
  tanker track, wrapped to (-pi, pi]), dT [-] engine thrust minus trim as a fraction of T_max
  (scaled so that all columns of A are of order one);
* e = (e_X, e_Y, e_Z) [m] the probe tip's position in the tanker frame (X fwd, Y left, Z up)
  relative to the *nominal station* p_nom(t), the point that moves with the trimmed ground
  velocity V_nom from where the drogue was at reset (see :mod:`refuel_ampc_node.reference` for
  why: the drogue's motion then lives in the reference, not in the model).

Why this state: it is the rigid-body state the plant's model integrates (so the Jacobians come
straight from it) with the CG position replaced by the quantity being controlled, the probe tip,
in the frame the docking errors are judged in; with trim deviations, f(0, 0) = 0 in calm air and
the model has the paper's pure linear form. Input u = [de, da, dr, dthrottle] (deviations of the
surfaces [rad] and the throttle [-] from trim). Output y (6,) = [e_X, e_Y, e_Z, e_X', e_Y', e_Z']:
tip position and tip velocity relative to p_nom; the reference supplies the drogue's predicted
position and velocity plus the closure profile. Optionally y also carries some body error states
(``regularised_states``, reference zero): with the tip outputs alone the cost has a null space
(e.g. a steady sideslip: bank against rudder with zero lateral motion) which the MPC exploits by
skidding sideways on the rudder, at sideslip angles where the linear model no longer holds;
a small weight on the sideslip velocity, rates and attitude removes it.

Continuous dynamics: the body rows are the plant's f (the CG position only enters through the
density, mapped through pos_cg = p_nom + T^T e - R(Theta) r_tip); the tip rows are
e' = T (R(Theta) (V + Omega x r_tip) - V_nom), the tip's kinematics evaluated with the
dynamics (:meth:`~refuel_sim_node.rigid_body_model.RigidBodyModel.linearize_many_with_point`).
The Jacobian at x_k is

    A_c = d f / d x (x_k, u_{k-1}, wind),     B_c = d f / d u,

taken from the plant's complex-step Jacobian (exact to rounding, the tip's rows included) and
this module's chain rule for the error coordinates.

Discretisation: ``EULER`` A = I + dt A_c, B = dt B_c (paper); ``ZOH`` the matrix exponential.
Input hold: ``RAMP`` (default) models the command stream the controller really sends, a ramp
from u(k-1) to u(k) over the period (so no command ever exceeds the 60°/s rate limit between
lockstep ticks); ``STEP`` is the paper's held input.
``affine=False`` is the paper's form x(k+1) = A x + B u (+ B_d d_hat): the linearisation point's
offset f(x_k) - A_c x_k - B_c u_{k-1} (second order in the deviations, plus the force of the
measured wind) is left to the observer. ``affine=True`` adds it as the known term w.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker
from refuel_core.records import AircraftState
from refuel_sim_node.aircraft_params import RECEIVER, ReceiverParams
from refuel_sim_node.rigid_body_equations import body_to_ned_many
from refuel_sim_node.rigid_body_model import (
    N_INPUTS,
    RigidBodyModel,
    StateIndex,
    dcm_body_to_ned_of,
)
from refuel_sim_node.trim import TrimPoint, level_state, trim_rigid_body

from refuel_ampc_node.linear_model import (
    DiscreteLinearModel,
    Discretisation,
    InputHold,
    ModelStack,
    discretise_many,
)

FloatArray = npt.NDArray[np.float64]

#: Error-state size and layout (see module docstring).
N_ERROR_STATES = 13
IDX_VEL = slice(0, 3)
IDX_RATES = slice(3, 6)
IDX_EULER = slice(6, 9)
IDX_THRUST = 9
IDX_TIP = slice(10, 13)
#: Output size: tip position (3) and tip velocity (3).
N_OUTPUTS = 6
#: Names of the error-state components, for diagnostics.
ERROR_STATE_NAMES = ("du", "dv", "dw", "dp", "dq", "dr", "dphi", "dtheta", "dpsi", "dthrust",
                     "e_x", "e_y", "e_z")

# Plant state rows that become the error state's body rows, in error-state order.
_BODY_PLANT_ROWS = np.array([
    StateIndex.U, StateIndex.V, StateIndex.W, StateIndex.P, StateIndex.Q, StateIndex.R,
    StateIndex.PHI, StateIndex.THETA, StateIndex.PSI, StateIndex.THRUST,
])
_POS_PLANT_ROWS = np.array([StateIndex.NORTH, StateIndex.EAST, StateIndex.DOWN])
_EULER_PLANT = slice(int(StateIndex.PHI), int(StateIndex.PSI) + 1)


def wrap_pi(angle: float) -> float:
    """Angle wrapped to (-pi, pi] [rad]."""
    wrapped = math.remainder(angle, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


@dataclass(frozen=True)
class OperatingPoint:
    """Trim the error state is measured from: plant state x_trim (13,), input u_trim (4,),
    nominal ground velocity V_nom (3,) NED [m/s] and the trim record itself."""

    x_trim: FloatArray
    u_trim: FloatArray
    v_nom_ned_mps: FloatArray
    trim: TrimPoint


class DockingPredictionModel:
    """Linearises the receiver model in docking error coordinates (see module docstring).

    ``tanker_track_rad`` fixes the tanker frame; ``dt_s`` the prediction step. The trim and the
    probe tip come from ``aircraft`` (the plant's one parameter source).
    """

    def __init__(
        self,
        *,
        dt_s: float,
        tanker_track_rad: float = 0.0,
        discretisation: Discretisation = Discretisation.EULER,
        hold: InputHold = InputHold.RAMP,
        affine: bool = False,
        regularised_states: tuple[int, ...] = (),
        aircraft: ReceiverParams = RECEIVER,
        altitude_m: float | None = None,
        airspeed_mps: float | None = None,
    ) -> None:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be positive and finite, got {dt_s!r}")
        if not math.isfinite(tanker_track_rad):
            raise ValueError("tanker_track_rad must be finite")
        kwargs = {} if altitude_m is None else {"altitude_m": altitude_m}
        self.plant = RigidBodyModel(aircraft, **kwargs)
        self.aircraft = aircraft
        self.dt_s = float(dt_s)
        self.track_rad = float(tanker_track_rad)
        self.discretisation = discretisation
        self.hold = hold
        self.affine = affine
        trim = (trim_rigid_body(self.plant) if airspeed_mps is None
                else trim_rigid_body(self.plant, airspeed_mps))
        x_trim = level_state(aircraft, trim.alpha_rad, trim.throttle, trim.airspeed_mps,
                             self.plant.altitude_m, heading_rad=self.track_rad)
        u_trim = np.array([trim.elevator_rad, 0.0, 0.0, trim.throttle])
        v_nom = dcm_body_to_ned_of(x_trim) @ x_trim[0:3]
        self.operating_point = OperatingPoint(x_trim, u_trim, v_nom, trim)
        self.tip_body_m = np.asarray(aircraft.geometry.probe_tip_body_m, dtype=float)
        self.max_thrust_n = aircraft.propulsion.max_thrust_n
        # Tanker-frame rotation T (rows: forward, left, up in NED) and its transpose.
        self._t_ned_to_tanker = ned_to_tanker(np.eye(3), self.track_rad).T
        self._t_tanker_to_ned = self._t_ned_to_tanker.T
        # Row/column scaling between the plant's thrust [N] and the error state's fraction [-].
        self._scale = np.ones(N_ERROR_STATES - 3)
        self._scale[IDX_THRUST] = 1.0 / self.max_thrust_n
        for i in regularised_states:
            if not 0 <= i < N_ERROR_STATES - 3:
                raise ValueError(f"regularised state index {i} is not a body error state (0..9)")
        self.regularised_states = tuple(regularised_states)
        self.n_outputs = N_OUTPUTS + len(self.regularised_states)
        c = np.zeros((self.n_outputs, N_ERROR_STATES))
        c[0:3, IDX_TIP] = np.eye(3)
        for row, i in enumerate(self.regularised_states):
            c[N_OUTPUTS + row, i] = 1.0
        self._c_pos = c

    # --- coordinates ----------------------------------------------------------------------------
    def error_state(self, x_plant: FloatArray, p_nom_ned_m: FloatArray) -> FloatArray:
        """Error state (13,) of a plant state (13,) given the nominal station p_nom (3,) [m]."""
        op = self.operating_point
        xe = np.empty(N_ERROR_STATES)
        body = x_plant[_BODY_PLANT_ROWS] - op.x_trim[_BODY_PLANT_ROWS]
        body[IDX_EULER.start + 2] = wrap_pi(float(body[IDX_EULER.start + 2]))
        xe[: N_ERROR_STATES - 3] = body * self._scale
        tip = x_plant[_POS_PLANT_ROWS] + dcm_body_to_ned_of(x_plant) @ self.tip_body_m
        xe[IDX_TIP] = self._t_ned_to_tanker @ (tip - p_nom_ned_m)
        return xe

    def plant_state(self, x_err: FloatArray, p_nom_ned_m: FloatArray) -> FloatArray:
        """Inverse of :meth:`error_state`: plant state (13,) [SI] of an error state (13,)."""
        return self.plant_states(x_err[None], p_nom_ned_m[None])[0]

    def plant_states(self, x_err: FloatArray, p_nom_ned_m: FloatArray) -> FloatArray:
        """:meth:`plant_state` of k error states (k, 13) with their nominal stations (k, 3)
        [m]: plant states (k, 13) [SI]."""
        op = self.operating_point
        x = np.repeat(op.x_trim[None], x_err.shape[0], axis=0)
        x[:, _BODY_PLANT_ROWS] += x_err[:, : N_ERROR_STATES - 3] / self._scale
        tip = p_nom_ned_m + x_err[:, IDX_TIP] @ self._t_tanker_to_ned.T
        x[:, _POS_PLANT_ROWS] = tip - body_to_ned_many(x[:, _EULER_PLANT]) @ self.tip_body_m
        return x

    def error_state_from_record(self, state: AircraftState, p_nom_ned_m: FloatArray) -> FloatArray:
        """Error state (13,) of a measured :class:`AircraftState` (tip position as measured)."""
        xp = self.plant.state_from_record(state)
        xe = self.error_state(xp, p_nom_ned_m)
        xe[IDX_TIP] = self._t_ned_to_tanker @ (state.probe_tip_ned_m - p_nom_ned_m)
        return xe

    def plant_state_from_record(self, state: AircraftState) -> FloatArray:
        """The plant model's state vector (13,) of a record."""
        return self.plant.state_from_record(state)

    def input_deviation(self, u_abs: FloatArray) -> FloatArray:
        """u - u_trim (4,)."""
        return u_abs - self.operating_point.u_trim

    def input_absolute(self, u_dev: FloatArray) -> FloatArray:
        """u_trim + du (4,)."""
        return u_dev + self.operating_point.u_trim

    def tip_velocity_error(self, x_plant: FloatArray) -> FloatArray:
        """e' (3,) [m/s]: tip velocity relative to p_nom in the tanker frame."""
        r = dcm_body_to_ned_of(x_plant)
        v_tip = r @ (x_plant[0:3] + np.cross(x_plant[3:6], self.tip_body_m))
        return self._t_ned_to_tanker @ (v_tip - self.operating_point.v_nom_ned_mps)

    # --- dynamics ---------------------------------------------------------------------------------
    def continuous_dynamics(
        self, x_err: FloatArray, u_dev: FloatArray, wind_ned_mps: FloatArray,
        p_nom_ned_m: FloatArray,
    ) -> FloatArray:
        """Error-state derivative (13,) (exact nonlinear; used by tests and the affine term)."""
        xp = self.plant_state(x_err, p_nom_ned_m)
        fp = self.plant.derivatives(xp, self.input_absolute(u_dev), wind_ned_mps)
        out = np.empty(N_ERROR_STATES)
        out[: N_ERROR_STATES - 3] = fp[_BODY_PLANT_ROWS] * self._scale
        out[IDX_TIP] = self.tip_velocity_error(xp)
        return out

    def continuous_jacobians(
        self, x_plant: FloatArray, u_abs: FloatArray, wind_ned_mps: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(A_c (13, 13), B_c (13, 4), f_err (13,)) of the error dynamics at a plant state."""
        a, b, f = self.continuous_jacobians_many(x_plant[None], u_abs[None], wind_ned_mps)
        return a[0], b[0], f[0]

    def continuous_jacobians_many(
        self, x_plant: FloatArray, u_abs: FloatArray, wind_ned_mps: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(A_c (k, 13, 13), B_c (k, 13, 4), f_err (k, 13)) at k plant states (k, 13) with
        inputs (k, 4) in one wind (3,) NED [m/s]: one batched complex-step evaluation."""
        lin = self.plant.linearize_many_with_point(x_plant, u_abs, wind_ned_mps,
                                                   point_body_m=self.tip_body_m)
        k = x_plant.shape[0]
        n_body = N_ERROR_STATES - 3
        col_scale = 1.0 / self._scale  # d(plant body col)/d(error col)
        a = np.zeros((k, N_ERROR_STATES, N_ERROR_STATES))
        rows = lin.a[:, _BODY_PLANT_ROWS]  # (k, 10, 13) plant columns
        a[:, :n_body, :n_body] = (
            self._scale[None, :, None] * rows[:, :, _BODY_PLANT_ROWS] * col_scale[None, None, :])
        # CG position = p_nom + T^T e - R(Theta) r_tip: the density's (tiny) dependence on height.
        d_pos = self._scale[None, :, None] * rows[:, :, _POS_PLANT_ROWS]
        a[:, :n_body, IDX_TIP] = d_pos @ self._t_tanker_to_ned
        # The tip's NED velocity R (V + Omega x r) and offset R r, with their partials, come
        # from the same complex-step evaluations as the dynamics.
        vel, d_offset = lin.point[:, 0:3], lin.d_point[:, 3:6]
        a[:, :n_body, IDX_EULER] -= d_pos @ d_offset[:, :, _EULER_PLANT]
        t = self._t_ned_to_tanker
        a[:, IDX_TIP, :n_body] = (t @ lin.d_point[:, 0:3][:, :, _BODY_PLANT_ROWS]) * col_scale
        b = np.zeros((k, N_ERROR_STATES, N_INPUTS))
        b[:, :n_body] = self._scale[None, :, None] * lin.b[:, _BODY_PLANT_ROWS]
        f = np.empty((k, N_ERROR_STATES))
        f[:, :n_body] = lin.xdot[:, _BODY_PLANT_ROWS] * self._scale
        f[:, IDX_TIP] = (vel - self.operating_point.v_nom_ned_mps) @ t.T
        return a, b, f

    def linearise(
        self,
        x_plant: FloatArray,
        x_err: FloatArray,
        u_abs: FloatArray,
        wind_ned_mps: FloatArray,
    ) -> DiscreteLinearModel:
        """The discrete prediction model at the operating point (plant state x_plant (13,) whose
        error state is x_err (13,), previous input u_abs (4,), wind at the CG (3,) NED)."""
        return self.linearise_many(x_plant[None], x_err[None], u_abs[None],
                                   wind_ned_mps).model(0)

    def linearise_many(
        self,
        x_plant: FloatArray,
        x_err: FloatArray,
        u_abs: FloatArray,
        wind_ned_mps: FloatArray,
    ) -> ModelStack:
        """:meth:`linearise` at k points at once: plant states (k, 13), their error states
        (k, 13), inputs (k, 4), one wind (3,) NED [m/s]; the k models stacked, batched
        end to end (the successive linearisation's cost is the interpreter's per-call overhead,
        not the arithmetic)."""
        a_c, b_c, f = self.continuous_jacobians_many(x_plant, u_abs, wind_ned_mps)
        k = x_plant.shape[0]
        a_tip = a_c[:, IDX_TIP]  # (k, 3, 13)
        # The tip velocity output is nonlinear in the state (R(Theta) (V + Omega x r)):
        # linearised at x_k it is C_v x + (e'(x_k) - C_v x_k), exact at the current point in
        # either model form (away from trim the offset is large: with psi = 20° the true
        # e'_X is -7 m/s where C_v x alone gives -14 m/s).
        y_offset = np.zeros((k, self.n_outputs))
        a_x = (a_c @ x_err[:, :, None])[..., 0]  # A_c x_k, (k, 13)
        y_offset[:, 3:6] = f[:, IDX_TIP] - a_x[:, IDX_TIP]
        if self.affine:
            u_dev = u_abs - self.operating_point.u_trim
            offset = f - a_x - (b_c @ u_dev[:, :, None])[..., 0]
        else:
            offset = np.zeros((k, N_ERROR_STATES))
        a, b, b_delta, w = discretise_many(a_c, b_c, self.dt_s, self.discretisation, self.hold,
                                           offset)
        c = np.broadcast_to(self._c_pos, (k,) + self._c_pos.shape).copy()
        c[:, 3:6] = a_tip
        return ModelStack(a, b, b_delta, w, c, y_offset, self.dt_s)

    def trim_model(self) -> DiscreteLinearModel:
        """The prediction model at trim in calm air (the LQR fallback's first design point)."""
        op = self.operating_point
        p_nom = op.x_trim[_POS_PLANT_ROWS] + dcm_body_to_ned_of(op.x_trim) @ self.tip_body_m
        x_err = self.error_state(op.x_trim, p_nom)
        return self.linearise(op.x_trim, x_err, op.u_trim, np.zeros(3))
