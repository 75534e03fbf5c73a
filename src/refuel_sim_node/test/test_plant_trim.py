"""Trim of the receiver at the paper's flight condition (6000 m, 120 m/s; paper §5, Table 1).

* The NumPy trim satisfies the straight-and-level force and moment balance written out here from
  the coefficients (not through the model code).
* JSBSim's trim and the NumPy trim agree; with JSBSim's air density given to the NumPy model
  they agree to 1e-6, so the only difference is the atmosphere model (ISA of refuel_core vs
  JSBSim's geopotential ISA).
* Trimmed JSBSim holds altitude within 1 m and airspeed within 0.5 m/s for 60 s in calm air.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from refuel_core.atmosphere import isa
from refuel_core.constants import FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M, G0_MPS2
from refuel_core.records import ActuatorCommand
from refuel_sim_node.aircraft_params import RECEIVER
from refuel_sim_node.jsbsim_plant import InitialCondition, JSBSimPlant, PlantParams
from refuel_sim_node.rigid_body_model import RigidBodyModel
from refuel_sim_node.trim import TrimError, level_state, trim_numpy, trim_rigid_body


@pytest.fixture(scope="module")
def plant() -> Iterator[JSBSimPlant]:
    with JSBSimPlant() as p:
        yield p


def test_numpy_trim_balances_forces_and_moment_written_out() -> None:
    t = trim_numpy()
    a = RECEIVER.aero
    g = RECEIVER.geometry
    rho = isa(FLIGHT_ALTITUDE_M).density_kgpm3
    qs = 0.5 * rho * FLIGHT_AIRSPEED_MPS**2 * g.wing_area_m2
    alpha, de = t.alpha_rad, t.elevator_rad
    cl_wb = a.c_lift_0 + a.c_lift_alpha * alpha
    lift = qs * (cl_wb + a.c_lift_de * de)
    drag = qs * (a.c_drag_0 + a.c_drag_k * cl_wb**2)
    weight = RECEIVER.mass.mass_kg * G0_MPS2
    # Level flight, gamma = 0: wind-axis balance with the thrust along the body x axis.
    assert t.thrust_n * math.cos(alpha) == pytest.approx(drag, rel=1e-9)
    assert lift + t.thrust_n * math.sin(alpha) == pytest.approx(weight, rel=1e-9)
    cm = a.c_pitch_0 + a.c_pitch_alpha * alpha + a.c_pitch_de * de
    assert cm == pytest.approx(0.0, abs=1e-12)
    assert t.theta_rad == t.alpha_rad
    # A plausible cruise trim: a few degrees of alpha, small elevator, part throttle.
    assert 0.0 < alpha < math.radians(6.0)
    assert abs(de) < math.radians(5.0)
    assert 0.1 < t.throttle < 0.6


def test_numpy_trim_state_is_an_equilibrium() -> None:
    model = RigidBodyModel()
    t = trim_rigid_body(model)
    x = level_state(RECEIVER, t.alpha_rad, t.throttle, FLIGHT_AIRSPEED_MPS, FLIGHT_ALTITUDE_M)
    xdot = model.derivatives(x, np.array([t.elevator_rad, 0.0, 0.0, t.throttle]))
    expected = np.zeros(13)
    expected[6] = FLIGHT_AIRSPEED_MPS  # flying north at the airspeed in still air
    np.testing.assert_allclose(xdot, expected, atol=1e-8)


def test_jsbsim_and_numpy_trims_agree(plant: JSBSimPlant) -> None:
    tj = plant.trim
    tn = trim_numpy()
    assert np.max(np.abs(tj.residual)) < 1e-9
    # ISA densities differ by 0.06 % (geopotential vs geometric altitude); angles by that order.
    assert tj.alpha_rad == pytest.approx(tn.alpha_rad, rel=2e-3)
    assert tj.elevator_rad == pytest.approx(tn.elevator_rad, abs=1e-4)
    assert tj.throttle == pytest.approx(tn.throttle, abs=1e-3)
    # Same density and gravity: the two models are the same equations.
    same_air = RigidBodyModel(
        density_kgpm3=plant.density_kgpm3(), gravity_mps2=plant.gravity_mps2()
    )
    tm = trim_rigid_body(same_air)
    assert tj.alpha_rad == pytest.approx(tm.alpha_rad, abs=1e-7)
    assert tj.elevator_rad == pytest.approx(tm.elevator_rad, abs=1e-7)
    assert tj.throttle == pytest.approx(tm.throttle, abs=1e-6)


def test_trimmed_jsbsim_state_matches_the_trim(plant: JSBSimPlant) -> None:
    s = plant.reset()
    t = plant.trim
    assert s.airspeed_mps == pytest.approx(FLIGHT_AIRSPEED_MPS, abs=1e-9)
    assert s.alpha_rad == pytest.approx(t.alpha_rad, abs=1e-12)
    assert s.euler_rad[1] == pytest.approx(t.theta_rad, abs=1e-12)
    assert s.surfaces_rad[0] == pytest.approx(t.elevator_rad, abs=1e-15)
    assert s.throttle == pytest.approx(t.throttle, abs=1e-12)
    np.testing.assert_allclose(s.pos_ned_m, [0.0, 0.0, -FLIGHT_ALTITUDE_M], atol=1e-6)
    np.testing.assert_allclose(s.vel_ned_mps, [FLIGHT_AIRSPEED_MPS, 0.0, 0.0], atol=1e-9)
    # Probe tip: CG + R_b^n tip, with R a pure pitch by theta here.
    x, y, z = RECEIVER.geometry.probe_tip_body_m
    th = t.theta_rad
    tip = np.array([x * math.cos(th) + z * math.sin(th), y, -x * math.sin(th) + z * math.cos(th)])
    np.testing.assert_allclose(s.probe_tip_ned_m - s.pos_ned_m, tip, atol=1e-9)


def test_trim_holds_altitude_and_airspeed_for_60_s(plant: JSBSimPlant) -> None:
    s0 = plant.reset()
    t = plant.trim
    command = ActuatorCommand(t.elevator_rad, 0.0, 0.0, t.throttle)
    steps = round(60.0 / plant.params.control_period_s)
    alt_err = 0.0
    speed_err = 0.0
    for _ in range(steps):
        s = plant.step(command)
        alt_err = max(alt_err, abs(s.pos_ned_m[2] - s0.pos_ned_m[2]))
        speed_err = max(speed_err, abs(s.airspeed_mps - s0.airspeed_mps))
    assert s.t_s == pytest.approx(60.0, abs=1e-9)
    assert alt_err < 1.0
    assert speed_err < 0.5
    # It flew 60 s north at 120 m/s, wings level, on its heading.
    assert s.pos_ned_m[0] == pytest.approx(60.0 * FLIGHT_AIRSPEED_MPS, abs=1.0)
    assert abs(s.pos_ned_m[1]) < 1e-6 and abs(s.euler_rad[0]) < 1e-9


def test_trim_at_another_condition_scales_with_dynamic_pressure() -> None:
    # CL_trim is about W / (q S): at 100 m/s and 5000 m the lift coefficient must rise by
    # (q_ref / q), a check of the trim against the flight condition it was asked for.
    ic = InitialCondition(pos_ned_m=(0.0, 0.0, -5000.0), airspeed_mps=100.0)
    with JSBSimPlant(params=PlantParams(initial=ic)) as p:
        t = p.trim
        rho = p.density_kgpm3()
    a = RECEIVER.aero
    t_ref = trim_numpy()
    cl = a.c_lift_0 + a.c_lift_alpha * t.alpha_rad + a.c_lift_de * t.elevator_rad
    cl_ref = a.c_lift_0 + a.c_lift_alpha * t_ref.alpha_rad + a.c_lift_de * t_ref.elevator_rad
    q_ratio = (isa(FLIGHT_ALTITUDE_M).density_kgpm3 * 120.0**2) / (rho * 100.0**2)
    assert cl / cl_ref == pytest.approx(q_ratio, rel=0.02)
    assert t.alpha_rad > t_ref.alpha_rad


def test_untrimmable_condition_raises() -> None:
    # 250 m/s at sea level: the zero-lift drag alone, CD0 q S ≈ 11.7 kN, exceeds the 8 kN engine.
    with pytest.raises(TrimError, match="beyond the actuator limits"):
        trim_rigid_body(RigidBodyModel(altitude_m=0.0), airspeed_mps=250.0)
