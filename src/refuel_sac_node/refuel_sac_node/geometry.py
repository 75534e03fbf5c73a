"""Relative state, observation, docking gate, corridor and collision envelope (pure functions).

The environment and the inference controller both build the policy's observation here, from
typed records, so training and flight see the same numbers.

State (paper §3.1): S = [dx, dy, dz, du, dv, dw, phi, theta, psi], with (dx, dy, dz) the probe
tip minus the drogue and (du, dv, dw) the receiver's minus the drogue's velocity, both in the
tanker frame (X forward along track, Y left, Z up); phi, theta the receiver's bank and pitch; psi
the receiver's heading minus the tanker's track, wrapped to (-pi, pi].
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker
from refuel_core.records import AircraftState, DrogueState
from refuel_core.tanker import TankerTrack
from refuel_core.wind.wake import BurnhamHallockWake

from refuel_sac_node.config import CorridorParams, EnvelopeParams, GateParams, ObservationScales

FloatArray = npt.NDArray[np.float64]

#: Length of the state vector (paper §3.1).
STATE_DIM = 9
#: Length of the action vector [psi_dot_cmd, theta_dot_cmd, a_cmd] (paper §3.1).
ACTION_DIM = 3
#: Length of the relative velocity (du, dv, dw) inside the state.
VELOCITY_DIM = 3
#: Length of the policy's observation: the normalised state (9), the previous normalised
#: action (3) and the normalised relative velocity at the previous decision (3).
#: The previous action makes the observation Markov for the reward, whose smoothness term
#: -c4 ||A_t - A_{t-1}|| (paper §3.2) depends on it; without it the critic cannot tell two
#: equal states with different last actions apart (environment v4). The previous velocity
#: gives the relative acceleration (the gust-driven heave), which the vertical loop needs for
#: damping: the reference law without its heave term reaches the gate in 20 of 40 episodes
#: instead of 40 of 40 (reset seeds 300,000,300 + j, surrogate drogue), and a policy cloned
#: from it cannot reproduce that term without the previous velocity (environment v5).
OBS_DIM = STATE_DIM + ACTION_DIM + VELOCITY_DIM


class Outcome(enum.Enum):
    """How an episode step ends; anything but RUNNING is terminal (TIMEOUT is a truncation)."""

    RUNNING = "running"
    GATE = "gate"
    GATE_MISS = "gate_miss"
    CORRIDOR_EXIT = "corridor_exit"
    VORTEX_CORE = "vortex_core"
    TANKER_BODY = "tanker_body"
    HOSE = "hose"
    NUMERICAL = "numerical"
    TIMEOUT = "timeout"

    @property
    def is_collision(self) -> bool:
        """True for a breach of the collision envelope (tanker, hose, vortex core)."""
        return self in (Outcome.VORTEX_CORE, Outcome.TANKER_BODY, Outcome.HOSE)

    @property
    def is_safety_failure(self) -> bool:
        """True for the outcomes that carry R_safe (paper §3.2)."""
        return self.is_collision or self in (
            Outcome.CORRIDOR_EXIT,
            Outcome.GATE_MISS,
            Outcome.NUMERICAL,
        )


def wrap_angle_rad(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] [rad]."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def relative_state(receiver: AircraftState, drogue: DrogueState, track_rad: float) -> FloatArray:
    """The raw state (9,) [m, m, m, m/s, m/s, m/s, rad, rad, rad] of paper §3.1 (see module)."""
    rel_pos = ned_to_tanker(receiver.probe_tip_ned_m - drogue.pos_ned_m, track_rad)
    rel_vel = ned_to_tanker(receiver.vel_ned_mps - drogue.vel_ned_mps, track_rad)
    phi, theta, psi = (float(x) for x in receiver.euler_rad)
    return np.concatenate([rel_pos, rel_vel, [phi, theta, wrap_angle_rad(psi - track_rad)]]).astype(
        np.float64
    )


def normalise_state(
    state: FloatArray, scales: tuple[float, ...], clip: float
) -> npt.NDArray[np.float32]:
    """Divide the raw state (9,) by ``scales`` (9,) and clip to +/- ``clip``; float32 (9,)."""
    scaled = np.asarray(state, dtype=np.float64) / np.asarray(scales, dtype=np.float64)
    return np.clip(scaled, -clip, clip).astype(np.float32)


def policy_input(
    state: FloatArray,
    previous_action: npt.ArrayLike,
    previous_velocity_mps: npt.ArrayLike | None,
    scales: tuple[float, ...],
    clip: float,
) -> npt.NDArray[np.float32]:
    """The policy's input (15,) float32: the raw state (9,) normalised by ``scales`` (9,) and
    clipped to +/- ``clip``, the previous normalised action (3,) clipped to [-1, 1], and the
    relative velocity (du, dv, dw) [m/s] of the previous decision (3,) normalised by the
    velocity scales and clipped (None: the current one, as at an episode's first decision)."""
    s = np.asarray(state, dtype=np.float64).reshape(STATE_DIM)
    prev = np.clip(np.asarray(previous_action, dtype=np.float64).reshape(ACTION_DIM), -1.0, 1.0)
    vel = (
        s[3:6]
        if previous_velocity_mps is None
        else np.asarray(previous_velocity_mps, dtype=np.float64).reshape(VELOCITY_DIM)
    )
    vel_scaled = np.clip(vel / np.asarray(scales[3:6], dtype=np.float64), -clip, clip)
    return np.concatenate(
        [normalise_state(s, scales, clip), prev.astype(np.float32), vel_scaled.astype(np.float32)]
    )


def observation(
    receiver: AircraftState,
    drogue: DrogueState,
    track_rad: float,
    scales: ObservationScales,
    previous_action: npt.ArrayLike = (0.0, 0.0, 0.0),
    previous_velocity_mps: npt.ArrayLike | None = None,
) -> npt.NDArray[np.float32]:
    """The policy's input (15,) float32 (:func:`policy_input` of :func:`relative_state`)."""
    return policy_input(
        relative_state(receiver, drogue, track_rad),
        previous_action,
        previous_velocity_mps,
        scales.as_tuple(),
        scales.clip,
    )


def gate_status(state: FloatArray, gate: GateParams) -> Outcome:
    """GATE when the raw state (9,) is inside the aligned docking gate (range, lateral, vertical,
    heading and closure tolerances all met); GATE_MISS when the probe has come within
    ``overrun_range_m`` without being aligned or has passed the drogue's plane; RUNNING
    otherwise (including inside the gate range while still aligning)."""
    dx, dy, dz, du = (float(state[i]) for i in range(4))
    rng = math.sqrt(dx * dx + dy * dy + dz * dz)
    if rng > gate.range_m:
        return Outcome.RUNNING
    closure = du  # dx < 0 behind the drogue: closing means d(dx)/dt = du > 0
    aligned = (
        abs(dy) <= gate.lateral_tol_m
        and abs(dz) <= gate.vertical_tol_m
        and abs(float(state[8])) <= gate.heading_tol_rad
        and gate.closure_min_mps <= closure <= gate.closure_max_mps
        and dx < 0.0
    )
    if aligned:
        return Outcome.GATE
    if rng <= gate.overrun_range_m or dx >= 0.0:
        return Outcome.GATE_MISS
    return Outcome.RUNNING


def in_corridor(state: FloatArray, corridor: CorridorParams) -> bool:
    """True while the probe (raw state (9,)) lies in the approach corridor box."""
    dx, dy, dz = float(state[0]), float(state[1]), float(state[2])
    return (
        -corridor.behind_max_m <= dx <= corridor.ahead_max_m
        and abs(dy) <= corridor.half_width_m
        and -corridor.below_max_m <= dz <= corridor.above_max_m
    )


def _point_segment_distances_m(point: FloatArray, polyline: FloatArray) -> float:
    """Smallest distance [m] from ``point`` (3,) to the polyline (M, 3) (M >= 1)."""
    if polyline.shape[0] == 1:
        return float(np.linalg.norm(polyline[0] - point))
    a = polyline[:-1]
    d = polyline[1:] - a
    dd = np.einsum("ij,ij->i", d, d)
    t = np.where(dd > 0.0, np.einsum("ij,ij->i", point - a, d) / np.where(dd > 0.0, dd, 1.0), 0.0)
    closest = a + np.clip(t, 0.0, 1.0)[:, None] * d
    return float(np.sqrt(np.min(np.einsum("ij,ij->i", closest - point, closest - point))))


@dataclass(frozen=True)
class EnvelopeCheck:
    """Distances [m] to each part of the collision envelope (positive = clear) and the verdict."""

    vortex_clearance_m: float
    hose_clearance_m: float
    tanker_clearance_m: float
    outcome: Outcome


def envelope_check(
    cg_ned_m: FloatArray,
    t_s: float,
    drogue: DrogueState,
    tanker: TankerTrack,
    wake: BurnhamHallockWake | None,
    envelope: EnvelopeParams,
) -> EnvelopeCheck:
    """Check the receiver's CG (3,) NED [m] against the collision envelope at ``t_s``.

    Vortex cores: cross-flow distance to each core axis (``wake.core_distances_m``, the cores of
    :class:`BurnhamHallockWake` in the CG's own cross-flow plane) minus ``vortex_radius_m``.
    Hose: distance to the polyline through ``drogue.hose_points_ned_m`` (or to the drogue alone
    when the record carries no hose points) minus ``hose_clearance_m``. Tanker: distance outside
    the fuselage cylinder and the wing slab (tanker frame). The first breach found, in the order
    vortex, tanker, hose, gives the outcome.
    """
    cg = np.asarray(cg_ned_m, dtype=np.float64).reshape(3)
    if wake is not None:
        core = float(np.min(wake.core_distances_m(cg.reshape(1, 3), t_s)))
        vortex_clear = core - envelope.vortex_radius_m
    else:
        vortex_clear = math.inf
    rel = ned_to_tanker(cg - tanker.position_ned_m(t_s), tanker.track_rad)
    x, y, z = float(rel[0]), float(rel[1]), float(rel[2])
    # Fuselage: a cylinder about the X axis from -aft to +fwd.
    x_clamped = min(max(x, -envelope.fuselage_aft_m), envelope.fuselage_fwd_m)
    fus = math.sqrt((x - x_clamped) ** 2 + y * y + z * z) - envelope.fuselage_radius_m
    # Wing: an axis-aligned slab (signed distance of a box).
    half = np.array(
        [0.5 * envelope.wing_chord_m, envelope.wing_half_span_m, 0.5 * envelope.wing_thickness_m]
    )
    q = np.abs(np.array([x, y, z])) - half
    wing = float(np.linalg.norm(np.maximum(q, 0.0)) + min(float(np.max(q)), 0.0))
    tanker_clear = min(fus, wing)
    hose_pts = np.asarray(drogue.hose_points_ned_m, dtype=np.float64)
    if hose_pts.ndim != 2 or hose_pts.shape[0] == 0:
        hose_pts = np.asarray(drogue.pos_ned_m, dtype=np.float64).reshape(1, 3)
    hose_clear = _point_segment_distances_m(cg, hose_pts) - envelope.hose_clearance_m
    if vortex_clear < 0.0:
        outcome = Outcome.VORTEX_CORE
    elif tanker_clear < 0.0:
        outcome = Outcome.TANKER_BODY
    elif hose_clear < 0.0:
        outcome = Outcome.HOSE
    else:
        outcome = Outcome.RUNNING
    return EnvelopeCheck(vortex_clear, hose_clear, tanker_clear, outcome)
