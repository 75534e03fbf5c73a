"""What a mission bag shows, in the tanker's frame: the data behind the approach and timeline plots.

:func:`picture_from_bag` reads one mission bag into a :class:`MissionPicture`: per lockstep step
the probe tip, the drogue and the whole hose relative to the tanker's reference point in the
tanker frame (X forward, Y left, Z up; DESIGN §2), the mode the switch decided with its reason,
and the command the plant flew (surfaces and throttle). Only the messages of the bag's own run
are read (the run identity the sim stamped on most receiver states), as in
:func:`refuel_evaluation.metrics.trace_from_bag`.

The tanker's position comes from ``/tanker/odom`` (interpolated to each step's stamp), so the
picture needs nothing but the bag. The vortex cores are not in the bag: the plots draw them from
the scenario's wake model when the caller has it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from refuel_core.frames import enu_to_ned, euler_ned_from_quat_enu, ned_to_tanker
from refuel_core.records import Mode
from refuel_core.tanker import TankerTrack
from refuel_core.wind.wake import BurnhamHallockWake
from refuel_msgs_py.gen.refuel_msgs import DockingEvent, ModeStatus
from refuel_recording.bag_reader import open_bag

from refuel_evaluation.metrics import run_of_bag

FloatArray = npt.NDArray[np.float64]

#: ModeStatus.mode constants in the order of :class:`refuel_core.records.Mode`.
MODE_OF_WIRE: dict[int, Mode] = {
    ModeStatus.MODE_RENDEZVOUS: Mode.RENDEZVOUS,
    ModeStatus.MODE_DOCKING: Mode.DOCKING,
    ModeStatus.MODE_CONTACT: Mode.CONTACT,
    ModeStatus.MODE_BREAKAWAY: Mode.BREAKAWAY,
}
#: Topics a picture reads.
PICTURE_TOPICS = ("/receiver/state", "/drogue/state", "/tanker/odom", "/refuel/mode",
                  "/receiver/actuator_cmd", "/refuel/event")


@dataclass(frozen=True)
class ModeSpan:
    """One stretch of a mode: from ``t0_s`` to ``t1_s`` [s], the reason of its start."""

    mode: Mode
    t0_s: float
    t1_s: float
    reason: str


@dataclass(frozen=True)
class MissionPicture:
    """A mission in the tanker frame, relative to the tanker's reference point.

    ``t_s`` (T,) sim time [s] of the steps with a receiver and a drogue state; ``probe_m``,
    ``drogue_m`` (T, 3) [m]; ``hose_m`` (T, N+1, 3) [m] every hose mass, drogue last (NaN rows
    where a step's hose has another length); ``command_t_s`` (C,) [s], ``surfaces_rad`` (C, 3)
    elevator, aileron, rudder [rad], ``throttle`` (C,) [-]; ``modes`` the mode spans in order;
    ``track_rad`` the tanker's track (clockwise from north) [rad]; ``crossing_t_s`` the first
    crossing of the capture plane (NaN: none), ``contact`` whether it latched;
    ``breakaway_reason`` the cause of a breakaway ("" none).
    """

    t_s: FloatArray
    probe_m: FloatArray
    drogue_m: FloatArray
    hose_m: FloatArray
    command_t_s: FloatArray
    surfaces_rad: FloatArray
    throttle: FloatArray
    modes: tuple[ModeSpan, ...]
    track_rad: float
    crossing_t_s: float
    contact: bool
    breakaway_reason: str

    @property
    def handover_t_s(self) -> float:
        """Start of the first DOCKING span after a RENDEZVOUS span [s] (NaN: no handover)."""
        for before, span in zip(self.modes, self.modes[1:], strict=False):
            if before.mode is Mode.RENDEZVOUS and span.mode is Mode.DOCKING:
                return span.t0_s
        return math.nan

    @property
    def breakaway_t_s(self) -> float:
        """Start of the BREAKAWAY span [s] (NaN: none)."""
        return next((s.t0_s for s in self.modes if s.mode is Mode.BREAKAWAY), math.nan)


def _stamp_s(msg: object) -> float:
    stamp = msg.header.stamp  # type: ignore[attr-defined]
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def _point_ned(p: object) -> FloatArray:
    return enu_to_ned([p.x, p.y, p.z])  # type: ignore[attr-defined]


def mode_spans(decisions: list[tuple[float, Mode, str]], end_s: float) -> tuple[ModeSpan, ...]:
    """Collapse per-step decisions (time [s], mode, reason), in time order, into spans ending at
    the next change (the last at ``end_s``)."""
    spans: list[ModeSpan] = []
    for t, mode, reason in decisions:
        if spans and spans[-1].mode is mode:
            continue
        if spans:
            last = spans[-1]
            spans[-1] = ModeSpan(last.mode, last.t0_s, t, last.reason)
        spans.append(ModeSpan(mode, t, end_s, reason))
    return tuple(spans)


def _interpolate_track(t_s: FloatArray, known_t_s: FloatArray, known_m: FloatArray) -> FloatArray:
    """Positions (T, 3) at ``t_s`` from samples (K,) / (K, 3): linear between samples and, the
    tanker flying straight and level, extrapolated at the end velocities outside them (a bag
    recorded by another tool may lack the first or last odometry)."""
    ref = np.column_stack([np.interp(t_s, known_t_s, known_m[:, i]) for i in range(3)])
    if len(known_t_s) >= 2:
        v_start = (known_m[1] - known_m[0]) / (known_t_s[1] - known_t_s[0])
        v_end = (known_m[-1] - known_m[-2]) / (known_t_s[-1] - known_t_s[-2])
        before, after = t_s < known_t_s[0], t_s > known_t_s[-1]
        ref[before] = known_m[0] + (t_s[before] - known_t_s[0])[:, None] * v_start
        ref[after] = known_m[-1] + (t_s[after] - known_t_s[-1])[:, None] * v_end
    return ref


def picture_from_bag(path: str | Path) -> MissionPicture:
    """Read a mission bag (BagError for an unreadable one, ValueError for one without a single
    step holding both a receiver and a drogue state)."""
    probe: dict[int, tuple[float, FloatArray]] = {}
    drogue: dict[int, tuple[FloatArray, FloatArray]] = {}
    tanker: list[tuple[float, FloatArray, float]] = []
    modes: dict[int, tuple[float, Mode, str]] = {}
    commands: dict[int, tuple[float, FloatArray, float]] = {}
    crossing_t, contact, breakaway = math.nan, False, ""
    with open_bag(path) as bag:
        run_id = run_of_bag(bag)
        for m in bag.messages(topics=[t for t in PICTURE_TOPICS if t in bag.topics]):
            msg = m.message
            if run_id is not None and getattr(msg, "run_id", run_id) != run_id:
                continue
            if m.topic == "/tanker/odom":
                q = msg.pose.pose.orientation
                yaw = float(euler_ned_from_quat_enu([q.x, q.y, q.z, q.w])[2])
                tanker.append((_stamp_s(msg), _point_ned(msg.pose.pose.position), yaw))
            elif m.topic == "/receiver/state":
                probe[int(msg.step)] = (_stamp_s(msg), _point_ned(msg.probe_tip_map_m))
            elif m.topic == "/drogue/state" and msg.valid:
                hose = np.array([_point_ned(p) for p in msg.hose_points_map_m]).reshape(-1, 3)
                drogue[int(msg.step)] = (_point_ned(msg.position_map_m), hose)
            elif m.topic == "/refuel/mode":
                mode = MODE_OF_WIRE.get(int(msg.mode))
                if mode is not None:
                    modes[int(msg.step)] = (_stamp_s(msg), mode, str(msg.reason))
            elif m.topic == "/receiver/actuator_cmd":
                surfaces = np.array([msg.elevator_rad, msg.aileron_rad, msg.rudder_rad])
                commands[int(msg.step)] = (_stamp_s(msg), surfaces, float(msg.throttle))
            elif m.topic == "/refuel/event":
                if msg.kind == DockingEvent.KIND_BREAKAWAY:
                    breakaway = breakaway or str(msg.reason)
                elif math.isnan(crossing_t):
                    crossing_t, contact = _stamp_s(msg), bool(msg.success)
    steps = sorted(set(probe) & set(drogue))
    if not steps:
        raise ValueError(f"bag {path} holds no step with both a receiver and a drogue state")
    t = np.array([probe[k][0] for k in steps])
    if tanker:
        tanker.sort(key=lambda row: row[0])
        tt = np.array([row[0] for row in tanker])
        tp = np.array([row[1] for row in tanker])
        track = tanker[0][2]
        ref = _interpolate_track(t, tt, tp)
    else:
        # Without /tanker/odom the picture is relative to the drogue's first position.
        track = 0.0
        ref = np.repeat(drogue[steps[0]][0][None, :], len(steps), axis=0)
    probe_m = ned_to_tanker(np.array([probe[k][1] for k in steps]) - ref, track)
    drogue_m = ned_to_tanker(np.array([drogue[k][0] for k in steps]) - ref, track)
    n_hose = max(drogue[k][1].shape[0] for k in steps)
    hose = np.full((len(steps), n_hose, 3), math.nan)
    for i, k in enumerate(steps):
        pts = drogue[k][1]
        if pts.shape[0] == n_hose:
            hose[i] = ned_to_tanker(pts - ref[i], track)
    cmd_steps = sorted(commands)
    decisions = [modes[k] for k in sorted(modes)]
    return MissionPicture(
        t_s=t,
        probe_m=probe_m,
        drogue_m=drogue_m,
        hose_m=hose,
        command_t_s=np.array([commands[k][0] for k in cmd_steps]),
        surfaces_rad=np.array([commands[k][1] for k in cmd_steps]).reshape(-1, 3),
        throttle=np.array([commands[k][2] for k in cmd_steps]),
        modes=mode_spans(decisions, float(t[-1])),
        track_rad=track,
        crossing_t_s=crossing_t,
        contact=contact,
        breakaway_reason=breakaway,
    )


def wake_cores_tanker_m(
    wake: BurnhamHallockWake, tanker: TankerTrack, max_behind_m: float, samples: int = 50
) -> FloatArray:
    """The two vortex cores (S, 2, 3) in the tanker frame relative to its reference point [m],
    at ``samples`` stations from the wing to ``max_behind_m`` behind it (port first). The
    cores are steady in that frame (a straight, level tanker; :mod:`refuel_core.wind.wake`)."""
    if not (math.isfinite(max_behind_m) and max_behind_m > 0.0) or samples < 2:
        raise ValueError("max_behind_m must be positive and finite, samples at least 2")
    d = np.linspace(0.0, max_behind_m, samples)
    cores = wake.vortex_centres_ned_m(d, 0.0)
    return ned_to_tanker(cores - tanker.position_ned_m(0.0), tanker.track_rad)
