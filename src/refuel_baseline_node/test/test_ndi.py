"""NDI: the inversion reproduces the demanded angular accelerations on the NumPy 6-DOF model,
the controller's own inner loop does so at its demand, and bad input is rejected."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from refuel_baseline_node.ndi import NdiController, NdiParams, rate_inversion
from refuel_baseline_node.reference import ReferenceParams
from refuel_core.frames import dcm_body_to_ned
from refuel_core.records import AircraftState, ControllerStatus, DrogueState
from refuel_sim_node.rigid_body_model import RigidBodyModel, StateIndex
from refuel_sim_node.trim import level_state, trim_rigid_body

HOLD = ReferenceParams(closure_enabled=False)


@pytest.fixture(scope="module")
def model() -> RigidBodyModel:
    return RigidBodyModel()


def _perturbed_state(model: RigidBodyModel,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    trim = trim_rigid_body(model)
    x = level_state(model.aircraft, trim.alpha_rad, trim.throttle, 120.0, model.altitude_m)
    x[StateIndex.U:StateIndex.W + 1] += rng.normal(0.0, [1.0, 2.0, 1.0])
    x[StateIndex.P:StateIndex.R + 1] += rng.normal(0.0, 0.1, 3)
    x[StateIndex.PHI:StateIndex.THETA + 1] += rng.normal(0.0, 0.1, 2)
    u = np.array([trim.elevator_rad, 0.0, 0.0, trim.throttle]) + np.r_[rng.normal(0, 0.03, 3), 0]
    return x, u


def test_inversion_reproduces_demanded_angular_acceleration(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(21)
    for _ in range(20):
        x, u0 = _perturbed_state(model, rng)
        wind = rng.normal(0.0, 3.0, 3)
        demand = rng.normal(0.0, 0.5, 3)
        surfaces = rate_inversion(model, x, u0, wind, demand)
        assert surfaces is not None
        u = u0.copy()
        u[0:3] = surfaces
        achieved = model.derivatives(x, u, wind)[StateIndex.P:StateIndex.R + 1]
        np.testing.assert_allclose(achieved, demand, atol=1e-9)


def _record(model: RigidBodyModel, x: np.ndarray, u: np.ndarray, wind: np.ndarray,
            t: float) -> AircraftState:
    air = model.air_data(x, wind)
    r = dcm_body_to_ned(*(float(a) for a in x[9:12]))
    return AircraftState(
        t_s=t, pos_ned_m=x[6:9].copy(), vel_ned_mps=r @ x[0:3], vel_body_mps=x[0:3].copy(),
        euler_rad=x[9:12].copy(), rates_body_radps=x[3:6].copy(), airspeed_mps=air.airspeed_mps,
        alpha_rad=air.alpha_rad, beta_rad=air.beta_rad, surfaces_rad=u[0:3].copy(),
        throttle=float(x[StateIndex.THRUST] / model.aircraft.propulsion.max_thrust_n),
        wind_ned_mps=wind.copy(), probe_tip_ned_m=model.probe_tip_ned_m(x),
    )


def test_controller_inner_loop_meets_its_own_demand_on_the_model(model: RigidBodyModel) -> None:
    """One NDI tick: the requested surfaces give, on the model at the measured state, exactly
    the angular acceleration the rate loop asked for (when the request is within limits)."""
    rng = np.random.default_rng(4)
    x, u0 = _perturbed_state(model, rng)
    wind = np.array([0.5, -1.0, 2.0])
    ctrl = NdiController(NdiParams(reference=HOLD), model=model)
    rec = _record(model, x, u0, wind, 0.0)
    drogue = DrogueState(0.0, rec.probe_tip_ned_m + np.array([6.0, 0.3, -0.2]), rec.vel_ned_mps)
    ctrl.reset(rec, drogue)
    out = ctrl.step(_record(model, x, u0, wind, 0.02), replace(drogue, t_s=0.02))
    assert out.status is ControllerStatus.OK
    assert np.all(np.abs(out.command.as_array()[:3]) < model.aircraft.actuators.surface_limit_rad)
    internals = ctrl.last_internals
    assert internals is not None
    u = u0.copy()
    u[0:3] = out.command.as_array()[:3]
    achieved = model.derivatives(x, u, wind)[StateIndex.P:StateIndex.R + 1]
    np.testing.assert_allclose(achieved, internals.omega_dot_cmd_radps2, atol=1e-9)


def test_ndi_rejects_non_finite_state(model: RigidBodyModel) -> None:
    rng = np.random.default_rng(1)
    x, u0 = _perturbed_state(model, rng)
    ctrl = NdiController(NdiParams(reference=HOLD), model=model)
    rec = _record(model, x, u0, np.zeros(3), 0.0)
    drogue = DrogueState(0.0, rec.probe_tip_ned_m + np.array([6.0, 0.0, 0.0]), rec.vel_ned_mps)
    ctrl.reset(rec, drogue)
    bad = replace(rec, t_s=0.02, rates_body_radps=np.array([math.inf, 0.0, 0.0]))
    out = ctrl.step(bad, drogue)
    assert out.status is ControllerStatus.INVALID_INPUT
    assert out.command.is_finite()
