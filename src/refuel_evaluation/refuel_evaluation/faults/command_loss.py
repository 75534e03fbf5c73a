"""Suite 1: the docking controller's command stream stops inside the handover range.

:func:`fly_with_command_loss` flies the in-process runner
(:func:`refuel_mission.inprocess.run_mission`) with a command feed that, from ``loss_t_s`` on,
no longer passes the docking controller's command: the mode switch keeps the last one it got,
stamped with its old time (what mode_switch_node holds when the topic falls silent). Without a
loss time it flies exactly ``run_docking``'s trajectory (``tests/test_faults.py`` checks it).
"""

from __future__ import annotations

import math
import random
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from refuel_core.constants import HANDOVER_RANGE_M, STREAM_STALE_AFTER_S
from refuel_core.records import AircraftState, Controller, DrogueState, Mode
from refuel_core.scenario import MissionPhase, ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.trace import RunTrace
from refuel_mission.inprocess import run_mission
from refuel_mission.mode_switch import BreakawayReason, StampedCommand
from refuel_mission.registry import make_controller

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


class _CommandLoss:
    """The feed of :func:`refuel_mission.inprocess.run_mission` that loses the docking
    controller's stream: from the first step at or after ``loss_t_s`` with the probe within
    ``loss_range_m`` of the drogue, the switch keeps the last command it got, old stamp and all.
    Records the range at the loss and, per step, the age of the command the switch got."""

    def __init__(self, name: str, loss_t_s: float | None, loss_range_m: float) -> None:
        self.name = name
        self.loss_t_s = loss_t_s
        self.loss_range_m = loss_range_m
        self.held: StampedCommand | None = None
        self.previous: StampedCommand | None = None
        self.range_at_loss_m = math.nan
        #: (step time [s], age of the command the switch got [s]) of every step.
        self.ages: list[tuple[float, float]] = []

    def __call__(
        self,
        t_s: float,
        receiver: AircraftState | None,
        drogue: DrogueState | None,
        commands: Mapping[str, StampedCommand],
    ) -> Mapping[str, StampedCommand]:
        fresh = commands[self.name]
        range_m = (float(np.linalg.norm(receiver.probe_tip_ned_m - drogue.pos_ned_m))
                   if receiver is not None and drogue is not None else math.inf)
        if (self.held is None and self.loss_t_s is not None
                and t_s >= self.loss_t_s - TIME_TOL_S and range_m <= self.loss_range_m):
            self.held = self.previous if self.previous is not None else fresh
            self.range_at_loss_m = range_m
        latest = self.held if self.held is not None else fresh
        self.previous = fresh
        self.ages.append((t_s, t_s - latest.t_s))
        return {**commands, self.name: latest}


def fly_with_command_loss(
    scenario: ScenarioParams,
    controller: Controller,
    loss_t_s: float | None = None,
    loss_range_m: float = HANDOVER_RANGE_M,
) -> LossRun:
    """Fly the docking phase of ``scenario`` with ``controller`` through the in-process runner;
    from the first step at or after ``loss_t_s`` [s] (None: never) with the probe within
    ``loss_range_m`` [m] of the drogue on, the mode switch receives no command of it any more."""
    if scenario.phase is MissionPhase.FULL:
        raise ValueError("the command-loss suite flies the docking phase only")
    loss = _CommandLoss(controller.name, loss_t_s, loss_range_m)
    result = run_mission(scenario, controller, command_feed=loss)
    trace = result.trace
    breakaway_t = (float(trace.command_t_s[trace.controller_commands])
                   if trace.breakaway and 0 <= trace.controller_commands < len(trace.command_t_s)
                   else math.nan)
    # The controller's commands flown: every step before the switch's own breakaway command.
    flown = [age for t, age in loss.ages if not t >= breakaway_t - TIME_TOL_S]
    return LossRun(trace, result.final_mode,
                   loss.held.t_s if loss.held is not None else math.nan,
                   breakaway_t, max(flown, default=0.0), loss.range_at_loss_m)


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
