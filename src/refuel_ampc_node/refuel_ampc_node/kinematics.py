"""Rotation kinematics of the probe tip, with analytic derivatives (used by the prediction model).

R = R_b^n(phi, theta, psi) is the 3-2-1 body(FRD)-to-NED rotation of
:func:`refuel_core.frames.dcm_body_to_ned`, R = Rz(psi) Ry(theta) Rx(phi) (Stevens, Lewis and
Johnson, *Aircraft Control and Simulation*, 3rd ed., eq. 1.3-20, transposed). The probe tip at
body offset r moves with the inertial velocity R (V + Omega x r), V the body-axis ground velocity
and Omega the body rates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def skew(v: FloatArray) -> FloatArray:
    """Cross-product matrix [v]x (3, 3): skew(a) @ b = a x b."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rx(a: float) -> tuple[FloatArray, FloatArray]:
    c, s = np.cos(a), np.sin(a)
    return (np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]),
            np.array([[0.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]]))


def _ry(a: float) -> tuple[FloatArray, FloatArray]:
    c, s = np.cos(a), np.sin(a)
    return (np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]),
            np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]]))


def _rz(a: float) -> tuple[FloatArray, FloatArray]:
    c, s = np.cos(a), np.sin(a)
    return (np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
            np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]]))


def dcm_and_partials(euler_rad: FloatArray) -> tuple[FloatArray, FloatArray]:
    """R (3, 3) and its partials dR/d(phi, theta, psi) stacked as (3, 3, 3) (first index: angle)."""
    rx, drx = _rx(float(euler_rad[0]))
    ry, dry = _ry(float(euler_rad[1]))
    rz, drz = _rz(float(euler_rad[2]))
    rzy = rz @ ry
    r = rzy @ rx
    partials = np.stack([rzy @ drx, rz @ dry @ rx, drz @ ry @ rx])
    return r, partials


def dcm_and_partials_many(euler_rad: FloatArray) -> tuple[FloatArray, FloatArray]:
    """R (k, 3, 3) and dR/d(phi, theta, psi) (k, 3, 3, 3) of k attitudes (k, 3) [rad], element
    by element (the matrix products of the general form cost about 40 us per attitude)."""
    cf, sf = np.cos(euler_rad[:, 0]), np.sin(euler_rad[:, 0])
    ct, st = np.cos(euler_rad[:, 1]), np.sin(euler_rad[:, 1])
    cp, sp = np.cos(euler_rad[:, 2]), np.sin(euler_rad[:, 2])
    zero = np.zeros_like(cf)
    cp_st, sp_st = cp * st, sp * st
    # One array from one list (R, dR/dphi, dR/dtheta, dR/dpsi, row-major): one allocation.
    flat = np.stack([
        cp * ct, cp_st * sf - sp * cf, cp_st * cf + sp * sf,
        sp * ct, sp_st * sf + cp * cf, sp_st * cf - cp * sf,
        -st, ct * sf, ct * cf,
        zero, cp_st * cf + sp * sf, -cp_st * sf + sp * cf,
        zero, sp_st * cf - cp * sf, -sp_st * sf - cp * cf,
        zero, ct * cf, -ct * sf,
        -cp_st, cp * ct * sf, cp * ct * cf,
        -sp_st, sp * ct * sf, sp * ct * cf,
        -ct, -st * sf, -st * cf,
        -sp * ct, -sp_st * sf - cp * cf, -sp_st * cf + cp * sf,
        cp * ct, cp_st * sf - sp * cf, cp_st * cf + sp * sf,
        zero, zero, zero,
    ], axis=1).reshape(-1, 4, 3, 3)
    return flat[:, 0], flat[:, 1:]


@dataclass(frozen=True)
class TipKinematics:
    """Everything the prediction model needs of the probe tip at k states: the rotation R
    (k, 3, 3), the tip's NED velocity (k, 3) [m/s], the velocity's partials with respect to V,
    Omega and the Euler angles (each (k, 3, 3)) and the partial of the NED offset R r
    (k, 3, 3)."""

    r: FloatArray
    velocity_ned_mps: FloatArray
    d_vel: FloatArray
    d_rates: FloatArray
    d_euler: FloatArray
    d_offset_euler: FloatArray


def tip_kinematics(euler_rad: FloatArray, vel_body_mps: FloatArray,
                   rates_body_radps: FloatArray, tip_body_m: FloatArray) -> TipKinematics:
    """:class:`TipKinematics` of k states from one evaluation of R and its partials: Euler
    angles, body velocities and body rates each (k, 3); the tip's body offset (3,) [m]."""
    r, partials = dcm_and_partials_many(euler_rad)
    # V + Omega x r = V - [r]x Omega, (k, 3) (np.cross costs more than the product here).
    skew_tip = skew(tip_body_m)
    s = vel_body_mps - rates_body_radps @ skew_tip.T
    # dR/d(angle a) s for all a at once: (k, 3, 3, 3) @ (k, 1, 3, 1) -> (k, 3 angles, 3 rows).
    d_euler = (partials @ s[:, None, :, None])[..., 0]
    d_offset = partials @ tip_body_m
    return TipKinematics(
        r=r, velocity_ned_mps=(r @ s[:, :, None])[..., 0], d_vel=r, d_rates=-r @ skew_tip,
        d_euler=np.swapaxes(d_euler, 1, 2), d_offset_euler=np.swapaxes(d_offset, 1, 2),
    )


def tip_velocity_ned(euler_rad: FloatArray, vel_body_mps: FloatArray, rates_body_radps: FloatArray,
                     tip_body_m: FloatArray) -> FloatArray:
    """Inertial velocity of the body point ``tip_body_m`` (3,) [m/s, NED]."""
    r, _ = dcm_and_partials(euler_rad)
    return r @ (vel_body_mps + np.cross(rates_body_radps, tip_body_m))


def tip_velocity_jacobians(
    euler_rad: FloatArray, vel_body_mps: FloatArray, rates_body_radps: FloatArray,
    tip_body_m: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Partials of the tip's NED velocity R (V + Omega x r) with respect to V, Omega and the Euler
    angles, each (3, 3)."""
    r, partials = dcm_and_partials(euler_rad)
    s = vel_body_mps + np.cross(rates_body_radps, tip_body_m)
    d_vel = r
    # Omega x r = -[r]x Omega.
    d_rates = -r @ skew(tip_body_m)
    d_euler = np.einsum("kij,j->ik", partials, s)
    return d_vel, d_rates, d_euler


def tip_offset_jacobian(euler_rad: FloatArray, tip_body_m: FloatArray) -> FloatArray:
    """Partial of the NED tip offset R r with respect to the Euler angles (3, 3)."""
    _, partials = dcm_and_partials(euler_rad)
    return np.einsum("kij,j->ik", partials, tip_body_m)
