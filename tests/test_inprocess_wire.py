"""The in-process runner's wire (``wire_aircraft``, ``wire_drogue``) equals the message round
trip the nodes make (``refuel_msgs_py.convert`` to the message and back), without building the
message: the same records, value for value, and None for the same inputs."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from refuel_core.records import AircraftState, DrogueState
from refuel_mission.inprocess import wire_aircraft, wire_drogue
from refuel_msgs_py import convert

FloatArray = npt.NDArray[np.float64]

#: Random records compared per test.
SAMPLES = 200
#: Hose masses of the drogue records (the shipped hose: 20 links).
HOSE_POINTS = 21
#: Lockstep step index put on the messages (the wire ignores it).
STEP = 7


def _aircraft(rng: np.random.Generator) -> AircraftState:
    """A receiver record with the scales of a docking run (some components exactly zero)."""
    def vec(scale: float) -> FloatArray:
        v = rng.normal(scale=scale, size=3)
        v[rng.random(3) < 0.1] = 0.0
        return v

    return AircraftState(
        t_s=float(rng.uniform(0.0, 90.0)),
        pos_ned_m=vec(3000.0) + np.array([0.0, 0.0, -6000.0]),
        vel_ned_mps=vec(5.0) + np.array([120.0, 0.0, 0.0]),
        vel_body_mps=vec(120.0),
        euler_rad=vec(0.2),
        rates_body_radps=vec(0.1),
        airspeed_mps=float(rng.uniform(110.0, 130.0)),
        alpha_rad=float(rng.normal(scale=0.05)),
        beta_rad=float(rng.normal(scale=0.02)),
        surfaces_rad=vec(0.1),
        throttle=float(rng.uniform(0.0, 1.0)),
        wind_ned_mps=vec(3.0),
        probe_tip_ned_m=vec(3000.0),
    )


def _drogue(rng: np.random.Generator, points: int = HOSE_POINTS) -> DrogueState:
    return DrogueState(
        t_s=float(rng.uniform(0.0, 90.0)),
        pos_ned_m=rng.normal(scale=3000.0, size=3),
        vel_ned_mps=rng.normal(scale=5.0, size=3) + np.array([120.0, 0.0, 0.0]),
        tension_n=float(rng.uniform(0.0, 3000.0)),
        hose_points_ned_m=rng.normal(scale=3000.0, size=(points, 3)),
    )


def _assert_same(a: object, b: object) -> None:
    assert type(a) is type(b)
    if a is None:
        return
    for name in a.__dataclass_fields__:  # type: ignore[attr-defined]
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape and x.dtype == y.dtype, name
            np.testing.assert_array_equal(x, y, err_msg=name)
        else:
            assert x == y and type(x) is type(y), name


def test_wire_aircraft_equals_the_message_round_trip() -> None:
    rng = np.random.default_rng(1)
    for _ in range(SAMPLES):
        state = _aircraft(rng)
        expected = convert.aircraft_state_from_msg(convert.aircraft_state_to_msg(state, STEP))
        _assert_same(wire_aircraft(state, STEP), expected)


def test_wire_drogue_equals_the_message_round_trip() -> None:
    rng = np.random.default_rng(2)
    for k in range(SAMPLES):
        state = _drogue(rng, HOSE_POINTS if k % 10 else 0)
        expected = convert.drogue_state_from_msg(convert.drogue_state_to_msg(state, STEP, False))
        _assert_same(wire_drogue(state, STEP), expected)


@pytest.mark.parametrize("field", ["pos_ned_m", "vel_ned_mps", "euler_rad", "rates_body_radps",
                                   "surfaces_rad", "wind_ned_mps", "probe_tip_ned_m",
                                   "airspeed_mps", "alpha_rad", "beta_rad", "throttle"])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
@pytest.mark.filterwarnings("ignore:invalid value encountered in matmul:RuntimeWarning")
def test_a_non_finite_receiver_does_not_arrive(field: str, bad: float) -> None:
    state = _aircraft(np.random.default_rng(3))
    value = getattr(state, field)
    if isinstance(value, np.ndarray):
        value = value.copy()
        value[1] = bad
    else:
        value = bad
    broken = AircraftState(**{**state.__dict__, field: value})
    if field == "euler_rad" and math.isinf(bad):
        # No message can hold the attitude's quaternion: both refuse the record.
        for wire in (lambda: convert.aircraft_state_to_msg(broken, STEP),
                     lambda: wire_aircraft(broken, STEP)):
            with pytest.raises(ValueError):
                wire()
        return
    assert convert.aircraft_state_from_msg(convert.aircraft_state_to_msg(broken, STEP)) is None
    assert wire_aircraft(broken, STEP) is None


@pytest.mark.parametrize("field", ["pos_ned_m", "vel_ned_mps", "tension_n"])
def test_a_non_finite_drogue_does_not_arrive(field: str) -> None:
    state = _drogue(np.random.default_rng(4))
    value = getattr(state, field)
    if isinstance(value, np.ndarray):
        value = value.copy()
        value[0] = math.nan
    else:
        value = math.nan
    broken = DrogueState(**{**state.__dict__, field: value})
    assert convert.drogue_state_from_msg(convert.drogue_state_to_msg(broken, STEP, False)) is None
    assert wire_drogue(broken, STEP) is None
