"""The wake's variation across the span rolls the receiver the way physics says.

The wind here is one straight Burnham-Hallock vortex along north, written out in this test
(V_theta(r) = Gamma / (2 pi) r / (r^2 + rc^2), paper §2.1), so the plant is tested against a
field independent of the shared wake module. With the circulation Gamma about +north (+x):

* centred on the core, the wings see the core's solid-body rotation, so the receiver rolls
  *with* the vortex: roll angle of the sign of Gamma;
* beside the core (either side) the outer, potential-vortex flow has the opposite spanwise
  gradient (the induced velocity falls off with distance), so a receiver flying into the vortex
  from either side first rolls *against* its rotation, the classic wake-encounter behaviour
  (the rolling moment reverses sign about half a span from the core).

Both plants (JSBSim and the NumPy twin) must show it, and agree.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from refuel_core.constants import FLIGHT_ALTITUDE_M, WAKE_CIRCULATION_M2PS, WAKE_CORE_RADIUS_M
from refuel_core.frames import dcm_body_to_ned
from refuel_core.records import ActuatorCommand
from refuel_sim_node.aircraft_params import RECEIVER
from refuel_sim_node.jsbsim_plant import InitialCondition, JSBSimPlant, PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant
from refuel_sim_node.wake_coupling import SpanSampler

FloatArray = npt.NDArray[np.float64]


class LineVortex:
    """Burnham-Hallock vortex along north through (east_m, down_m); circulation about +x."""

    def __init__(self, east_m: float, down_m: float, circulation_m2ps: float) -> None:
        self.east_m = east_m
        self.down_m = down_m
        self.circulation_m2ps = circulation_m2ps

    def velocity_ned_mps(self, points_ned_m: FloatArray, t_s: float) -> FloatArray:
        pts = np.atleast_2d(np.asarray(points_ned_m, dtype=float))
        de = pts[:, 1] - self.east_m
        dd = pts[:, 2] - self.down_m
        r2 = de**2 + dd**2
        # Omega x r for a rotation about +x: (0, -dd, de) / r times V_theta(r).
        k = self.circulation_m2ps / (2.0 * math.pi) / (r2 + WAKE_CORE_RADIUS_M**2)
        out = np.zeros_like(pts)
        out[:, 1] = -k * dd
        out[:, 2] = k * de
        return out


def test_line_vortex_matches_the_burnham_hallock_formula() -> None:
    v = LineVortex(0.0, 0.0, WAKE_CIRCULATION_M2PS)
    for r in (0.5, WAKE_CORE_RADIUS_M, 4.0):
        speed = np.linalg.norm(v.velocity_ned_mps(np.array([0.0, r, 0.0]), 0.0))
        expected = WAKE_CIRCULATION_M2PS / (2 * math.pi * r) * r**2 / (r**2 + WAKE_CORE_RADIUS_M**2)
        assert speed == pytest.approx(expected, rel=1e-12)
    # Rotation about +x (north): y turns into z, so east of the core the air moves down.
    assert v.velocity_ned_mps(np.array([0.0, 2.0, 0.0]), 0.0)[0, 2] > 0.0


# --- strip theory ---------------------------------------------------------------------------
def test_a_linear_spanwise_wind_is_exactly_a_roll_rate() -> None:
    sampler = SpanSampler(RECEIVER.geometry)
    y = sampler.station_y_m
    p0 = 0.37
    # w(y) = -p0 y changes each station's angle of attack like a roll rate p0.
    assert sampler.equivalent_roll_rate_of_profile(-p0 * y) == pytest.approx(p0, rel=1e-12)
    # A uniform wind (the CG value JSBSim already has) adds nothing.
    assert sampler.equivalent_roll_rate_of_profile(np.full_like(y, 4.0)) == pytest.approx(
        0.0, abs=1e-12
    )


def test_span_stations_follow_the_attitude() -> None:
    sampler = SpanSampler(RECEIVER.geometry)
    cg = np.array([10.0, 20.0, -6000.0])
    # Rolled 90° right: the right wing points down.
    pts = sampler.points_ned_m(cg, dcm_body_to_ned(math.pi / 2, 0.0, 0.0))
    np.testing.assert_allclose(pts[0], cg)
    np.testing.assert_allclose(pts[1:, 2] - cg[2], sampler.station_y_m, atol=1e-12)
    np.testing.assert_allclose(pts[1:, 1], cg[1], atol=1e-12)
    assert np.max(sampler.station_y_m) < 0.5 * RECEIVER.geometry.span_m


@pytest.mark.parametrize("offset_m", [0.0, 1.0, 3.0, 6.0, 10.0])
def test_eight_stations_resolve_the_vortex(offset_m: float) -> None:
    coarse = SpanSampler(RECEIVER.geometry, 8)
    fine = SpanSampler(RECEIVER.geometry, 256)
    vortex = LineVortex(offset_m, 0.0, WAKE_CIRCULATION_M2PS)
    level = np.eye(3)
    rates = []
    for sampler in (coarse, fine):
        pts = sampler.points_ned_m(np.zeros(3), level)
        rates.append(sampler.equivalent_roll_rate_radps(vortex.velocity_ned_mps(pts, 0.0), level))
    assert rates[0] == pytest.approx(rates[1], rel=0.1, abs=0.02)


# --- the receiver in the vortex ------------------------------------------------------------------
def _fly(
    plant_type: type[JSBSimPlant] | type[NumpyPlant],
    vortex: LineVortex,
    east_m: float,
    closing_mps: float,
    duration_s: float,
) -> list[float]:
    """Roll angles [rad] each control period, controls fixed at trim."""
    heading = math.atan2(closing_mps, 120.0) * (-1.0 if east_m > 0 else 1.0)
    ic = InitialCondition(pos_ned_m=(0.0, east_m, -FLIGHT_ALTITUDE_M), heading_rad=heading)
    plant = plant_type(params=PlantParams(initial=ic), wind=vortex)
    try:
        t = plant.trim
        command = ActuatorCommand(t.elevator_rad, 0.0, 0.0, t.throttle)
        steps = round(duration_s / plant.params.control_period_s)
        return [float(plant.step(command).euler_rad[0]) for _ in range(steps)]
    finally:
        plant.close()


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_centred_on_the_core_the_receiver_rolls_with_the_vortex(sign: float) -> None:
    vortex = LineVortex(0.0, -FLIGHT_ALTITUDE_M, sign * WAKE_CIRCULATION_M2PS)
    phi_jsbsim = _fly(JSBSimPlant, vortex, 0.0, 0.0, 0.3)
    phi_numpy = _fly(NumpyPlant, vortex, 0.0, 0.0, 0.3)
    assert np.sign(phi_jsbsim[-1]) == sign
    assert abs(phi_jsbsim[-1]) > math.radians(5.0)
    assert phi_jsbsim[-1] == pytest.approx(phi_numpy[-1], rel=0.1)


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_flying_into_the_vortex_from_either_side_rolls_against_its_rotation(
    side: float, sign: float
) -> None:
    # Start 12 m to one side, closing at 3 m/s; after 1 s the CG is still 9 m from the core,
    # outside it by more than half the 7.8 m span.
    vortex = LineVortex(0.0, -FLIGHT_ALTITUDE_M, sign * WAKE_CIRCULATION_M2PS)
    phi_jsbsim = _fly(JSBSimPlant, vortex, side * 12.0, 3.0, 1.0)
    phi_numpy = _fly(NumpyPlant, vortex, side * 12.0, 3.0, 1.0)
    assert np.sign(phi_jsbsim[-1]) == -sign
    assert abs(phi_jsbsim[-1]) > math.radians(3.0)
    assert phi_jsbsim[-1] == pytest.approx(phi_numpy[-1], rel=0.1)


def test_calm_air_does_not_roll() -> None:
    vortex = LineVortex(0.0, -FLIGHT_ALTITUDE_M, 0.0)
    phi = _fly(JSBSimPlant, vortex, 12.0, 3.0, 1.0)
    assert max(abs(p) for p in phi) < 1e-9
