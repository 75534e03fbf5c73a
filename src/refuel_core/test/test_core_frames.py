"""The NED/FRD <-> ENU/FLU boundary and the tanker frame, checked numerically."""

from __future__ import annotations

import numpy as np
import pytest

from refuel_core import frames


def test_ned_enu_permutation_and_involution() -> None:
    v = np.array([1.0, 2.0, 3.0])  # north, east, down
    assert np.allclose(frames.ned_to_enu(v), [2.0, 1.0, -3.0])
    rng = np.random.default_rng(1)
    batch = rng.normal(size=(50, 3))
    assert np.allclose(frames.enu_to_ned(frames.ned_to_enu(batch)), batch)
    assert np.allclose(frames.flu_to_frd(frames.frd_to_flu(batch)), batch)


def test_dcm_is_orthonormal_and_matches_euler() -> None:
    rng = np.random.default_rng(2)
    for _ in range(100):
        e = rng.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi])
        r = frames.dcm_body_to_ned(*e)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(r), 1.0)
        assert np.allclose(frames.euler_from_dcm(r), e, atol=1e-9)


def test_heading_east_points_body_x_east() -> None:
    # psi = 90 deg: nose points east. In ENU the FLU x axis must be +x (east).
    q = frames.quat_flu_to_enu(0.0, 0.0, np.pi / 2)
    r = frames.dcm_from_quat(q)
    assert np.allclose(r @ [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], atol=1e-12)
    # Body left (FLU +y) is north when flying east.
    assert np.allclose(r @ [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    # Nose up 10 deg: FLU x gains +z in ENU.
    r = frames.dcm_from_quat(frames.quat_flu_to_enu(0.0, np.radians(10.0), 0.0))
    assert (r @ [1.0, 0.0, 0.0])[2] == pytest.approx(np.sin(np.radians(10.0)))


def test_quaternion_round_trip_through_enu() -> None:
    rng = np.random.default_rng(3)
    for _ in range(100):
        e = rng.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi])
        q = frames.quat_flu_to_enu(*e)
        assert np.isclose(np.linalg.norm(q), 1.0)
        assert np.allclose(frames.euler_ned_from_quat_enu(q), e, atol=1e-9)


def test_tanker_frame_axes() -> None:
    track = np.radians(30.0)
    fwd_ned = np.array([np.cos(track), np.sin(track), 0.0])
    assert np.allclose(frames.ned_to_tanker(fwd_ned, track), [1.0, 0.0, 0.0])
    # Left of a tanker flying 30 deg is at track - 90 deg.
    left_ned = np.array([np.cos(track - np.pi / 2), np.sin(track - np.pi / 2), 0.0])
    assert np.allclose(frames.ned_to_tanker(left_ned, track), [0.0, 1.0, 0.0])
    assert np.allclose(frames.ned_to_tanker([0.0, 0.0, -1.0], track), [0.0, 0.0, 1.0])
    v = np.random.default_rng(4).normal(size=(10, 3))
    assert np.allclose(frames.tanker_to_ned(frames.ned_to_tanker(v, track), track), v)
