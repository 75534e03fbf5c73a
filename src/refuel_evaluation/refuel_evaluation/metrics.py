"""Docking metrics (DESIGN §5), computed from a recorded bag or from in-process records.

Definitions (all in the tanker frame X fwd, Y left, Z up, probe tip minus drogue):

* **success**: a DockingEvent of kind CONTACT with ``success`` (the probe crossed the capture
  plane within the capture radius at a closure speed in the window), and no breakaway;
* **terminal miss / closure**: radial miss distance and closure speed of the first crossing of
  the capture plane (DockingEvent), NaN when the probe never crossed it;
* **docking phase**: the whole run for a docking-only run; for a FULL mission, from the first
  sample within the handover range (10 m) until the range exceeds it plus the mode switch's
  hysteresis again (:func:`docking_phase`). Every figure below is taken over it;
* **success under the paper's rule** (:attr:`DockingMetrics.success_paper_rule`): the first
  crossing of the capture plane is within the lock-on tolerance (0.3 m), whatever the closure
  speed and whatever happens after it (the paper's criterion, reported beside ours); it holds
  whenever ``success`` does;
* **tracking RMSE** over the window ``[t0 + window_start_s, t_end]`` of the docking phase (t0 =
  its first step, t_end = first crossing or end of run): Y and Z against the drogue (zero error), X
  against the planned closure profile (:class:`refuel_core.closure.ClosureProfile`, the profile
  the AMPC plans and the baselines track): anchored at X(t0), starting from the initial closure
  speed (rate at t0 of a least-squares quadratic through X over the first ``V0_FIT_S``,
  clipped to 0..V_c) and ramping at
  ``accel_mps2`` to V_c = ``closure_mps`` (defaults: the planned 0.8 m/s and 0.5 m/s^2); an
  un-ramped profile X(t0) + V_c (t - t0) would charge every controller the ramp's lag
  (V_c^2 / (2 a), 2.5 m for 1 m/s at 0.2 m/s^2) as tracking error; the same errors over the
  whole docking phase ``[t0, t_end]`` (handover transient included) are the **full-phase RMSE**;
* **max transient overshoot Y/Z** (our definition of DESIGN §5's figure): the reference of Y
  and Z is 0 (the drogue); with s0 the sign of the initial error (at t0), the overshoot is the
  largest excursion beyond the reference on the far side, max(-s0 e(t), 0), over the docking
  phase [t0, t_end] after the error first crosses zero; 0 when it never crosses (an error that
  only decays has no overshoot) and the largest |e| when it starts exactly at 0;
* **pitch variance**: variance of the pitch angle over the window [deg^2], reported as its
  standard deviation [deg] too;
* **control energy** J_u = integral of (delta_e^2 + delta_a^2 + delta_r^2) dt of the commanded
  surfaces [rad^2 s];
* **saturation rate**: share of cycles whose command exceeds +-25 deg or 60 deg/s (before the
  actuators clip it).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.closure import (
    PLANNED_CLOSURE_ACCEL_MPS2,
    PLANNED_CLOSURE_SPEED_MPS,
    ClosureProfile,
)
from refuel_core.constants import (
    CAPTURE_RADIUS_M,
    HANDOVER_RANGE_M,
    MODE_SWITCH_HYSTERESIS_M,
    SURFACE_LIMIT_RAD,
    SURFACE_RATE_LIMIT_RADPS,
)
from refuel_core.frames import enu_to_ned, euler_ned_from_quat_enu, ned_to_tanker
from refuel_core.rejections import (
    DIAGNOSTICS_HARDWARE_ID,
    DIAGNOSTICS_TOPIC,
    REJECTED_CAUSE_PREFIX,
    REJECTED_TOTAL_KEY,
)
from refuel_core.statistics import wilson_interval  # re-exported: the one implementation
from refuel_core.trace import BREAKAWAY_SOURCE, RunTrace
from refuel_msgs_py.gen.refuel_msgs import DockingEvent
from refuel_recording.bag_reader import Bag, open_bag

FloatArray = npt.NDArray[np.float64]

#: Default closure speed of the X reference profile [m/s]: the planned one (refuel_core.closure).
DEFAULT_CLOSURE_MPS = PLANNED_CLOSURE_SPEED_MPS
#: Default ramp of the X reference profile [m/s^2]: the planned one (refuel_core.closure).
DEFAULT_CLOSURE_ACCEL_MPS2 = PLANNED_CLOSURE_ACCEL_MPS2
#: Span at the start of the run over which the initial closure speed is fitted [s]: 10 steps of
#: 20 ms, long enough to average the 50 Hz sampling, short against the 1.6 s ramp.
V0_FIT_S = 0.2
#: Default start of the RMSE window after the first step [s] (lets the handover transient pass).
DEFAULT_WINDOW_START_S = 2.0
#: Relative tolerance on limits when counting saturation (float round-off of clipped commands).
_LIMIT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class DockingMetrics:
    """Per-run metrics; see the module docstring for each definition."""

    success: bool
    crossed: bool
    miss_distance_m: float
    closure_speed_mps: float
    breakaway: bool
    breakaway_reason: str
    time_to_dock_s: float
    rmse_x_m: float
    rmse_y_m: float
    rmse_z_m: float
    overshoot_y_m: float
    overshoot_z_m: float
    pitch_std_deg: float
    energy_rad2s: float
    saturation_rate: float
    duration_s: float
    rmse_full_x_m: float = math.nan
    rmse_full_y_m: float = math.nan
    rmse_full_z_m: float = math.nan

    @property
    def success_paper_rule(self) -> bool:
        """The paper's success: lock-on within the capture radius at the first crossing, the
        closure speed and a later breakaway notwithstanding (module docstring)."""
        return self.crossed and self.miss_distance_m <= CAPTURE_RADIUS_M

    def as_dict(self) -> dict[str, float | bool | str]:
        """Plain dict (for CSV/JSON)."""
        return asdict(self)


def saturation_rate(surfaces_cmd_rad: FloatArray, dt_s: FloatArray) -> float:
    """Share of cycles (C,) whose surface command (C, 3) exceeds the magnitude or rate limit."""
    if len(surfaces_cmd_rad) == 0:
        return 0.0
    over_mag = np.any(np.abs(surfaces_cmd_rad) > SURFACE_LIMIT_RAD * (1 + _LIMIT_TOLERANCE), axis=1)
    rate = np.zeros_like(over_mag)
    if len(surfaces_cmd_rad) > 1:
        steps = np.abs(np.diff(surfaces_cmd_rad, axis=0))
        limit = SURFACE_RATE_LIMIT_RADPS * dt_s[:, None] * (1 + 1e-6)
        rate[1:] = np.any(steps > limit, axis=1)
    return float(np.mean(over_mag | rate))


def initial_closure_mps(t_s: FloatArray, x_m: FloatArray, fit_s: float = V0_FIT_S) -> float:
    """Initial closure speed [m/s]: dX/dt at t0 of a least-squares quadratic through X (T,) over
    t (T,) in [t0, t0 + fit_s] (a quadratic, so the ramp's own acceleration does not bias it; a
    line through two samples, 0 with fewer)."""
    span = t_s <= t_s[0] + fit_s
    n = int(np.count_nonzero(span))
    if n < 2:
        return 0.0
    degree = 2 if n >= 3 else 1
    return float(np.polyfit(t_s[span] - t_s[0], x_m[span], degree)[degree - 1])


def closure_reference(
    trace: RunTrace,
    closure_mps: float = DEFAULT_CLOSURE_MPS,
    accel_mps2: float = DEFAULT_CLOSURE_ACCEL_MPS2,
) -> ClosureProfile:
    """The planned X profile of a run: anchored at its first sample (module docstring)."""
    t, x = trace.t_s, trace.rel_tanker_m[:, 0]
    return ClosureProfile(
        t0_s=float(t[0]), x0_m=float(x[0]), v0_mps=initial_closure_mps(t, x),
        closure_speed_mps=closure_mps, accel_mps2=accel_mps2,
    )


def transient_overshoot(err: FloatArray) -> float:
    """Largest excursion (T,) -> [m] beyond the zero reference on the side opposite the initial
    error, after the first zero crossing (module docstring); 0 if it never crosses."""
    if err.size == 0:
        return 0.0
    s0 = float(np.sign(err[0]))
    if s0 == 0.0:
        return float(np.max(np.abs(err)))
    beyond = -s0 * err
    crossed = np.flatnonzero(beyond >= 0.0)
    if crossed.size == 0:
        return 0.0
    return float(np.max(beyond[crossed[0]:]))


def docking_phase(trace: RunTrace) -> RunTrace:
    """The docking phase of a run: the whole trace when it starts within the handover range plus
    the mode switch's hysteresis (a docking-only run, which starts at the handover point),
    otherwise (a FULL mission, which starts with the rendezvous 50 m out) from the first sample
    within the handover range up to the first sample beyond the hysteresis again (where the mode
    switch hands back to the rendezvous); the whole trace when the probe never got there."""
    ranges = np.linalg.norm(trace.rel_tanker_m, axis=1)
    hand_back_m = HANDOVER_RANGE_M + MODE_SWITCH_HYSTERESIS_M
    if len(ranges) == 0 or ranges[0] <= hand_back_m:
        return trace
    inside = np.flatnonzero(ranges <= HANDOVER_RANGE_M)
    if inside.size == 0:
        return trace
    k0 = int(inside[0])
    beyond = np.flatnonzero(ranges[k0:] > hand_back_m)
    k1 = k0 + int(beyond[0]) if beyond.size else len(ranges)
    t0, t1 = float(trace.t_s[k0]), float(trace.t_s[k1 - 1])
    c0 = int(np.searchsorted(trace.command_t_s, t0 - 1e-9))
    c1 = int(np.searchsorted(trace.command_t_s, t1 + 1e-9))
    commands = trace.controller_commands
    return replace(
        trace,
        t_s=trace.t_s[k0:k1],
        rel_tanker_m=trace.rel_tanker_m[k0:k1],
        pitch_rad=trace.pitch_rad[k0:k1],
        command_t_s=trace.command_t_s[c0:c1],
        surfaces_cmd_rad=trace.surfaces_cmd_rad[c0:c1],
        controller_commands=commands if commands < 0 else min(max(commands - c0, 0), c1 - c0),
    )


def compute_metrics(
    trace: RunTrace,
    closure_mps: float = DEFAULT_CLOSURE_MPS,
    window_start_s: float = DEFAULT_WINDOW_START_S,
    accel_mps2: float = DEFAULT_CLOSURE_ACCEL_MPS2,
) -> DockingMetrics:
    """Metrics of one run trace over its :func:`docking_phase` (definitions in the module
    docstring)."""
    trace = docking_phase(trace)
    t = trace.t_s
    if len(t) == 0:
        raise ValueError("empty run trace")
    t0 = float(t[0])
    t_end = trace.crossing_t_s if math.isfinite(trace.crossing_t_s) else float(t[-1])
    phase = t <= t_end
    window = (t >= t0 + window_start_s) & phase
    if not np.any(window):
        window = phase
    rel = trace.rel_tanker_m
    x_ref = closure_reference(trace, closure_mps, accel_mps2).position_m(t)
    err = rel[window] - np.column_stack([x_ref, np.zeros_like(t), np.zeros_like(t)])[window]
    rmse = np.sqrt(np.mean(err**2, axis=0))
    err_full = rel[phase] - np.column_stack([x_ref, np.zeros_like(t), np.zeros_like(t)])[phase]
    rmse_full = np.sqrt(np.mean(err_full**2, axis=0))
    pitch = np.degrees(trace.pitch_rad[window])
    dt_cmd = np.diff(trace.command_t_s) if len(trace.command_t_s) > 1 else np.zeros(0)
    energy = (
        float(np.sum(np.sum(trace.surfaces_cmd_rad[:-1] ** 2, axis=1) * dt_cmd))
        if len(dt_cmd)
        else 0.0
    )
    success = trace.contact and not trace.breakaway
    return DockingMetrics(
        success=success,
        crossed=trace.crossed,
        miss_distance_m=trace.miss_distance_m,
        closure_speed_mps=trace.closure_speed_mps,
        breakaway=trace.breakaway,
        breakaway_reason=trace.breakaway_reason,
        time_to_dock_s=(trace.crossing_t_s - t0) if success else math.nan,
        rmse_x_m=float(rmse[0]),
        rmse_y_m=float(rmse[1]),
        rmse_z_m=float(rmse[2]),
        overshoot_y_m=transient_overshoot(rel[phase, 1]),
        overshoot_z_m=transient_overshoot(rel[phase, 2]),
        pitch_std_deg=float(np.std(pitch)) if len(pitch) else math.nan,
        energy_rad2s=energy,
        saturation_rate=saturation_rate(
            trace.surfaces_cmd_rad[: trace.n_controller_commands()],
            dt_cmd[: max(trace.n_controller_commands() - 1, 0)],
        ),
        duration_s=float(t[-1] - t0),
        rmse_full_x_m=float(rmse_full[0]),
        rmse_full_y_m=float(rmse_full[1]),
        rmse_full_z_m=float(rmse_full[2]),
    )


def run_of_bag(bag: Bag) -> int | None:
    """The run identity of the bag's own graph: the one its sim stamped on most receiver states
    (None for a bag without /receiver/state or from before run identities)."""
    if "/receiver/state" not in bag.topics:
        return None
    counts: Counter[int] = Counter(
        int(getattr(m.message, "run_id", 0)) for m in bag.messages(topics=["/receiver/state"])
    )
    return counts.most_common(1)[0][0] if counts else None


def trace_from_bag(path: str | Path, tanker_track_rad: float | None = None) -> RunTrace:
    """Read a mission bag into a :class:`RunTrace` (BagError for unreadable bags).

    The docking errors are taken in the tanker frame of ``tanker_track_rad`` (clockwise from
    north [rad]); None reads the track from the bag's first ``/tanker/odom`` (its yaw), and 0
    when the bag has none."""
    receiver: dict[int, tuple[float, FloatArray, float]] = {}
    drogue: dict[int, FloatArray] = {}
    commands: dict[int, tuple[float, FloatArray, str]] = {}
    event = None
    breakaway_reason = ""
    track_from_bag: float | None = None
    with open_bag(path) as bag:
        topics = ["/receiver/state", "/drogue/state", "/receiver/actuator_cmd", "/refuel/event",
                  "/tanker/odom"]
        run_id = run_of_bag(bag)
        for m in bag.messages(topics=[t for t in topics if t in bag.topics]):
            msg = m.message
            if run_id is not None and getattr(msg, "run_id", run_id) != run_id:
                continue  # another graph's or a foreign writer's message on our topics
            if m.topic == "/tanker/odom":
                if track_from_bag is None:
                    q = msg.pose.pose.orientation
                    track_from_bag = float(euler_ned_from_quat_enu([q.x, q.y, q.z, q.w])[2])
                continue
            if m.topic == "/receiver/state":
                p = msg.probe_tip_map_m
                stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                receiver[int(msg.step)] = (stamp, enu_to_ned([p.x, p.y, p.z]), float(msg.pitch_rad))
            elif m.topic == "/drogue/state":
                p = msg.position_map_m
                drogue[int(msg.step)] = enu_to_ned([p.x, p.y, p.z])
            elif m.topic == "/receiver/actuator_cmd":
                stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
                commands[int(msg.step)] = (
                    stamp,
                    np.array([msg.elevator_rad, msg.aileron_rad, msg.rudder_rad]),
                    msg.source,
                )
            elif m.topic == "/refuel/event":
                if msg.kind == DockingEvent.KIND_BREAKAWAY:
                    breakaway_reason = breakaway_reason or msg.reason
                elif event is None:
                    event = msg
    steps = sorted(set(receiver) & set(drogue))
    if not steps:
        raise ValueError(f"bag {path} holds no matching receiver and drogue states")
    t = np.array([receiver[k][0] for k in steps])
    if tanker_track_rad is None:
        tanker_track_rad = 0.0 if track_from_bag is None else track_from_bag
    rel = ned_to_tanker(np.array([receiver[k][1] - drogue[k] for k in steps]), tanker_track_rad)
    pitch = np.array([receiver[k][2] for k in steps])
    cmd_steps = sorted(commands)
    crossing_t = math.nan
    if event is not None:
        crossing_t = event.header.stamp.sec + event.header.stamp.nanosec * 1e-9
    return RunTrace(
        t_s=t,
        rel_tanker_m=rel,
        pitch_rad=pitch,
        command_t_s=np.array([commands[k][0] for k in cmd_steps]),
        surfaces_cmd_rad=np.array([commands[k][1] for k in cmd_steps]).reshape(-1, 3),
        contact=bool(event is not None and event.success),
        crossed=event is not None,
        miss_distance_m=float(event.miss_distance_m) if event is not None else math.nan,
        closure_speed_mps=float(event.closure_speed_mps) if event is not None else math.nan,
        breakaway=bool(breakaway_reason),
        breakaway_reason=breakaway_reason,
        crossing_t_s=crossing_t,
        controller_commands=_first_breakaway([commands[k][2] for k in cmd_steps], len(cmd_steps)),
    )


def _first_breakaway(sources: list[str], default: int) -> int:
    """Index of the first command the mode switch issued itself (``source`` "breakaway")."""
    return next((i for i, s in enumerate(sources) if s == BREAKAWAY_SOURCE), default)


def format_metrics(metrics: DockingMetrics) -> str:
    """A short human-readable summary."""
    m = metrics
    lines = [
        f"docking success:      {'yes' if m.success else 'no'}"
        + (f" (breakaway: {m.breakaway_reason})" if m.breakaway else ""),
        f"terminal miss:        {m.miss_distance_m:.3f} m at closure {m.closure_speed_mps:.2f} m/s"
        if m.crossed
        else "terminal miss:        probe never crossed the capture plane",
        f"time to dock:         {m.time_to_dock_s:.2f} s",
        f"tracking RMSE X/Y/Z:  {m.rmse_x_m:.3f} / {m.rmse_y_m:.3f} / {m.rmse_z_m:.3f} m",
        f"overshoot Y / Z:      {m.overshoot_y_m:.3f} / {m.overshoot_z_m:.3f} m",
        f"pitch std:            {m.pitch_std_deg:.3f} deg",
        f"control energy J_u:   {m.energy_rad2s:.4f} rad^2 s",
        f"saturation rate:      {100 * m.saturation_rate:.1f} % of cycles",
        f"duration:             {m.duration_s:.2f} s",
    ]
    return "\n".join(lines)


#: The keys of a run's summary object (:func:`run_summary`; ``refuel mission --json``,
#: ``summary.json``, ``refuel evaluate --json``), each described there.
RUN_SUMMARY_KEYS = (
    "success",
    "success_paper_rule",
    "crossed",
    "miss_distance_m",
    "closure_normal_mps",
    "closure_tanker_x_mps",
    "rmse_m",
    "rmse_full_phase_m",
    "rmse_window_start_s",
    "max_overshoot_m",
    "pitch_std_deg",
    "energy_rad2_s",
    "saturation_rate",
    "time_to_dock_s",
    "breakaway",
    "breakaway_cause",
    "duration_s",
    "interrupted",
    "bag",
)


def run_summary(
    metrics: DockingMetrics,
    closure_normal_mps: float,
    bag: str | None,
    interrupted: bool | None = False,
    window_start_s: float = DEFAULT_WINDOW_START_S,
) -> dict[str, Any]:
    """A run's summary as plain JSON values (:data:`RUN_SUMMARY_KEYS`, non-finite numbers as
    None): ``success`` (ours: capture radius and closure window, no breakaway) and
    ``success_paper_rule`` (lock-on within the radius at the crossing, any closure); the first
    crossing's radial ``miss_distance_m`` [m] and closure speeds [m/s] along the capture plane's
    normal (``closure_normal_mps``, what success is judged on) and along the tanker's X
    (``closure_tanker_x_mps``), None without a crossing; ``rmse_m`` {x, y, z} [m] over the window
    from ``rmse_window_start_s`` [s] after the handover to the crossing and ``rmse_full_phase_m``
    over the whole docking phase; ``max_overshoot_m`` {y, z} [m]; ``pitch_std_deg`` [deg];
    ``energy_rad2_s`` [rad^2 s]; ``saturation_rate`` [share of cycles]; ``time_to_dock_s`` [s]
    from the handover, None unless docked; ``breakaway`` and its ``breakaway_cause`` (None
    without one); ``duration_s`` [s] of the docking phase; ``interrupted`` (None: not known) and
    ``bag`` (the bag folder, None: none)."""
    m = metrics
    summary: dict[str, Any] = {
        "success": m.success,
        "success_paper_rule": m.success_paper_rule,
        "crossed": m.crossed,
        "miss_distance_m": m.miss_distance_m,
        "closure_normal_mps": closure_normal_mps if m.crossed else math.nan,
        "closure_tanker_x_mps": m.closure_speed_mps,
        "rmse_m": {"x": m.rmse_x_m, "y": m.rmse_y_m, "z": m.rmse_z_m},
        "rmse_full_phase_m": {"x": m.rmse_full_x_m, "y": m.rmse_full_y_m, "z": m.rmse_full_z_m},
        "rmse_window_start_s": window_start_s,
        "max_overshoot_m": {"y": m.overshoot_y_m, "z": m.overshoot_z_m},
        "pitch_std_deg": m.pitch_std_deg,
        "energy_rad2_s": m.energy_rad2s,
        "saturation_rate": m.saturation_rate,
        "time_to_dock_s": m.time_to_dock_s,
        "breakaway": m.breakaway,
        "breakaway_cause": m.breakaway_reason if m.breakaway else None,
        "duration_s": m.duration_s,
        "interrupted": interrupted,
        "bag": bag,
    }
    return json_safe(summary)


def json_safe(value: Any) -> Any:
    """``value`` (dicts, lists, tuples, scalars) with every non-finite float as None and tuples
    as lists, for strict JSON."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def closure_normal_from_bag(bag: str | Path) -> float:
    """Closure speed [m/s] of the first crossing recorded in ``bag`` along the capture plane's
    normal (what success is judged on; refuel_drogue_node.capture): with s_k the probe tip's
    distance ahead of the plane at step k, along the drogue axis of step k (the x axis of
    ``/drogue_pose`` points forward, against the axis), closure = (s_{k-1} - s_k) / dt for the
    step k of the first contact/miss ``/refuel/event``. NaN when the bag lacks what it needs."""
    from refuel_core.frames import dcm_from_quat

    crossing_kinds = (DockingEvent.KIND_CONTACT, DockingEvent.KIND_MISS)
    probe: dict[int, tuple[float, FloatArray]] = {}
    drogue: dict[int, tuple[tuple[int, int], FloatArray]] = {}
    axis_at: dict[tuple[int, int], FloatArray] = {}
    event_step: int | None = None
    topics = ["/receiver/state", "/drogue/state", "/drogue_pose", "/refuel/event"]
    with open_bag(bag) as reader:
        for m in reader.messages(topics=[t for t in topics if t in reader.topics]):
            msg = m.message
            if m.topic == "/refuel/event":
                if event_step is None and msg.kind in crossing_kinds:
                    event_step = int(msg.step)
                continue
            stamp = (int(msg.header.stamp.sec), int(msg.header.stamp.nanosec))
            if m.topic == "/receiver/state":
                p = msg.probe_tip_map_m
                probe[int(msg.step)] = (stamp[0] + stamp[1] * 1e-9, enu_to_ned([p.x, p.y, p.z]))
            elif m.topic == "/drogue/state":
                p = msg.position_map_m
                drogue[int(msg.step)] = (stamp, enu_to_ned([p.x, p.y, p.z]))
            else:
                q = msg.pose.orientation
                forward_enu = dcm_from_quat([q.x, q.y, q.z, q.w])[:, 0]
                axis_at[stamp] = -enu_to_ned(forward_enu)
    if event_step is None:
        return math.nan
    ahead: list[tuple[float, float]] = []
    for k in (event_step - 1, event_step):
        if k not in probe or k not in drogue or drogue[k][0] not in axis_at:
            return math.nan
        t_k, tip = probe[k]
        stamp, centre = drogue[k]
        ahead.append((t_k, float(np.dot(tip - centre, axis_at[stamp]))))
    (t_prev, s_prev), (t_now, s_now) = ahead
    return (s_prev - s_now) / (t_now - t_prev) if t_now > t_prev else math.nan


__all__: Sequence[str] = (
    "RUN_SUMMARY_KEYS",
    "DockingMetrics",
    "RunTrace",
    "closure_normal_from_bag",
    "closure_reference",
    "compute_metrics",
    "format_metrics",
    "json_safe",
    "run_summary",
    "saturation_rate",
    "trace_from_bag",
    "transient_overshoot",
    "wilson_interval",
)


def rejections_from_bag(path: str | Path) -> dict[str, dict[str, int]]:
    """Refused inputs per node and cause, from the last ``/diagnostics`` report of each node in
    the bag (:class:`refuel_graph.lockstep.RejectionReporter`): ``{node: {cause: count}}`` with
    ``"total"`` among the causes. Reports of other runs' nodes on the domain are not told apart
    here (their names equal ours); the launch refuses a second graph on one domain."""
    last: dict[str, dict[str, int]] = {}
    with open_bag(path) as bag:
        if DIAGNOSTICS_TOPIC not in bag.topics:
            return {}
        for m in bag.messages(topics=[DIAGNOSTICS_TOPIC]):
            for status in m.message.status:
                if status.hardware_id != DIAGNOSTICS_HARDWARE_ID:
                    continue
                counts: dict[str, int] = {}
                for kv in status.values:
                    if kv.key == REJECTED_TOTAL_KEY:
                        counts["total"] = int(kv.value)
                    elif kv.key.startswith(REJECTED_CAUSE_PREFIX):
                        counts[kv.key[len(REJECTED_CAUSE_PREFIX):]] = int(kv.value)
                last[status.name] = counts
    return last
