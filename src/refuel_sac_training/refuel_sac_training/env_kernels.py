"""Compiled per-tick arithmetic of :class:`~refuel_sac_training.env.RendezvousEnv` (Numba).

One environment decision is ten tracker/plant/drogue ticks; after each tick the environment
checks the tick's outcome (finite records, the collision envelope, the docking gate, the
corridor), and before each tick the guidance tracker turns the decision into surface demands.
Interpreted, those two were about 150 us and 40 us of each 390 us tick (issue 19's profile of
one full-hose episode): some 40 small NumPy calls per tick on (3,) and (21, 3) arrays. This
module holds compiled twins of them:

* :func:`tick_outcome` - :meth:`RendezvousEnv._tick_outcome`'s checks after the plant's own
  divergence flag: ``AircraftState.is_finite`` and ``DrogueState.is_finite``, then
  :func:`refuel_sac_node.geometry.envelope_check` (vortex cores as
  :meth:`BurnhamHallockWake.core_distances_m`, tanker fuselage and wing, hose polyline), then
  :func:`~refuel_sac_node.geometry.gate_status` and :func:`~refuel_sac_node.geometry.in_corridor`
  on the state relative to the true drogue
  (:func:`~refuel_sac_node.geometry.relative_state`);
* :func:`tracker_step` - :meth:`refuel_sac_node.guidance_tracker.GuidanceTracker.step`, with
  :class:`CompiledTracker` holding its memory (references, integrators, last demand);
* :func:`surrogate_point` and :func:`surrogate_update` - the training surrogate drogue's tick
  (:class:`~refuel_sac_training.drogue_models.SurrogateDrogue`: the tanker-frame maps of its
  gust target, lag and hose points; the turbulence itself is still sampled by the wind field).

They are twins, not replacements: the interpreted functions stay the definition (the inference
node flies them), ``RendezvousEnv(reference=True)`` runs them, and
``test/test_env_kernels.py`` compares both, check by check and over whole episodes. The
arithmetic is the same expressions in the same order; the tracker's demands are equal to the
bit. Where NumPy takes a product through BLAS (``@``, ``norm``) or ``einsum`` the kernels write
the three-term sums out, which may round the last bit differently off the default track (on a
north track every frame map is exact); the outcome's distances only decide a verdict against a
threshold, and the observation and the reward are still built by ``geometry`` and ``reward``.

Numba caches the machine code beside this file (``cache=True``, as the wind and hose kernels
do); :func:`compile_kernels` loads or compiles it once per process.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numba
import numpy as np
import numpy.typing as npt
from refuel_core.constants import G0_MPS2
from refuel_core.records import ActuatorCommand, AircraftState
from refuel_core.tanker import TankerTrack
from refuel_core.wind.wake import BurnhamHallockWake
from refuel_sac_node.geometry import Outcome
from refuel_sac_node.guidance_tracker import GuidanceTracker

from refuel_sac_node.config import CorridorParams, EnvelopeParams, GateParams

FloatArray = npt.NDArray[np.float64]

#: :func:`tick_outcome`'s verdicts, by code.
OUTCOME_CODES: tuple[Outcome, ...] = (
    Outcome.RUNNING,
    Outcome.NUMERICAL,
    Outcome.VORTEX_CORE,
    Outcome.TANKER_BODY,
    Outcome.HOSE,
    Outcome.GATE,
    Outcome.GATE_MISS,
    Outcome.CORRIDOR_EXIT,
)

# Layout of tick_outcome's constants (one float64 array, built by outcome_constants).
_C_COS, _C_SIN = 0, 1  # the tanker track's cos and sin (NumPy's, as frames.ned_to_tanker)
_C_VEL = 2  # 2..4: the tanker's NED velocity [m/s]
_C_BASE_Z = 5  # -altitude [m] (the tanker's reference point at t = 0 is (0, 0, -h))
_C_VORTEX_R, _C_HOSE_CLEAR = 6, 7
_C_FUS_FWD, _C_FUS_AFT, _C_FUS_R = 8, 9, 10
_C_HALF = 11  # 11..13: the wing slab's half extents (chord / 2, half span, thickness / 2)
_C_GATE = 14  # 14..20: range, lateral, vertical, heading, closure min, closure max, overrun
_C_CORR = 21  # 21..25: behind max, ahead max, half width, below max, above max
_C_HAS_WAKE = 26
_C_WAKE_V, _C_WAKE_SINK, _C_WAKE_HALF = 27, 28, 29
_C_WAKE_WING0 = 30  # 30..32: the wing station's tanker-frame coordinates at t = 0
_C_WAKE_COLS = 33  # 33..41: NED -> tanker-coordinate columns (3, 3), row-major
N_OUTCOME_CONSTANTS = 42

# Layout of tracker_step's constants and memory.
(_T_DT, _T_MAX_BANK, _T_BANK_GAIN, _T_MAX_ROLL_RATE, _T_K_ROLL_RATE, _T_LEAD, _T_MIN_PITCH,
 _T_MAX_PITCH, _T_PITCH_GAIN, _T_K_PITCH_RATE, _T_K_YAW_RATE, _T_K_SIDESLIP, _T_SPEED_LEAD,
 _T_THR_PER_ACCEL, _T_SPEED_GAIN, _T_LIM, _T_RATE_STEP, _T_THR_MIN, _T_THR_MAX,
 _T_K_PITCH_INT, _T_K_BANK_INT, _T_SPEED_INT, _T_COS, _T_SIN, _T_G0) = range(25)
N_TRACKER_CONSTANTS = 25
_M_THETA_REF, _M_SPEED_REF, _M_DE_INT, _M_DA_INT, _M_DR_INT, _M_THR_INT, _M_LAST = range(7)
N_TRACKER_MEMORY = 10


@numba.njit(cache=True)
def _finite(a: Any) -> bool:
    for v in a.ravel():
        if not np.isfinite(v):
            return False
    return True


@numba.njit(cache=True)
def _norm3(x: float, y: float, z: float) -> float:
    return math.sqrt(x * x + y * y + z * z)


@numba.njit(cache=True)
def envelope_clearances(cg: Any, t_s: float, drogue_pos: Any, hose_pts: Any, c: Any,
                        out: Any) -> None:
    """``out`` (3,) = (vortex, tanker, hose) clearances [m] of the CG ``cg`` (3,) NED at
    ``t_s`` (geometry.envelope_check; ``hose_pts`` (M, 3), M = 0: the drogue alone)."""
    # Vortex cores: BurnhamHallockWake.core_distances_m of the one point.
    if c[_C_HAS_WAKE] != 0.0:
        q = np.empty(3)
        for j in range(3):
            q[j] = (cg[0] * c[_C_WAKE_COLS + j] + cg[1] * c[_C_WAKE_COLS + 3 + j]
                    + cg[2] * c[_C_WAKE_COLS + 6 + j])
            q[j] -= c[_C_WAKE_WING0 + j]
        q0 = c[_C_WAKE_V] * t_s - q[0]
        d = max(q0, 0.0)
        dz = q[2] + c[_C_WAKE_SINK] * d
        port = math.hypot(q[1] - c[_C_WAKE_HALF], dz)
        stbd = math.hypot(q[1] - (-c[_C_WAKE_HALF]), dz)
        out[0] = min(port, stbd) - c[_C_VORTEX_R]
    else:
        out[0] = math.inf
    # Tanker: fuselage cylinder and wing slab in the tanker frame.
    r0 = cg[0] - (0.0 + c[_C_VEL] * t_s)
    r1 = cg[1] - (0.0 + c[_C_VEL + 1] * t_s)
    r2 = cg[2] - (c[_C_BASE_Z] + c[_C_VEL + 2] * t_s)
    cs, sn = c[_C_COS], c[_C_SIN]
    x = r0 * cs + r1 * sn + r2 * 0.0
    y = r0 * sn + r1 * -cs + r2 * 0.0
    z = r0 * 0.0 + r1 * 0.0 + r2 * -1.0
    x_clamped = min(max(x, -c[_C_FUS_AFT]), c[_C_FUS_FWD])
    fus = math.sqrt((x - x_clamped) ** 2 + y * y + z * z) - c[_C_FUS_R]
    qx = abs(x) - c[_C_HALF]
    qy = abs(y) - c[_C_HALF + 1]
    qz = abs(z) - c[_C_HALF + 2]
    wing = _norm3(max(qx, 0.0), max(qy, 0.0), max(qz, 0.0)) + min(max(qx, qy, qz), 0.0)
    out[1] = min(fus, wing)
    # Hose: the polyline through the hose points (or the drogue alone).
    m = hose_pts.shape[0]
    if m == 0:
        dist = _norm3(drogue_pos[0] - cg[0], drogue_pos[1] - cg[1], drogue_pos[2] - cg[2])
    elif m == 1:
        dist = _norm3(hose_pts[0, 0] - cg[0], hose_pts[0, 1] - cg[1], hose_pts[0, 2] - cg[2])
    else:
        best = math.inf
        for i in range(m - 1):
            a0, a1, a2 = hose_pts[i, 0], hose_pts[i, 1], hose_pts[i, 2]
            d0 = hose_pts[i + 1, 0] - a0
            d1 = hose_pts[i + 1, 1] - a1
            d2 = hose_pts[i + 1, 2] - a2
            dd = d0 * d0 + d1 * d1 + d2 * d2
            if dd > 0.0:
                t = ((cg[0] - a0) * d0 + (cg[1] - a1) * d1 + (cg[2] - a2) * d2) / dd
            else:
                t = 0.0
            t = min(max(t, 0.0), 1.0)
            e0 = (a0 + t * d0) - cg[0]
            e1 = (a1 + t * d1) - cg[1]
            e2 = (a2 + t * d2) - cg[2]
            s = e0 * e0 + e1 * e1 + e2 * e2
            if s < best:
                best = s
        dist = math.sqrt(best)
    out[2] = dist - c[_C_HOSE_CLEAR]


@numba.njit(cache=True)
def tick_outcome(t_s: float, airspeed: float, alpha: float, beta: float, throttle: float,
                 pos: Any, vel: Any, vel_body: Any, euler: Any, rates: Any, surfaces: Any,
                 wind: Any, probe: Any, d_t: float, d_tension: float, d_pos: Any, d_vel: Any,
                 hose_pts: Any, heading_err_abs: float, c: Any, work: Any) -> int:
    """The tick's verdict as an index into :data:`OUTCOME_CODES` (see the module docstring);
    ``heading_err_abs`` = |wrap(psi - track)| [rad] (read only when the records are finite),
    ``c`` the constants of :func:`outcome_constants`, ``work`` (3,) receives the clearances."""
    scalars_finite = (np.isfinite(t_s) and np.isfinite(airspeed) and np.isfinite(alpha)
                      and np.isfinite(beta) and np.isfinite(throttle))
    if not (scalars_finite and _finite(pos) and _finite(vel) and _finite(vel_body)
            and _finite(euler) and _finite(rates) and _finite(surfaces) and _finite(wind)
            and _finite(probe)):
        return 1
    if not (np.isfinite(d_t) and np.isfinite(d_tension) and _finite(d_pos) and _finite(d_vel)):
        return 1
    envelope_clearances(pos, t_s, d_pos, hose_pts, c, work)
    if work[0] < 0.0:
        return 2
    if work[1] < 0.0:
        return 3
    if work[2] < 0.0:
        return 4
    # The state relative to the true drogue (geometry.relative_state's first four entries).
    cs, sn = c[_C_COS], c[_C_SIN]
    p0, p1, p2 = probe[0] - d_pos[0], probe[1] - d_pos[1], probe[2] - d_pos[2]
    dx = p0 * cs + p1 * sn + p2 * 0.0
    dy = p0 * sn + p1 * -cs + p2 * 0.0
    dz = p0 * 0.0 + p1 * 0.0 + p2 * -1.0
    v0, v1, v2 = vel[0] - d_vel[0], vel[1] - d_vel[1], vel[2] - d_vel[2]
    du = v0 * cs + v1 * sn + v2 * 0.0
    # gate_status
    rng = math.sqrt(dx * dx + dy * dy + dz * dz)
    g = _C_GATE
    if rng <= c[g]:
        aligned = (abs(dy) <= c[g + 1] and abs(dz) <= c[g + 2] and heading_err_abs <= c[g + 3]
                   and c[g + 4] <= du and du <= c[g + 5] and dx < 0.0)
        if aligned:
            return 5
        if rng <= c[g + 6] or dx >= 0.0:
            return 6
    # in_corridor
    k = _C_CORR
    if not (-c[k] <= dx and dx <= c[k + 1] and abs(dy) <= c[k + 2]
            and -c[k + 3] <= dz and dz <= c[k + 4]):
        return 7
    return 0


def outcome_constants(
    tanker: TankerTrack,
    wake: BurnhamHallockWake | None,
    envelope: EnvelopeParams,
    gate: GateParams,
    corridor: CorridorParams,
) -> FloatArray:
    """:func:`tick_outcome`'s constants (:data:`N_OUTCOME_CONSTANTS`,), from the same values and
    with the same operations as the interpreted checks (the wake's as its constructor)."""
    c = np.zeros(N_OUTCOME_CONSTANTS)
    track = tanker.track_rad
    c[_C_COS], c[_C_SIN] = np.cos(track), np.sin(track)
    c[_C_VEL:_C_VEL + 3] = tanker.velocity_ned_mps
    c[_C_BASE_Z] = -tanker.altitude_m
    c[_C_VORTEX_R], c[_C_HOSE_CLEAR] = envelope.vortex_radius_m, envelope.hose_clearance_m
    c[_C_FUS_FWD], c[_C_FUS_AFT] = envelope.fuselage_fwd_m, envelope.fuselage_aft_m
    c[_C_FUS_R] = envelope.fuselage_radius_m
    c[_C_HALF:_C_HALF + 3] = (
        0.5 * envelope.wing_chord_m, envelope.wing_half_span_m, 0.5 * envelope.wing_thickness_m
    )
    c[_C_GATE:_C_GATE + 7] = (
        gate.range_m, gate.lateral_tol_m, gate.vertical_tol_m, gate.heading_tol_rad,
        gate.closure_min_mps, gate.closure_max_mps, gate.overrun_range_m,
    )
    c[_C_CORR:_C_CORR + 5] = (
        corridor.behind_max_m, corridor.ahead_max_m, corridor.half_width_m,
        corridor.below_max_m, corridor.above_max_m,
    )
    if wake is not None:
        wt, wp = wake.tanker, wake.params
        cw, sw = math.cos(wt.track_rad), math.sin(wt.track_rad)
        cols = np.array([[cw, sw, 0.0], [sw, -cw, 0.0], [0.0, 0.0, -1.0]]).T
        wing_ned = wt.point_ned_m([wp.wing_offset_fwd_m, 0.0, wp.wing_offset_up_m], 0.0)
        c[_C_HAS_WAKE] = 1.0
        c[_C_WAKE_V] = wt.airspeed_mps
        c[_C_WAKE_SINK] = wp.descent_rate_mps / wt.airspeed_mps
        c[_C_WAKE_HALF] = 0.5 * wp.core_spacing_m
        c[_C_WAKE_WING0:_C_WAKE_WING0 + 3] = wing_ned @ cols
        c[_C_WAKE_COLS:_C_WAKE_COLS + 9] = cols.reshape(9)
    return c


@numba.njit(cache=True)
def tracker_step(psi_dot: float, theta_dot: float, accel: float, euler: Any, rates: Any,
                 airspeed: float, beta: float, vel_ned: Any, k: Any, mem: Any,
                 out: Any) -> bool:
    """GuidanceTracker.step: the demand (elevator, aileron, rudder, throttle) into ``out`` (4,),
    ``mem`` (:data:`N_TRACKER_MEMORY`,) updated; returns whether a limit was hit."""
    dt = k[_T_DT]
    phi, theta = euler[0], euler[1]
    p_rate, q_rate, r_rate = rates[0], rates[1], rates[2]
    v_air = max(airspeed, 1.0)
    # lateral
    phi_ref = math.atan(v_air * psi_dot / k[_T_G0])
    phi_ref = min(max(phi_ref, -k[_T_MAX_BANK]), k[_T_MAX_BANK])
    bank_err = phi_ref - phi
    p_ref = min(max(k[_T_BANK_GAIN] * bank_err, -k[_T_MAX_ROLL_RATE]), k[_T_MAX_ROLL_RATE])
    da = mem[_M_DA_INT] - k[_T_K_ROLL_RATE] * (p_ref - p_rate)
    # longitudinal
    lead = k[_T_LEAD]
    theta_ref = mem[_M_THETA_REF] + theta_dot * dt
    theta_ref = min(max(theta_ref, theta - lead, k[_T_MIN_PITCH]), theta + lead, k[_T_MAX_PITCH])
    mem[_M_THETA_REF] = theta_ref
    pitch_err = theta_ref - theta
    cos_phi = max(math.cos(phi), 0.3)
    q_ref = (theta_dot + k[_T_PITCH_GAIN] * pitch_err + r_rate * math.sin(phi)) / cos_phi
    de = mem[_M_DE_INT] - k[_T_K_PITCH_RATE] * (q_ref - q_rate)
    # rudder
    r_turn = k[_T_G0] * math.sin(phi) * math.cos(theta) / v_air
    dr = mem[_M_DR_INT] + k[_T_K_YAW_RATE] * (r_rate - r_turn) - k[_T_K_SIDESLIP] * beta
    # speed
    v_gs = vel_ned[0] * k[_T_COS] + vel_ned[1] * k[_T_SIN]
    speed_ref = mem[_M_SPEED_REF] + accel * dt
    speed_ref = min(max(speed_ref, v_gs - k[_T_SPEED_LEAD]), v_gs + k[_T_SPEED_LEAD])
    mem[_M_SPEED_REF] = speed_ref
    speed_err = speed_ref - v_gs
    thr = mem[_M_THR_INT] + k[_T_THR_PER_ACCEL] * (accel + k[_T_SPEED_GAIN] * speed_err)
    # limits
    lim = k[_T_LIM]
    raw0, raw1, raw2, raw3 = de, da, dr, thr
    lo3, hi3 = k[_T_THR_MIN], k[_T_THR_MAX]
    c0 = min(max(raw0, -lim), lim)
    c1 = min(max(raw1, -lim), lim)
    c2 = min(max(raw2, -lim), lim)
    c3 = min(max(raw3, lo3), hi3)
    step = k[_T_RATE_STEP]
    saturated = (raw0 != c0 or raw1 != c1 or raw2 != c2 or raw3 != c3
                 or abs(c0 - mem[_M_LAST]) > step or abs(c1 - mem[_M_LAST + 1]) > step
                 or abs(c2 - mem[_M_LAST + 2]) > step)
    # integrators, frozen while their output is pinned in the direction they would push
    d_de = -k[_T_K_PITCH_INT] * pitch_err * dt
    if not ((raw0 >= lim and d_de > 0.0) or (raw0 <= -lim and d_de < 0.0)):
        mem[_M_DE_INT] = min(max(mem[_M_DE_INT] + d_de, -lim), lim)
    d_da = -k[_T_K_BANK_INT] * bank_err * dt
    if not ((raw1 >= lim and d_da > 0.0) or (raw1 <= -lim and d_da < 0.0)):
        mem[_M_DA_INT] = min(max(mem[_M_DA_INT] + d_da, -lim), lim)
    d_thr = k[_T_THR_PER_ACCEL] * k[_T_SPEED_INT] * speed_err * dt
    if not ((raw3 >= hi3 and d_thr > 0.0) or (raw3 <= lo3 and d_thr < 0.0)):
        mem[_M_THR_INT] = min(max(mem[_M_THR_INT] + d_thr, lo3), hi3)
    mem[_M_LAST] = c0
    mem[_M_LAST + 1] = c1
    mem[_M_LAST + 2] = c2
    mem[_M_LAST + 3] = c3
    out[0] = c0
    out[1] = c1
    out[2] = c2
    out[3] = c3
    return saturated


class CompiledTracker:
    """:class:`GuidanceTracker`'s reset and step on :func:`tracker_step` (same gains, limits and
    period as ``tracker``, which it leaves untouched)."""

    def __init__(self, tracker: GuidanceTracker) -> None:
        p, g, act = tracker.params, tracker.gains, tracker.aircraft.actuators
        k = np.zeros(N_TRACKER_CONSTANTS)
        k[_T_DT] = tracker.dt_s
        k[_T_MAX_BANK], k[_T_BANK_GAIN] = p.max_bank_rad, p.bank_gain_per_s
        k[_T_MAX_ROLL_RATE], k[_T_K_ROLL_RATE] = p.max_roll_rate_radps, g.k_roll_rate
        k[_T_LEAD], k[_T_MIN_PITCH], k[_T_MAX_PITCH] = (
            p.max_pitch_lead_rad, p.min_pitch_rad, p.max_pitch_rad
        )
        k[_T_PITCH_GAIN], k[_T_K_PITCH_RATE] = p.pitch_gain_per_s, g.k_pitch_rate
        k[_T_K_YAW_RATE], k[_T_K_SIDESLIP] = g.k_yaw_rate, g.k_sideslip
        k[_T_SPEED_LEAD], k[_T_THR_PER_ACCEL] = p.max_speed_lead_mps, g.throttle_per_accel
        k[_T_SPEED_GAIN], k[_T_SPEED_INT] = p.speed_gain_per_s, p.speed_integral_per_s2
        k[_T_LIM] = act.surface_limit_rad
        k[_T_RATE_STEP] = act.surface_rate_limit_radps * tracker.dt_s
        k[_T_THR_MIN], k[_T_THR_MAX] = act.throttle_min, act.throttle_max
        k[_T_K_PITCH_INT], k[_T_K_BANK_INT] = g.k_pitch_integral, g.k_bank_integral
        k[_T_G0] = G0_MPS2
        self._k = k
        self._mem = np.zeros(N_TRACKER_MEMORY)
        self._out = np.zeros(4)
        compile_kernels()

    def reset(self, state: AircraftState, track_rad: float = 0.0) -> None:
        """As :meth:`GuidanceTracker.reset`."""
        track = float(track_rad)
        c, s = math.cos(track), math.sin(track)
        self._k[_T_COS], self._k[_T_SIN] = c, s
        m = self._mem
        m[_M_THETA_REF] = float(state.euler_rad[1])
        m[_M_SPEED_REF] = float(state.vel_ned_mps[0] * c + state.vel_ned_mps[1] * s)
        de, da, dr = (float(x) for x in state.surfaces_rad)
        m[_M_DE_INT], m[_M_DA_INT], m[_M_DR_INT] = de, da, dr
        m[_M_THR_INT] = float(state.throttle)
        m[_M_LAST:_M_LAST + 4] = (de, da, dr, m[_M_THR_INT])

    @property
    def references(self) -> tuple[float, float]:
        """Current (theta_ref [rad], ground-speed reference [m/s])."""
        return float(self._mem[_M_THETA_REF]), float(self._mem[_M_SPEED_REF])

    def step(
        self, psi_dot_radps: float, theta_dot_radps: float, accel_mps2: float,
        state: AircraftState,
    ) -> tuple[ActuatorCommand, bool]:
        """As :meth:`GuidanceTracker.step` for the command's three components: (demand,
        saturated)."""
        out = self._out
        saturated = tracker_step(
            psi_dot_radps, theta_dot_radps, accel_mps2, state.euler_rad,
            state.rates_body_radps, float(state.airspeed_mps), float(state.beta_rad),
            state.vel_ned_mps, self._k, self._mem, out,
        )
        e, a, r, t = out.tolist()
        return ActuatorCommand(e, a, r, t), bool(saturated)


@numba.njit(cache=True)
def _tanker_to_ned(v0: float, v1: float, v2: float, cs: float, sn: float) -> Any:
    """frames.tanker_to_ned (= ned_to_tanker: the map is its own inverse) of one vector."""
    return (v0 * cs + v1 * sn + v2 * 0.0, v0 * sn + v1 * -cs + v2 * 0.0,
            v0 * 0.0 + v1 * 0.0 + v2 * -1.0)


@numba.njit(cache=True)
def surrogate_point(t_s: float, offset: Any, delta: Any, c: Any, out: Any) -> None:
    """``out`` (3,) = TankerTrack.point_ned_m(offset + delta, t_s) (``c``: as
    :func:`surrogate_constants`)."""
    n0, n1, n2 = _tanker_to_ned(offset[0] + delta[0], offset[1] + delta[1],
                                offset[2] + delta[2], c[0], c[1])
    out[0] = (0.0 + c[2] * t_s) + n0
    out[1] = (0.0 + c[3] * t_s) + n1
    out[2] = (c[5] + c[4] * t_s) + n2


@numba.njit(cache=True)
def surrogate_update(dt: float, t_s: float, gust_ned: Any, has_gust: bool, gain: float,
                     lag_s: float, offsets: Any, weights: Any, delta: Any, delta_rate: Any,
                     c: Any, pts: Any, vel: Any) -> None:
    """SurrogateDrogue.advance's lag (when ``dt`` > 0; ``gust_ned`` (3,) the turbulence at the
    drogue, ``gain`` = trail / airspeed) on ``delta`` and ``delta_rate`` (3,) in place, then its
    hose points ``pts`` (N+1, 3) and drogue velocity ``vel`` (3,) at ``t_s``."""
    cs, sn = c[0], c[1]
    if dt > 0.0:
        if has_gust:
            _, g1, g2 = _tanker_to_ned(gust_ned[0], gust_ned[1], gust_ned[2], cs, sn)
            target1, target2 = g1 * gain, g2 * gain
        else:
            target1, target2 = 0.0, 0.0
        blend = 1.0 - math.exp(-dt / lag_s)
        new0 = delta[0] + blend * (0.0 - delta[0])  # no along-track displacement
        new1 = delta[1] + blend * (target1 - delta[1])
        new2 = delta[2] + blend * (target2 - delta[2])
        delta_rate[0] = (new0 - delta[0]) / dt
        delta_rate[1] = (new1 - delta[1]) / dt
        delta_rate[2] = (new2 - delta[2]) / dt
        delta[0], delta[1], delta[2] = new0, new1, new2
    b0, b1, b2 = 0.0 + c[2] * t_s, 0.0 + c[3] * t_s, c[5] + c[4] * t_s
    for i in range(offsets.shape[0]):
        n0, n1, n2 = _tanker_to_ned(offsets[i, 0] + weights[i] * delta[0],
                                    offsets[i, 1] + weights[i] * delta[1],
                                    offsets[i, 2] + weights[i] * delta[2], cs, sn)
        pts[i, 0] = b0 + n0
        pts[i, 1] = b1 + n1
        pts[i, 2] = b2 + n2
    r0, r1, r2 = _tanker_to_ned(delta_rate[0], delta_rate[1], delta_rate[2], cs, sn)
    vel[0] = c[2] + r0
    vel[1] = c[3] + r1
    vel[2] = c[4] + r2


def surrogate_constants(tanker: TankerTrack) -> FloatArray:
    """(6,): the track's cos and sin (NumPy's), the tanker's NED velocity, -altitude."""
    c = np.empty(6)
    c[0], c[1] = np.cos(tanker.track_rad), np.sin(tanker.track_rad)
    c[2:5] = tanker.velocity_ned_mps
    c[5] = -tanker.altitude_m
    return c


_compiled = threading.Event()
_compile_lock = threading.Lock()


def compile_kernels() -> None:
    """Compile (or load from Numba's cache) every kernel's one specialisation, once per
    process (float64 C-contiguous arrays, float scalars)."""
    if _compiled.is_set():
        return
    with _compile_lock:
        if _compiled.is_set():
            return
        v3 = np.zeros(3)
        pts = np.zeros((2, 3))
        c = np.zeros(N_OUTCOME_CONSTANTS)
        tick_outcome(0.0, 1.0, 0.0, 0.0, 0.5, v3, v3, v3, v3, v3, v3, v3, v3, 0.0, 0.0, v3, v3,
                     pts, 0.0, c, np.empty(3))
        tracker_step(0.0, 0.0, 0.0, v3, v3, 1.0, 0.0, v3, np.ones(N_TRACKER_CONSTANTS),
                     np.zeros(N_TRACKER_MEMORY), np.empty(4))
        sc = np.zeros(6)
        surrogate_point(0.0, v3, np.zeros(3), sc, np.empty(3))
        surrogate_update(1.0, 0.0, v3, True, 1.0, 1.0, pts, np.zeros(2), np.zeros(3),
                         np.zeros(3), sc, np.empty((2, 3)), np.empty(3))
        _compiled.set()
