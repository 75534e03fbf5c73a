"""How the plant uses its wind source: what it samples, what it reports, what it does with junk.

* A uniform wind: the receiver starts in trim relative to the moving air (same alpha and
  airspeed as in calm air, ground velocity = air velocity + wind) and drifts with it.
* The wind reported in the state is the source's value at the reported CG and time.
* Same source, same commands: two plants fly bit-identical trajectories (determinism).
* A source that returns NaN is not fed to JSBSim: the plant keeps the previous wind and says so.
* The benchmark returns the metrics ``refuel bench`` expects.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from refuel_core.constants import FLIGHT_AIRSPEED_MPS
from refuel_core.records import ActuatorCommand
from refuel_sim_node.benchmarks import run_benchmarks
from refuel_sim_node.jsbsim_plant import JSBSimPlant, PlantStatus

FloatArray = npt.NDArray[np.float64]


class UniformWind:
    """The same air velocity (3,) NED [m/s] everywhere."""

    def __init__(self, wind_ned_mps: tuple[float, float, float]) -> None:
        self.wind = np.asarray(wind_ned_mps, dtype=float)

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        return np.broadcast_to(self.wind, np.atleast_2d(points_ned_m).shape).copy()


class ShearedGust:
    """A smooth, time-varying, non-uniform field: w = A sin(k north + omega t) + G east."""

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        pts = np.atleast_2d(points_ned_m)
        out = np.zeros_like(pts)
        out[:, 2] = 2.0 * np.sin(0.01 * pts[:, 0] + 0.5 * t_s) + 0.2 * pts[:, 1]
        out[:, 1] = 1.5 * np.cos(0.02 * pts[:, 0])
        return out


class BrokenAfter:
    """Calm air that returns NaN after ``t_bad_s``."""

    def __init__(self, t_bad_s: float) -> None:
        self.t_bad_s = t_bad_s

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        out = np.zeros_like(np.atleast_2d(points_ned_m))
        if t_s >= self.t_bad_s:
            out[:] = math.nan
        return out


def test_start_in_uniform_wind_is_trimmed_relative_to_the_air() -> None:
    wind = (5.0, -4.0, 2.0)
    with JSBSimPlant(wind=UniformWind(wind)) as plant, JSBSimPlant() as calm:
        s = plant.state
        np.testing.assert_allclose(s.wind_ned_mps, wind)
        assert s.airspeed_mps == pytest.approx(FLIGHT_AIRSPEED_MPS, abs=1e-6)
        assert s.alpha_rad == pytest.approx(plant.trim.alpha_rad, abs=1e-9)
        assert abs(s.beta_rad) < 1e-9
        expected_vel = calm.state.vel_ned_mps + np.array(wind)
        np.testing.assert_allclose(s.vel_ned_mps, expected_vel, atol=1e-9)


def test_flight_in_a_uniform_horizontal_wind_is_calm_air_flight_carried_by_it() -> None:
    wind = (5.0, -4.0, 0.0)
    with JSBSimPlant(wind=UniformWind(wind)) as plant, JSBSimPlant() as calm:
        t = plant.trim
        command = ActuatorCommand(t.elevator_rad, 0.0, 0.0, t.throttle)
        for _ in range(250):
            s = plant.step(command)
            c = calm.step(command)
        # In a uniform wind the flight relative to the air is the calm-air flight: the
        # positions differ by the wind times the time, the air data not at all. (Left over: the
        # centripetal relief v^2 / R of the 1e9 m flat-Earth planet differs with the ground
        # speed by ~1e-6 m/s^2, i.e. ~1e-5 m in 5 s.)
        np.testing.assert_allclose(s.pos_ned_m - c.pos_ned_m, np.array(wind) * s.t_s, atol=1e-4)
        assert s.airspeed_mps == pytest.approx(c.airspeed_mps, abs=1e-5)
        assert s.alpha_rad == pytest.approx(c.alpha_rad, abs=1e-7)
        # A uniform field has no spanwise variation, hence no wake roll.
        assert plant.wake_p_radps == pytest.approx(0.0, abs=1e-15)


def test_reported_wind_is_the_source_at_the_reported_cg_and_time() -> None:
    source = ShearedGust()
    with JSBSimPlant(wind=source) as plant:
        t = plant.trim
        for _ in range(40):
            s = plant.step(ActuatorCommand(t.elevator_rad, 0.01, 0.0, t.throttle))
        expected = source.velocity_ned_mps(s.pos_ned_m[None, :], s.t_s)[0]
        np.testing.assert_array_equal(s.wind_ned_mps, expected)
        # The lateral shear dw/de = 0.2 1/s is a roll rate of -0.2 rad/s at wings level, which
        # the plant passes on as the equivalent roll rate (small bank: cos phi ~ 1).
        assert plant.wake_p_radps == pytest.approx(-0.2 * math.cos(s.euler_rad[0]), rel=0.05)


def test_same_wind_and_commands_give_identical_trajectories() -> None:
    rng = np.random.default_rng(11)
    commands = [ActuatorCommand(*rng.uniform(-0.1, 0.1, 3), 0.3) for _ in range(150)]
    runs = []
    for _ in range(2):
        with JSBSimPlant(wind=ShearedGust()) as plant:
            runs.append(np.array([plant.step(c).probe_tip_ned_m for c in commands]))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_non_finite_wind_is_not_fed_to_jsbsim() -> None:
    with JSBSimPlant(wind=BrokenAfter(0.2)) as plant:
        t = plant.trim
        command = ActuatorCommand(t.elevator_rad, 0.0, 0.0, t.throttle)
        for _ in range(20):
            s = plant.step(command)
        assert plant.status is PlantStatus.WIND_REJECTED
        assert s.is_finite()
        np.testing.assert_array_equal(s.wind_ned_mps, np.zeros(3))
        # And it keeps flying in trim on the last good wind.
        assert abs(s.pos_ned_m[2] - plant.reset().pos_ned_m[2]) < 0.01
    with pytest.raises(ValueError, match="not finite at the start"):
        JSBSimPlant(wind=BrokenAfter(0.0))


def test_benchmark_reports_finite_plant_metrics() -> None:
    metrics = run_benchmarks(quick=True)
    for name in ("plant_step_us", "plant_rtf", "plant_step_calm_us", "plant_jacobian_us"):
        assert math.isfinite(metrics[name]) and metrics[name] > 0.0, name
    # rtf and step time describe the same loop at the 0.02 s control period.
    assert metrics["plant_rtf"] == pytest.approx(0.02 / (metrics["plant_step_us"] * 1e-6))
