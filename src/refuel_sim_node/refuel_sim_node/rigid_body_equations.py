"""The receiver's state equations x_dot = f(x, u, wind) (paper §2.1), written once and compiled.

:func:`state_derivatives` is the single implementation of the equations documented in
:mod:`refuel_sim_node.rigid_body_model` (Stevens & Lewis, *Aircraft Control and Simulation*,
2nd ed., eqs. 1.7-18 to 1.7-21). It is plain arithmetic on NumPy functions, so the same source
runs three ways:

* interpreted on NumPy arrays of any dtype (one vectorised evaluation; the reference the tests
  compare the compiled kernels with);
* compiled by Numba for one point of Python floats (:func:`derivatives_point`, the RK4
  integrator's and the trim's path);
* compiled by Numba as a loop over k rows of float or complex values (:func:`derivatives_rows`,
  the batched complex-step Jacobians of the MPC's successive linearisation).

Why compiled: interpreted, the equations cost 234 NumPy ufunc calls per evaluation, and at
the MPC's 7 x 17 complex-step rows their per-call overhead (about 0.15 ms a cycle), not the
arithmetic, was the largest single item of the 2 ms cycle budget; compiled, the same rows take
about 0.03 ms (0.05 ms with the call's set-up; ``python -m refuel_ampc_node.benchmarks``).
Numba caches the machine code beside this file (``cache=True``), so only a process that finds
no cache compiles (about 6 s, once; ``scripts/bootstrap.sh`` does it at set-up), and
:func:`compile_kernels` loads or compiles up front, so that no control cycle pays for it.
"""

from __future__ import annotations

import enum
import threading
from typing import Any, NamedTuple, cast

import numba
import numpy as np
import numpy.typing as npt

from refuel_sim_node.aircraft_params import ReceiverParams

FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

class StateIndex(enum.IntEnum):
    """Positions in the state vector x (13,)."""

    U = 0
    V = 1
    W = 2
    P = 3
    Q = 4
    R = 5
    NORTH = 6
    EAST = 7
    DOWN = 8
    PHI = 9
    THETA = 10
    PSI = 11
    THRUST = 12


class InputIndex(enum.IntEnum):
    """Positions in the input vector u (4,)."""

    ELEVATOR = 0
    AILERON = 1
    RUDDER = 2
    THROTTLE = 3


N_STATES = len(StateIndex)
N_INPUTS = len(InputIndex)


class AirframeConstants(NamedTuple):
    """Every constant the equations read, flat, in SI units (a tuple Numba passes by value)."""

    density_kgpm3: float
    gravity_mps2: float
    wing_area_m2: float
    span_m: float
    chord_m: float
    mass_kg: float
    ixx_kgm2: float
    iyy_kgm2: float
    izz_kgm2: float
    ixz_kgm2: float
    #: 1 / (Ixx Izz - Ixz^2) [1/(kg^2 m^4)], the x-z symmetric inverse's common factor
    #: (Stevens & Lewis eq. 1.7-21).
    inv_gamma_per_kg2m4: float
    max_thrust_n: float
    engine_time_constant_s: float
    c_lift_0: float
    c_lift_alpha: float
    c_lift_alphadot: float
    c_lift_q: float
    c_lift_de: float
    c_drag_0: float
    c_drag_k: float
    c_side_beta: float
    c_side_r: float
    c_side_dr: float
    c_roll_beta: float
    c_roll_p: float
    c_roll_r: float
    c_roll_da: float
    c_roll_dr: float
    c_pitch_0: float
    c_pitch_alpha: float
    c_pitch_alphadot: float
    c_pitch_q: float
    c_pitch_de: float
    c_yaw_beta: float
    c_yaw_p: float
    c_yaw_r: float
    c_yaw_da: float
    c_yaw_dr: float


def airframe_constants(
    aircraft: ReceiverParams, density_kgpm3: float, gravity_mps2: float
) -> AirframeConstants:
    """The equations' constants of ``aircraft`` in air of ``density_kgpm3`` [kg/m^3] and gravity
    ``gravity_mps2`` [m/s^2]."""
    m, geo, aero, prop = aircraft.mass, aircraft.geometry, aircraft.aero, aircraft.propulsion
    gamma = m.ixx_kgm2 * m.izz_kgm2 - m.ixz_kgm2 * m.ixz_kgm2
    aero_values = {name: float(getattr(aero, name))
                   for name in AirframeConstants._fields if name.startswith("c_")}
    return AirframeConstants(
        density_kgpm3=float(density_kgpm3), gravity_mps2=float(gravity_mps2),
        wing_area_m2=geo.wing_area_m2, span_m=geo.span_m, chord_m=geo.chord_m,
        mass_kg=m.mass_kg, ixx_kgm2=m.ixx_kgm2, iyy_kgm2=m.iyy_kgm2, izz_kgm2=m.izz_kgm2,
        ixz_kgm2=m.ixz_kgm2, inv_gamma_per_kg2m4=1.0 / gamma, max_thrust_n=prop.max_thrust_n,
        engine_time_constant_s=prop.time_constant_s, **aero_values,
    )


@numba.njit(cache=True)
def body_to_ned_elements(phi: Any, theta: Any, psi: Any) -> tuple[Any, ...]:
    """The nine elements of R_b^n (3-2-1 Euler), row by row: (r11, r12, r13, r21, ..., r33)
    [-] of Euler angles [rad] (Stevens & Lewis eq. 1.3-20, transposed); scalars or arrays, float
    or complex. Compiled: the equations' kernels call it, and so does the interpreted reference
    (Numba compiles an array version for that)."""
    cph, sph = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cps, sps = np.cos(psi), np.sin(psi)
    return (cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps,
            cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps,
            -sth, sph * cth, cph * cth)


def body_to_ned_many(euler_rad: FloatArray) -> FloatArray:
    """R_b^n (k, 3, 3) of k attitudes (k, 3) [rad] (phi, theta, psi), through the compiled
    :func:`body_to_ned_elements` on contiguous columns (the one array specialisation
    :func:`compile_kernels` prepares: a strided column would make Numba load another at the first
    call, in a control cycle)."""
    e = np.asarray(euler_rad, dtype=np.float64)
    if e.ndim != 2 or e.shape[1] != 3:
        raise ValueError(f"euler_rad must be (k, 3), got {e.shape}")
    cols = np.ascontiguousarray(e.T)
    return np.stack(body_to_ned_elements(cols[0], cols[1], cols[2]), axis=-1).reshape(-1, 3, 3)


def state_derivatives(
    c: AirframeConstants, ub: Any, vb: Any, wb: Any, p: Any, q: Any, r: Any,
    phi: Any, theta: Any, psi: Any, thrust: Any,
    de: Any, da: Any, dr: Any, throttle: Any, wn: Any, we: Any, wd: Any, wake_p_radps: Any,
) -> tuple[Any, ...]:
    """The 13 state derivatives (:class:`StateIndex` order) of ground-relative body
    velocity (ub, vb, wb) [m/s], body rates (p, q, r) [rad/s], Euler angles [rad], thrust [N],
    inputs (de, da, dr) [rad] and throttle [0..1], uniform wind (wn, we, wd) NED [m/s] and the
    wake's equivalent roll rate [rad/s]; scalars or equally shaped arrays, float or complex.

    Uses only analytic operations (no abs, clip or atan2), valid for u_a > 0 (flying forwards
    through the air), so complex-step differentiation goes through. Position does not enter
    (uniform wind, constant density).
    """
    cph, sph = np.cos(phi), np.sin(phi)
    cth = np.cos(theta)
    sth = np.sin(theta)
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = body_to_ned_elements(phi, theta, psi)

    # Air-relative body velocity: V - R^T wind.
    ua = ub - (r11 * wn + r21 * we + r31 * wd)
    va = vb - (r12 * wn + r22 * we + r32 * wd)
    wa = wb - (r13 * wn + r23 * we + r33 * wd)
    vuw2 = ua * ua + wa * wa
    vuw = np.sqrt(vuw2)
    vt2 = vuw2 + va * va
    vt = np.sqrt(vt2)
    alpha = np.arctan(wa / ua)
    beta = np.arctan(va / vuw)
    ca, sa = ua / vuw, wa / vuw
    cb, sb = vuw / vt, va / vt

    qs = (0.5 * c.density_kgpm3 * c.wing_area_m2) * vt2
    half_b_over_v = (0.5 * c.span_m) / vt
    half_c_over_v = (0.5 * c.chord_m) / vt
    p_hat = (p + wake_p_radps) * half_b_over_v
    q_hat = q * half_c_over_v
    r_hat = r * half_b_over_v

    cl_wb = c.c_lift_0 + c.c_lift_alpha * alpha
    lift0 = qs * (cl_wb + c.c_lift_q * q_hat + c.c_lift_de * de)
    drag = qs * (c.c_drag_0 + c.c_drag_k * cl_wb * cl_wb)
    side = qs * (c.c_side_beta * beta + c.c_side_r * r_hat + c.c_side_dr * dr)

    m_kg = c.mass_kg
    g = c.gravity_mps2
    # Body forces per unit mass without the alphadot lift: T_w2b [-D, Y, -L] + thrust + gravity.
    ax0 = (-ca * cb * drag - ca * sb * side + sa * lift0 + thrust) / m_kg + g * r31
    ay = (-sb * drag + cb * side) / m_kg + g * r32
    az0 = (-sa * cb * drag - sa * sb * side - ca * lift0) / m_kg + g * r33
    udot0 = ax0 - (q * wb - r * vb)
    vdot = ay - (r * ub - p * wb)
    wdot0 = az0 - (p * vb - q * ub)
    # Lift from alphadot, dL = lam * alphadot, acts along (sa, 0, -ca) and changes alphadot by
    # -dL / (m vuw): alphadot = alphadot0 / (1 + lam / (m vuw)) solves it exactly.
    alphadot0 = (ua * wdot0 - wa * udot0) / vuw2
    lam = qs * c.c_lift_alphadot * half_c_over_v
    alphadot = alphadot0 / (1.0 + lam / (m_kg * vuw))
    dlift_per_m = lam * alphadot / m_kg
    udot = udot0 + sa * dlift_per_m
    wdot = wdot0 - ca * dlift_per_m

    qsb = qs * c.span_m
    roll_m = qsb * (
        c.c_roll_beta * beta + c.c_roll_p * p_hat + c.c_roll_r * r_hat
        + c.c_roll_da * da + c.c_roll_dr * dr
    )
    pitch_m = (qs * c.chord_m) * (
        c.c_pitch_0 + c.c_pitch_alpha * alpha + c.c_pitch_q * q_hat
        + c.c_pitch_alphadot * alphadot * half_c_over_v + c.c_pitch_de * de
    )
    yaw_m = qsb * (
        c.c_yaw_beta * beta + c.c_yaw_p * p_hat + c.c_yaw_r * r_hat
        + c.c_yaw_da * da + c.c_yaw_dr * dr
    )
    ixx, iyy, izz, ixz = c.ixx_kgm2, c.iyy_kgm2, c.izz_kgm2, c.ixz_kgm2
    # M - Omega x (J Omega) with J Omega = (Ixx p - Ixz r, Iyy q, Izz r - Ixz p).
    hx, hy, hz = ixx * p - ixz * r, iyy * q, izz * r - ixz * p
    m1 = roll_m - (q * hz - r * hy)
    m2 = pitch_m - (r * hx - p * hz)
    m3 = yaw_m - (p * hy - q * hx)
    pdot = (izz * m1 + ixz * m3) * c.inv_gamma_per_kg2m4
    qdot = m2 / iyy
    rdot = (ixz * m1 + ixx * m3) * c.inv_gamma_per_kg2m4

    north_dot = r11 * ub + r12 * vb + r13 * wb
    east_dot = r21 * ub + r22 * vb + r23 * wb
    down_dot = r31 * ub + r32 * vb + r33 * wb
    q_sph_r_cph = q * sph + r * cph
    phi_dot = p + (sth / cth) * q_sph_r_cph
    theta_dot = q * cph - r * sph
    psi_dot = q_sph_r_cph / cth
    thrust_dot = (c.max_thrust_n * throttle - thrust) / c.engine_time_constant_s

    return (udot, vdot, wdot, pdot, qdot, rdot, north_dot, east_dot, down_dot,
            phi_dot, theta_dot, psi_dot, thrust_dot)


#: The compiled point and row kernels, built on first use (see :func:`compile_kernels`).
_point_kernel = numba.njit(cache=True)(state_derivatives)


@numba.njit(cache=True)
def _rows_kernel(c: AirframeConstants, x: Any, u: Any, wind: Any, wake: Any, out: Any) -> None:
    for i in range(x.shape[0]):
        f = _point_kernel(c, x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5], x[i, 9],
                          x[i, 10], x[i, 11], x[i, 12], u[i, 0], u[i, 1], u[i, 2], u[i, 3],
                          wind[i, 0], wind[i, 1], wind[i, 2], wake[i])
        for j in range(N_STATES):
            out[i, j] = f[j]


def derivatives_point(
    c: AirframeConstants, x: FloatArray, u: FloatArray, wind_ned_mps: FloatArray,
    wake_p_radps: float,
) -> FloatArray:
    """x_dot (13,) at one state x (13,), input u (4,), wind (3,) NED [m/s], wake roll rate
    [rad/s]; compiled."""
    xs = np.asarray(x, dtype=np.float64).reshape(N_STATES)
    us = np.asarray(u, dtype=np.float64).reshape(N_INPUTS)
    ws = np.asarray(wind_ned_mps, dtype=np.float64).reshape(3)
    return np.array(_point_kernel(
        c, xs[0], xs[1], xs[2], xs[3], xs[4], xs[5], xs[9], xs[10], xs[11], xs[12],
        us[0], us[1], us[2], us[3], ws[0], ws[1], ws[2], float(wake_p_radps)))


def derivatives_rows(
    c: AirframeConstants,
    x: FloatArray | ComplexArray,
    u: FloatArray | ComplexArray,
    wind_ned_mps: FloatArray | ComplexArray,
    wake_p_radps: FloatArray | ComplexArray,
) -> FloatArray | ComplexArray:
    """x_dot (k, 13) of k rows: x (k, 13), u (k, 4), wind (k, 3) NED [m/s], wake roll rate
    (k,) [rad/s], float or complex (complex-step differentiation); compiled.

    The arrays are made contiguous and of one dtype (complex when any is), so the kernel has
    two specialisations, both in Numba's cache."""
    common = np.result_type(x, u, wind_ned_mps, wake_p_radps, np.float64)
    dtype = np.complex128 if np.issubdtype(common, np.complexfloating) else np.float64
    xs = np.ascontiguousarray(x, dtype=dtype)
    us = np.ascontiguousarray(u, dtype=dtype)
    ws = np.ascontiguousarray(wind_ned_mps, dtype=dtype)
    wk = np.ascontiguousarray(wake_p_radps, dtype=dtype)
    _check_rows(xs, us)
    if ws.shape != (xs.shape[0], 3) or wk.shape != (xs.shape[0],):
        raise ValueError(f"wind must be (k, 3) and the wake rate (k,); got {ws.shape} and "
                         f"{wk.shape}")
    out = np.empty((xs.shape[0], N_STATES), dtype=dtype)
    _rows_kernel(c, xs, us, ws, wk, out)
    return cast("FloatArray | ComplexArray", out)


#: Rows of :class:`PointLinearization`'s ``point`` outputs: the NED velocity of the body point
#: (3) and its NED offset from the CG, R r (3).
N_POINT_OUTPUTS = 6


@numba.njit(cache=True)
def _complex_step_kernel(c: AirframeConstants, x: Any, u: Any, wind: Any, wake: float,
                         step: float, r: Any, xdot: Any, a: Any, b: Any, point: Any,
                         d_point: Any) -> None:
    z = np.empty(N_STATES + N_INPUTS, dtype=np.complex128)
    for i in range(x.shape[0]):
        for j in range(N_STATES + N_INPUTS):
            for m in range(N_STATES):
                z[m] = x[i, m]
            for m in range(N_INPUTS):
                z[N_STATES + m] = u[i, m]
            z[j] += 1j * step
            f = _point_kernel(c, z[0], z[1], z[2], z[3], z[4], z[5], z[9], z[10], z[11], z[12],
                              z[13], z[14], z[15], z[16], wind[0], wind[1], wind[2], wake)
            # The body point r: offset R r and velocity R (V + Omega x r) (rigid-body kinematics).
            e = body_to_ned_elements(z[9], z[10], z[11])
            sx = z[0] + z[4] * r[2] - z[5] * r[1]
            sy = z[1] + z[5] * r[0] - z[3] * r[2]
            sz = z[2] + z[3] * r[1] - z[4] * r[0]
            g = (e[0] * sx + e[1] * sy + e[2] * sz, e[3] * sx + e[4] * sy + e[5] * sz,
                 e[6] * sx + e[7] * sy + e[8] * sz,
                 e[0] * r[0] + e[1] * r[1] + e[2] * r[2],
                 e[3] * r[0] + e[4] * r[1] + e[5] * r[2],
                 e[6] * r[0] + e[7] * r[1] + e[8] * r[2])
            for m in range(N_STATES):
                if j == 0:
                    xdot[i, m] = f[m].real
                if j < N_STATES:
                    a[i, m, j] = f[m].imag / step
                else:
                    b[i, m, j - N_STATES] = f[m].imag / step
            for m in range(N_POINT_OUTPUTS):
                if j == 0:
                    point[i, m] = g[m].real
                if j < N_STATES:
                    d_point[i, m, j] = g[m].imag / step


class PointLinearization(NamedTuple):
    """f(x, u) and its Jacobians at k points, with a body point's kinematics: ``xdot`` (k, 13),
    ``a`` = df/dx (k, 13, 13), ``b`` = df/du (k, 13, 4); ``point`` (k, 6): the point's NED
    velocity R (V + Omega x r) [m/s] and NED offset R r [m] from the CG; ``d_point`` (k, 6, 13):
    their partials with respect to the state (neither depends on the input)."""

    xdot: FloatArray
    a: FloatArray
    b: FloatArray
    point: FloatArray
    d_point: FloatArray


def complex_step_jacobians(
    c: AirframeConstants, x: FloatArray, u: FloatArray, wind_ned_mps: FloatArray,
    wake_p_radps: float, step: float, point_body_m: FloatArray | None = None,
) -> PointLinearization:
    """f(x, u), A = df/dx and B = df/du at k points: x (k, 13), u (k, 4), one wind (3,) NED
    [m/s] and wake roll rate [rad/s] for all; with the kinematics of the body point
    ``point_body_m`` (3,) FRD [m] (the CG when None).

    Complex-step differentiation (Squire & Trapp, SIAM Review 40(1), 1998): column j of the
    Jacobian is Im f(z + i h e_j) / h, exact to machine precision for a step ``step`` (h) far
    below every variable's scale; the k x 17 evaluations run in one compiled loop."""
    xs = np.ascontiguousarray(x, dtype=np.float64)
    us = np.ascontiguousarray(u, dtype=np.float64)
    ws = np.ascontiguousarray(wind_ned_mps, dtype=np.float64).reshape(3)
    r = (np.zeros(3) if point_body_m is None
         else np.ascontiguousarray(point_body_m, dtype=np.float64).reshape(3))
    _check_rows(xs, us)
    k = xs.shape[0]
    out = PointLinearization(np.empty((k, N_STATES)), np.empty((k, N_STATES, N_STATES)),
                             np.empty((k, N_STATES, N_INPUTS)), np.empty((k, N_POINT_OUTPUTS)),
                             np.empty((k, N_POINT_OUTPUTS, N_STATES)))
    _complex_step_kernel(c, xs, us, ws, float(wake_p_radps), float(step), r, *out)
    return out


def _check_rows(x: npt.NDArray[Any], u: npt.NDArray[Any]) -> None:
    """Raise ValueError unless x is (k, 13) and u (k, 4): the compiled loops do not check
    bounds, so a wrong shape would read past the arrays instead of failing."""
    if x.ndim != 2 or x.shape[1] != N_STATES or u.shape != (x.shape[0], N_INPUTS):
        raise ValueError(f"x must be (k, {N_STATES}) and u (k, {N_INPUTS}); got {x.shape} and "
                         f"{u.shape}")


_compiled = threading.Event()
_compile_lock = threading.Lock()


def compile_kernels(c: AirframeConstants) -> None:
    """Compile (or load from Numba's cache) every specialisation the models use, once per
    process: the float point, float rows, complex rows, the complex-step Jacobians and the
    rotation of attitude arrays."""
    if _compiled.is_set():
        return
    with _compile_lock:
        if _compiled.is_set():
            return
        x = np.zeros((1, N_STATES))
        x[0, 0] = 1.0  # u_a > 0: the equations' domain
        u = np.zeros((1, N_INPUTS))
        wind = np.zeros((1, 3))
        wake = np.zeros(1)
        derivatives_point(c, x[0], u[0], wind[0], 0.0)
        derivatives_rows(c, x, u, wind, wake)
        derivatives_rows(c, x.astype(np.complex128), u.astype(np.complex128), wind, wake)
        complex_step_jacobians(c, x, u, wind[0], 0.0, 1e-30)
        body_to_ned_many(np.zeros((1, 3)))
        _compiled.set()
