"""Frames and the one boundary between the physics frames and the published frames.

Conventions (DESIGN §3):

* Physics cores run in a local flat-earth **NED** frame (x north, y east, z down, metres) with
  **FRD** body axes; Euler angles are the aerospace 3-2-1 sequence (psi, theta, phi) [rad].
* Published messages follow REP-103/105: the world frame ``map`` is **ENU** (x east, y north,
  z up = altitude above the NED origin's datum) and bodies are **FLU**.
* Docking errors are reported in the **tanker frame**: X forward along the tanker's flight path,
  Y to the tanker's left, Z up (an FLU frame that yaws with the tanker's track but not with its
  pitch or roll), so that "+Y" and "+Z" read the same as in ROS body frames.

The NED origin sits at sea level below the scenario start, so ``z_ned = -altitude``.
All functions take and return NumPy arrays; shapes are stated per function and the last axis is
always the vector axis, so batches of shape (N, 3) work as well as single vectors (3,).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

# Permutation NED <-> ENU: (n, e, d) -> (e, n, -d). It is its own inverse.
_NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
# Body FRD <-> FLU: (f, r, d) -> (f, -r, -d). Also its own inverse.
_FRD_TO_FLU = np.diag([1.0, -1.0, -1.0])


def ned_to_enu(vec_ned: npt.ArrayLike) -> FloatArray:
    """Convert vectors (..., 3) from NED to ENU (positions, velocities or forces)."""
    return np.asarray(vec_ned, dtype=float) @ _NED_TO_ENU.T


def enu_to_ned(vec_enu: npt.ArrayLike) -> FloatArray:
    """Convert vectors (..., 3) from ENU to NED."""
    return np.asarray(vec_enu, dtype=float) @ _NED_TO_ENU.T


def frd_to_flu(vec_frd: npt.ArrayLike) -> FloatArray:
    """Convert body vectors (..., 3) from FRD to FLU (angular rates too)."""
    return np.asarray(vec_frd, dtype=float) @ _FRD_TO_FLU.T


def flu_to_frd(vec_flu: npt.ArrayLike) -> FloatArray:
    """Convert body vectors (..., 3) from FLU to FRD."""
    return np.asarray(vec_flu, dtype=float) @ _FRD_TO_FLU.T


def dcm_body_to_ned(phi_rad: float, theta_rad: float, psi_rad: float) -> FloatArray:
    """Direction cosine matrix R_b^n (3, 3) mapping FRD body vectors to NED (3-2-1 Euler)."""
    # math on scalars: this sits in every plant step, where NumPy's ufunc overhead dominates.
    cph, sph = math.cos(phi_rad), math.sin(phi_rad)
    cth, sth = math.cos(theta_rad), math.sin(theta_rad)
    cps, sps = math.cos(psi_rad), math.sin(psi_rad)
    return np.array(
        [
            [cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
            [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
            [-sth, sph * cth, cph * cth],
        ]
    )


def euler_from_dcm(r_body_to_ned: npt.ArrayLike) -> FloatArray:
    """Recover (phi, theta, psi) [rad], shape (3,), from R_b^n (3, 3)."""
    r = np.asarray(r_body_to_ned, dtype=float)
    theta = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    phi = np.arctan2(r[2, 1], r[2, 2])
    psi = np.arctan2(r[1, 0], r[0, 0])
    return np.array([phi, theta, psi])


def quat_from_dcm(r: npt.ArrayLike) -> FloatArray:
    """Unit quaternion (x, y, z, w), shape (4,), of a rotation matrix (3, 3); w >= 0."""
    m = np.asarray(r, dtype=float)
    tr = np.trace(m)
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = np.array(
            [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
        )
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-300))
        q = np.empty(4)
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
        q[3] = (m[k, j] - m[j, k]) / s
    q /= np.linalg.norm(q)
    return q if q[3] >= 0.0 else -q


def dcm_from_quat(q_xyzw: npt.ArrayLike) -> FloatArray:
    """Rotation matrix (3, 3) of a quaternion (x, y, z, w) (normalised first)."""
    x, y, z, w = np.asarray(q_xyzw, dtype=float) / np.linalg.norm(q_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_flu_to_enu(phi_rad: float, theta_rad: float, psi_rad: float) -> FloatArray:
    """Orientation quaternion (x, y, z, w) of an FLU body in ENU, from NED/FRD Euler angles [rad].

    R_flu^enu = P_ned->enu . R_frd^ned . P_flu->frd; this is what ``nav_msgs/Odometry`` carries.
    """
    r = _NED_TO_ENU @ dcm_body_to_ned(phi_rad, theta_rad, psi_rad) @ _FRD_TO_FLU
    return quat_from_dcm(r)


def euler_ned_from_quat_enu(q_xyzw: npt.ArrayLike) -> FloatArray:
    """Inverse of :func:`quat_flu_to_enu`: NED/FRD Euler angles (3,) [rad] of an ENU/FLU
    quaternion."""
    r_enu = dcm_from_quat(q_xyzw)
    return euler_from_dcm(_NED_TO_ENU @ r_enu @ _FRD_TO_FLU)


def ned_to_tanker(vec_ned: npt.ArrayLike, tanker_track_rad: float) -> FloatArray:
    """Rotate NED vectors (..., 3) into the tanker frame (X forward, Y left, Z up).

    ``tanker_track_rad`` is the tanker's ground track, clockwise from north (a NED yaw). Apply it
    to a difference of positions (e.g. probe tip minus drogue) for docking errors.
    """
    c, s = np.cos(tanker_track_rad), np.sin(tanker_track_rad)
    # Rows: forward, left, up expressed in NED.
    r = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    return np.asarray(vec_ned, dtype=float) @ r.T


def tanker_to_ned(vec_tanker: npt.ArrayLike, tanker_track_rad: float) -> FloatArray:
    """Inverse of :func:`ned_to_tanker` for vectors (..., 3)."""
    c, s = np.cos(tanker_track_rad), np.sin(tanker_track_rad)
    r = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    return np.asarray(vec_tanker, dtype=float) @ r


def rotation_from_forward(forward: npt.ArrayLike) -> FloatArray:
    """Rotation (3, 3) of an FLU frame whose x axis is ``forward`` (3,) and whose y axis is
    horizontal (no roll), expressed in the same ENU world frame (columns: fwd, left, up)."""
    fwd = np.asarray(forward, dtype=float)
    fwd = fwd / np.linalg.norm(fwd)
    left = np.cross(np.array([0.0, 0.0, 1.0]), fwd)
    left /= np.linalg.norm(left)
    return np.column_stack([fwd, left, np.cross(fwd, left)])
