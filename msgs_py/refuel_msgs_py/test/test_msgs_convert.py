"""Record <-> message conversion: the NED/FRD -> ENU/FLU boundary, checked numerically."""

from __future__ import annotations

import math

import numpy as np
import pytest
import refuel_msgs_py as rm
from refuel_core.records import ActuatorCommand, AircraftState, ControllerStatus, DrogueState
from refuel_msgs_py import convert

from refuel_core import frames


def aircraft(rng: np.random.Generator) -> AircraftState:
    euler = rng.uniform([-0.5, -0.3, -np.pi], [0.5, 0.3, np.pi])
    vel_ned = rng.normal(size=3) + [120.0, 0.0, 0.0]
    r = frames.dcm_body_to_ned(*euler)
    return AircraftState(
        t_s=12.34, pos_ned_m=rng.normal(size=3) * 100 + [0, 0, -6000], vel_ned_mps=vel_ned,
        vel_body_mps=r.T @ vel_ned, euler_rad=euler, rates_body_radps=rng.normal(size=3) * 0.1,
        airspeed_mps=120.5, alpha_rad=0.05, beta_rad=-0.01, surfaces_rad=np.array([-0.03, 0.01, 0.002]),
        throttle=0.6, wind_ned_mps=rng.normal(size=3), probe_tip_ned_m=rng.normal(size=3) + [0, 0, -6000],
    )


def test_aircraft_round_trip_and_frames() -> None:
    rng = np.random.default_rng(7)
    for _ in range(20):
        rec = aircraft(rng)
        msg = convert.aircraft_state_to_msg(rec, step=42)
        # ENU: x east = NED y; z up = -NED z.
        assert msg.position_map_m.x == pytest.approx(rec.pos_ned_m[1])
        assert msg.position_map_m.z == pytest.approx(-rec.pos_ned_m[2])
        assert msg.body_rates_flu_radps.y == pytest.approx(-rec.rates_body_radps[1])
        back = convert.aircraft_state_from_msg(rm.deserialize("refuel_msgs/msg/AircraftState", rm.serialize(msg)))
        assert back is not None
        for name in ("pos_ned_m", "vel_ned_mps", "vel_body_mps", "euler_rad", "rates_body_radps",
                     "surfaces_rad", "wind_ned_mps", "probe_tip_ned_m"):
            assert np.allclose(getattr(back, name), getattr(rec, name), atol=1e-9), name
        assert back.t_s == pytest.approx(rec.t_s, abs=1e-9)
        # The quaternion and the Euler angles in the message describe the same attitude.
        assert np.allclose(frames.euler_ned_from_quat_enu(
            [msg.orientation_map.x, msg.orientation_map.y, msg.orientation_map.z, msg.orientation_map.w]),
            rec.euler_rad, atol=1e-9)


def test_non_finite_messages_are_rejected() -> None:
    msg = convert.aircraft_state_to_msg(aircraft(np.random.default_rng(1)), step=1)
    msg.airspeed_mps = math.nan
    assert convert.aircraft_state_from_msg(msg) is None
    d = convert.drogue_state_to_msg(
        DrogueState(1.0, np.array([1.0, 2.0, -3.0]), np.zeros(3), 10.0, np.zeros((3, 3))), 1, False)
    d.velocity_map_mps.x = math.inf
    assert convert.drogue_state_from_msg(d) is None


def test_drogue_pose_and_state() -> None:
    pts = np.array([[0.0, 0.0, -6000.0], [-10.0, 1.0, -5995.0]])
    rec = DrogueState(3.0, pts[-1], np.array([120.0, 0.5, -0.2]), 1500.0, pts)
    pose = convert.drogue_pose_msg(rec)
    assert pose.header.frame_id == "map"
    assert (pose.pose.position.x, pose.pose.position.y, pose.pose.position.z) == (1.0, -10.0, 5995.0)
    assert np.allclose(convert.pose_position_ned(pose), rec.pos_ned_m)
    pose.header.frame_id = "base_link"
    assert convert.pose_position_ned(pose) is None  # wrong frame: rejected, not misread
    back = convert.drogue_state_from_msg(convert.drogue_state_to_msg(rec, 5, True))
    assert back is not None and np.allclose(back.hose_points_ned_m, pts) and back.tension_n == 1500.0


def test_command_status_codes_round_trip() -> None:
    cmd = ActuatorCommand(0.1, -0.2, 0.05, 0.7)
    for status in ControllerStatus:
        msg = convert.command_to_msg(cmd, t_s=1.0, step=3, source="ampc", status=status, saturated=True)
        rec, st = convert.command_from_msg(msg)
        assert rec == cmd and st is status and msg.saturated and msg.source == "ampc"
    msg.status = 200
    assert convert.command_from_msg(msg)[1] is ControllerStatus.FAILED


def test_odometry_twist_is_body_flu() -> None:
    # Flying east, level: body-forward speed 120 m/s regardless of heading.
    odom = convert.odometry_msg(0.0, "receiver", np.zeros(3), np.array([0.0, 120.0, 0.0]),
                                np.array([0.0, 0.0, np.pi / 2]), np.array([0.0, 0.0, 0.1]))
    assert odom.twist.twist.linear.x == pytest.approx(120.0)
    assert abs(odom.twist.twist.linear.y) < 1e-9
    assert odom.twist.twist.angular.z == pytest.approx(-0.1)  # FRD yaw rate right = FLU -z
