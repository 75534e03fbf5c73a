"""Actuator limits and bad commands: never past ±25°, never faster than 60°/s, NaN/Inf rejected.

Checked on JSBSim at every JSBSim step (a plant whose control period is one JSBSim step) and at
the default control period, and on the NumPy twin's actuators. A non-finite command is counted
and not integrated: a plant fed NaN/Inf flies bit for bit like one fed the previous command.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.records import ActuatorCommand
from refuel_sim_node.aircraft_params import RECEIVER, Actuators, MassProperties, ReceiverParams
from refuel_sim_node.jsbsim_plant import InitialCondition, JSBSimPlant, PlantParams, PlantStatus
from refuel_sim_node.numpy_plant import NumpyPlant

LIMIT = RECEIVER.actuators.surface_limit_rad
RATE = RECEIVER.actuators.surface_rate_limit_radps
FIELDS = ("pos_ned_m", "vel_body_mps", "euler_rad", "rates_body_radps", "surfaces_rad")
#: Floating-point slack on the limits [rad]: far below any real violation (1 step = 7e-3 rad).
EPS = 1e-12


def _wild_commands(rng: np.random.Generator, n: int, hold: int) -> list[ActuatorCommand]:
    """Bang-bang demands far beyond the limits, each held ``hold`` steps (long enough to reach
    the limit), then as many random demands that jump every step."""
    out = []
    for k in range(n):
        phase = (k // hold) % 3
        if phase == 0:
            e, a, r = (math.radians(90.0), -1e6, math.radians(-400.0))
        elif phase == 1:
            e, a, r = (-math.radians(90.0), 1e6, math.radians(400.0))
        else:
            e, a, r = rng.uniform(-2.0, 2.0, 3)
        out.append(ActuatorCommand(float(e), float(a), float(r), float(rng.uniform(-3.0, 4.0))))
    return out


def _check_surfaces(history: np.ndarray, dt_s: float) -> None:
    assert np.all(np.abs(history) <= LIMIT + EPS)
    assert np.all(np.abs(np.diff(history, axis=0)) <= RATE * dt_s + EPS)


def test_jsbsim_surfaces_respect_limits_at_every_jsbsim_step() -> None:
    dt = 1.0 / 120.0
    params = PlantParams(control_period_s=dt, fdm_substeps=1)
    rng = np.random.default_rng(1)
    with JSBSimPlant(params=params) as plant:
        history = [plant.state.surfaces_rad]
        throttles = [plant.state.throttle]
        for command in _wild_commands(rng, 420, hold=70):
            s = plant.step(command)
            history.append(s.surfaces_rad)
            throttles.append(s.throttle)
        _check_surfaces(np.array(history), dt)
        # The surfaces did reach the limits and move at the full rate (the test is not vacuous).
        h = np.array(history)
        assert np.max(np.abs(h)) == pytest.approx(LIMIT, abs=1e-12)
        assert np.max(np.abs(np.diff(h, axis=0))) == pytest.approx(RATE * dt, rel=1e-9)
        assert min(throttles) >= 0.0 and max(throttles) <= 1.0
        assert plant.rejected_commands == 0
        assert plant.status is PlantStatus.OK


def test_jsbsim_surfaces_respect_limits_at_the_control_period() -> None:
    rng = np.random.default_rng(2)
    with JSBSimPlant() as plant:
        dt = plant.params.control_period_s
        history = [plant.state.surfaces_rad]
        for command in _wild_commands(rng, 150, hold=25):
            history.append(plant.step(command).surfaces_rad)
        _check_surfaces(np.array(history), dt)


def test_saturated_surface_reverses_at_once_without_windup() -> None:
    # 2 s of a +90° demand, then -25°: the surface leaves +25° in the very next control period
    # and runs down at exactly the rate limit (no integrator wound up beyond the limit).
    with JSBSimPlant() as plant:
        dt = plant.params.control_period_s
        t = plant.trim
        for _ in range(round(2.0 / dt)):
            s = plant.step(ActuatorCommand(t.elevator_rad, math.radians(90.0), 0.0, t.throttle))
        assert s.surfaces_rad[1] == pytest.approx(LIMIT, abs=1e-12)
        s = plant.step(ActuatorCommand(t.elevator_rad, -LIMIT, 0.0, t.throttle))
        assert s.surfaces_rad[1] == pytest.approx(LIMIT - RATE * dt, abs=1e-9)


def test_engine_thrust_follows_a_first_order_lag_and_stays_in_range() -> None:
    # Throttle demand 7 (beyond 1) from trim: thrust/T_max = 1 - (1 - T0) exp(-t / tau),
    # delayed by half a JSBSim step: the lag is the bilinear (Tustin) discretisation, whose step
    # response is 1 - (1 - c_a) c_b^(n-1) ≈ 1 - exp(-(n - 1/2) h / tau) at step h.
    tau = RECEIVER.propulsion.time_constant_s
    with JSBSimPlant() as plant:
        dt = plant.params.control_period_s
        half_step = 0.5 * plant.params.fdm_dt_s
        t = plant.trim
        t0 = plant.state.throttle
        samples = []
        for k in range(1, round(3.0 * tau / dt) + 1):
            s = plant.step(ActuatorCommand(t.elevator_rad, 0.0, 0.0, 7.0))
            samples.append((k * dt, s.throttle))
        for time_s, fraction in samples:
            expected = 1.0 - (1.0 - t0) * math.exp(-(time_s - half_step) / tau)
            assert fraction == pytest.approx(expected, abs=1e-4)
            assert 0.0 <= fraction <= 1.0
        assert plant.thrust_n == pytest.approx(samples[-1][1] * RECEIVER.propulsion.max_thrust_n)


@pytest.mark.parametrize(
    "bad",
    [
        ActuatorCommand(math.nan, 0.0, 0.0, 0.3),
        ActuatorCommand(0.0, math.inf, 0.0, 0.3),
        ActuatorCommand(0.0, 0.0, -math.inf, 0.3),
        ActuatorCommand(0.0, 0.0, 0.0, math.nan),
    ],
)
def test_non_finite_command_is_rejected_counted_and_not_integrated(bad: ActuatorCommand) -> None:
    with JSBSimPlant() as fed_bad, JSBSimPlant() as reference:
        t = fed_bad.trim
        good = ActuatorCommand(t.elevator_rad + 0.05, 0.1, -0.05, 0.8)
        sequence = [good] * 5 + [bad] * 20 + [good] * 5
        for k, command in enumerate(sequence):
            a = fed_bad.step(command)
            b = reference.step(good)
            # The bad command leaves the plant exactly where the previous demand takes it.
            for name in FIELDS:
                np.testing.assert_array_equal(getattr(a, name), getattr(b, name), f"{name} @ {k}")
            assert a.throttle == b.throttle
            assert a.is_finite()
        assert fed_bad.rejected_commands == 20
        assert reference.rejected_commands == 0
        assert fed_bad.last_command == good
        assert fed_bad.status is PlantStatus.OK


def test_reset_clears_the_rejection_counter() -> None:
    with JSBSimPlant() as plant:
        plant.step(ActuatorCommand(math.nan, 0.0, 0.0, 0.0))
        assert plant.rejected_commands == 1
        plant.reset()
        assert plant.rejected_commands == 0


def test_numpy_twin_actuators_obey_the_same_limits_and_rejections() -> None:
    rng = np.random.default_rng(3)
    twin = NumpyPlant(params=PlantParams(control_period_s=1.0 / 120.0, fdm_substeps=1))
    history = [twin.state.surfaces_rad]
    commands = _wild_commands(rng, 210, hold=70)
    commands[50] = ActuatorCommand(math.nan, 0.0, 0.0, 0.5)
    for command in commands:
        history.append(twin.step(command).surfaces_rad)
    _check_surfaces(np.array(history), 1.0 / 120.0)
    assert twin.rejected_commands == 1


def test_closed_plant_is_idempotent_and_refuses_to_step() -> None:
    plant = JSBSimPlant()
    plant.close()
    plant.close()
    with pytest.raises(RuntimeError, match="closed"):
        plant.step(ActuatorCommand(0.0, 0.0, 0.0, 0.5))


@pytest.mark.parametrize(
    ("factory", "match"),
    [
        (lambda: PlantParams(control_period_s=math.nan), "control_period_s"),
        (lambda: PlantParams(fdm_substeps=0), "fdm_substeps"),
        (lambda: PlantParams(control_period_s=0.1, fdm_substeps=2), "too long"),
        (lambda: PlantParams(span_stations=1), "span_stations"),
        (lambda: InitialCondition(pos_ned_m=(0.0, math.inf, -6000.0)), "pos_ned_m"),
        (lambda: InitialCondition(airspeed_mps=500.0), "airspeed_mps"),
        (lambda: MassProperties(mass_kg=-1.0), "mass_kg"),
        (lambda: MassProperties(izz_kgm2=1e6), "triangle"),
        (lambda: Actuators(surface_limit_rad=2.0), "surface_limit_rad"),
        (lambda: ReceiverParams(name="bad name"), "identifier"),
    ],
)
def test_bad_parameters_fail_loudly_at_construction(factory: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        factory()  # type: ignore[operator]


def test_other_airframe_parameters_fly_from_a_private_aircraft_file() -> None:
    # A heavier variant (a Monte Carlo draw, say) is generated into a temporary JSBSim root.
    heavy = ReceiverParams(mass=MassProperties(mass_kg=2750.0))
    with JSBSimPlant(aircraft=heavy) as plant, JSBSimPlant() as nominal:
        assert plant.mass_kg() == pytest.approx(2750.0, rel=1e-7)
        # 10 % more weight at the same dynamic pressure: about 10 % more lift coefficient.
        a = RECEIVER.aero
        cl_heavy = a.c_lift_0 + a.c_lift_alpha * plant.trim.alpha_rad
        cl_nominal = a.c_lift_0 + a.c_lift_alpha * nominal.trim.alpha_rad
        assert cl_heavy / cl_nominal == pytest.approx(1.1, rel=0.01)
