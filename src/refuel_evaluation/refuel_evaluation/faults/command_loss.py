"""Suite 1: the docking controller's command stream stops inside the handover range.

:func:`fly_with_command_loss` is the in-process docking loop of
:func:`refuel_mission.inprocess.run_docking`, built from the same pieces in the same order, with
one difference: from ``loss_t_s`` on the mode switch no longer receives the docking controller's
command and keeps the last one it got, stamped with its old time (what mode_switch_node holds
when the topic falls silent). Without a loss time it flies exactly ``run_docking``'s trajectory
(``tests/test_faults.py`` checks it on a seed).
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.constants import HANDOVER_RANGE_M, STREAM_STALE_AFTER_S
from refuel_core.controller_guard import ControllerGuard
from refuel_core.frames import ned_to_tanker
from refuel_core.records import Controller, Mode
from refuel_core.scenario import MissionPhase, ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.sensing import RelativeNavigation
from refuel_core.trace import BREAKAWAY_SOURCE, RunTrace
from refuel_drogue_node.drogue_sim import build_hose_drogue
from refuel_mission.inprocess import wire_aircraft, wire_drogue, wire_drogue_or_none
from refuel_mission.mode_switch import BreakawayReason, ModeSwitch, StampedCommand
from refuel_mission.plan import RENDEZVOUS_CONTROLLER, plan_mission
from refuel_mission.registry import make_controller
from refuel_msgs_py import from_time_msg, to_time_msg
from refuel_sim_node.receiver_sim import ReceiverSimulation

from refuel_evaluation.faults.common import Profile, SuiteResult

FloatArray = npt.NDArray[np.float64]

#: Trials per profile.
TRIALS = {Profile.QUICK: 10, Profile.FULL: 200}
#: Docking controller of the suite (cheap; the loss is the controller's, not its algorithm's).
CONTROLLER = "pid"
#: Window of the loss time after the start of the docking phase [s] (the run starts at the
#: handover range, so the probe is inside 10 m throughout it).
LOSS_WINDOW_S = (0.5, 5.0)
#: Simulated time after the latest loss time that every trial flies at most [s].
AFTER_LOSS_S = 1.0
#: Longest allowed delay from the last valid command to the breakaway, and oldest command that
#: may ever be flown [s] (issue 18).
MAX_DELAY_S = 0.1
#: Tolerance of time comparisons (stamps are integer nanoseconds) [s].
TIME_TOL_S = 1e-6


@dataclass(frozen=True)
class LossRun:
    """One run with (or without) a command loss.

    ``last_valid_t_s`` the stamp of the last command received before the loss (NaN without a
    loss); ``breakaway_t_s`` the time of the step whose decision was BREAKAWAY (NaN without);
    ``max_command_age_s`` the oldest controller command the plant flew (stamp age at the step);
    ``range_at_loss_m`` the probe-drogue range at the loss (NaN without)."""

    trace: RunTrace
    final_mode: Mode
    last_valid_t_s: float
    breakaway_t_s: float
    max_command_age_s: float
    range_at_loss_m: float


def fly_with_command_loss(
    scenario: ScenarioParams,
    controller: Controller,
    loss_t_s: float | None = None,
    loss_range_m: float = HANDOVER_RANGE_M,
) -> LossRun:
    """Fly the docking phase of ``scenario`` with ``controller``; from the first step at or after
    ``loss_t_s`` [s] (None: never) with the probe within ``loss_range_m`` [m] of the drogue on,
    the mode switch receives no command of it any more."""
    if scenario.phase is MissionPhase.FULL:
        raise ValueError("the command-loss loop flies the docking phase only")
    plan = plan_mission(scenario, controller.name, RENDEZVOUS_CONTROLLER)
    hose = build_hose_drogue(scenario, plan.hose)
    guard = ControllerGuard(controller)
    navigation = RelativeNavigation(scenario.sensing, scenario.control_period_s, scenario.seed)
    with ReceiverSimulation(scenario, plan.plant) as sim:
        drogue0 = wire_drogue(hose.state(), 0)
        if drogue0 is None:
            raise RuntimeError("initial drogue state is not finite")
        state = sim.place(drogue0.pos_ned_m, drogue0.t_s)
        switch = ModeSwitch(plan.switch)
        switch.mode = plan.start_mode
        track = scenario.tanker_track_rad
        end_s = scenario.time_limit_s
        t_list: list[float] = []
        cmd_t: list[float] = []
        pitch_list: list[float] = []
        rel_list: list[FloatArray] = []
        cmd_list: list[FloatArray] = []
        event = None
        breakaway_reason = ""
        controller_commands = -1
        held: StampedCommand | None = None
        previous: StampedCommand | None = None
        range_at_loss = math.nan
        breakaway_t = math.nan
        max_age = 0.0
        while True:
            k = sim.step_index
            receiver = wire_aircraft(state, k)
            t_wire = from_time_msg(to_time_msg(state.t_s))
            tick = hose.tick(t_wire, receiver)
            drogue = wire_drogue(tick.state, k)
            if receiver is not None and drogue is not None:
                t_list.append(receiver.t_s)
                rel_list.append(ned_to_tanker(receiver.probe_tip_ned_m - drogue.pos_ned_m, track))
                pitch_list.append(receiver.euler_rad[1])
            if tick.capture is not None and event is None:
                event = tick.capture
            if state.t_s >= end_s:
                break
            seen = (drogue if navigation.is_truth
                    else wire_drogue_or_none(navigation.measure(tick.state, k, receiver), k))
            out = guard.step(receiver, seen)
            fresh = StampedCommand(t_wire, out.command, out.status)
            range_m = (float(np.linalg.norm(receiver.probe_tip_ned_m - drogue.pos_ned_m))
                       if receiver is not None and drogue is not None else math.inf)
            if (held is None and loss_t_s is not None and t_wire >= loss_t_s - TIME_TOL_S
                    and range_m <= loss_range_m):
                held = previous if previous is not None else fresh
                range_at_loss = range_m
            latest = held if held is not None else fresh
            previous = fresh
            unknown = np.full(3, math.nan)
            decision = switch.update(
                t_wire,
                unknown if receiver is None else receiver.probe_tip_ned_m,
                unknown if receiver is None else receiver.vel_ned_mps,
                drogue,
                track,
                {controller.name: latest},
            )
            if decision.mode is Mode.BREAKAWAY and decision.changed:
                breakaway_reason = decision.reason
                breakaway_t = t_wire
            if hose.engaged:
                switch.notify_contact()
            if decision.mode in (Mode.CONTACT, Mode.BREAKAWAY):
                end_s = min(end_s, t_wire + plan.end_hold_s)
            applied = decision.command if decision.command is not None else latest.command
            if decision.active_controller == BREAKAWAY_SOURCE:
                if controller_commands < 0:
                    controller_commands = len(cmd_list)
            else:
                max_age = max(max_age, t_wire - latest.t_s)
            cmd_t.append(t_wire)
            cmd_list.append(applied.as_array()[:3])
            state = sim.step(applied)
        trace = RunTrace(
            t_s=np.array(t_list),
            rel_tanker_m=np.array(rel_list).reshape(-1, 3),
            pitch_rad=np.array(pitch_list),
            command_t_s=np.array(cmd_t),
            surfaces_cmd_rad=np.array(cmd_list).reshape(-1, 3),
            contact=bool(event is not None and event.captured),
            crossed=event is not None,
            miss_distance_m=event.miss_distance_m if event is not None else math.nan,
            closure_speed_mps=event.closure_speed_tanker_x_mps if event is not None else math.nan,
            breakaway=bool(breakaway_reason),
            breakaway_reason=breakaway_reason,
            crossing_t_s=event.t_s if event is not None else math.nan,
            controller_commands=controller_commands,
        )
        return LossRun(trace, switch.mode, held.t_s if held is not None else math.nan,
                       breakaway_t, max_age, range_at_loss)


def run_suite(profile: Profile, seed_base: int, trials: int | None = None) -> SuiteResult:
    """Suite 1 over ``trials`` seeded trials (default: the profile's count)."""
    start = time.perf_counter()
    n = TRIALS[profile] if trials is None else trials
    result = SuiteResult("command_stream_loss")
    rng = random.Random(seed_base)
    delays: list[float] = []
    ages: list[float] = []
    ranges: list[float] = []
    missed: list[int] = []
    for i in range(n):
        seed = seed_base + i
        loss_t = rng.uniform(*LOSS_WINDOW_S)
        scenario = load_scenario(
            "default", (f"seed:={seed}", f"time_limit_s:={LOSS_WINDOW_S[1] + AFTER_LOSS_S}"))
        run = fly_with_command_loss(scenario, make_controller(CONTROLLER, scenario), loss_t)
        ages.append(run.max_command_age_s)
        ranges.append(run.range_at_loss_m)
        if math.isnan(run.last_valid_t_s):
            missed.append(seed)
            result.failures.append(f"seed {seed}: the probe was never inside "
                                   f"{HANDOVER_RANGE_M} m after {loss_t:.3f} s (no loss)")
            continue
        if run.trace.breakaway_reason != BreakawayReason.COMMAND_STALE.value:
            missed.append(seed)
            result.failures.append(
                f"seed {seed}: loss at {loss_t:.3f} s, breakaway reason "
                f"{run.trace.breakaway_reason!r} (want {BreakawayReason.COMMAND_STALE.value!r})")
            continue
        delay = run.breakaway_t_s - run.last_valid_t_s
        delays.append(delay)
        if delay > MAX_DELAY_S + TIME_TOL_S:
            result.failures.append(f"seed {seed}: breakaway {delay * 1e3:.1f} ms after the last "
                                   "valid command")
    if ages and max(ages) > MAX_DELAY_S + TIME_TOL_S:
        result.failures.append(f"a command {max(ages) * 1e3:.1f} ms old was flown")
    result.trials = n
    result.figures = {
        "controller": CONTROLLER,
        "stale_after_ms": STREAM_STALE_AFTER_S * 1e3,
        "breakaway_every_trial": not missed,
        "trials_without_stale_breakaway": missed,
        "delay_last_valid_to_breakaway_ms": {
            "min": min(delays) * 1e3 if delays else math.nan,
            "max": max(delays) * 1e3 if delays else math.nan,
            "limit": MAX_DELAY_S * 1e3,
        },
        "oldest_command_flown_ms": max(ages) * 1e3 if ages else math.nan,
        "max_range_at_loss_m": max(ranges) if ranges else math.nan,
    }
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
