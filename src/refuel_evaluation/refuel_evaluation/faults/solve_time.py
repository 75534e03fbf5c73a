"""Suite 6: the AMPC's solve-time monitor over a campaign.

Checks that the configured solver time limit is finite, records every QP solve's wall time
through a pass-through backend wrapper, and compares the campaign's p99.9 with half the MPC
period; every solve over that half period, every solve the backend reported ``SLOW`` and every
cycle over the period (the controller's ``deadline_misses``) is counted.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.qp import QpProblem
from refuel_ampc_node.solvers import QpBackend, QpSolution, SolveStatus
from refuel_core.scenarios import load_scenario
from refuel_mission.inprocess import run_docking
from refuel_mission.registry import make_controller

from refuel_evaluation.faults.common import Profile, SuiteResult, WrappedBackend, percentile

#: Runs per profile and their simulated length [s].
RUNS = {Profile.QUICK: 3, Profile.FULL: 50}
RUN_S = 12.0
#: Percentile judged against half the MPC period.
PERCENTILE = 99.9


@dataclass
class TimedBackend(WrappedBackend):
    """Pass-through QP backend that keeps every solve's wall time [s] and status."""

    times_s: list[float] = field(default_factory=list)
    slow: int = 0

    def solve(self, problem: QpProblem) -> QpSolution:
        """The inner backend's answer, timed."""
        solution = self.inner.solve(problem)
        self.times_s.append(solution.solve_time_s)
        self.slow += int(solution.status is SolveStatus.SLOW)
        return solution


def _replace_with(timed: TimedBackend, _backend: QpBackend) -> QpBackend:
    """The backend wrapper of a run: the timing backend in place of the shipped one."""
    return timed


def run_suite(profile: Profile, seed_base: int, runs: int | None = None) -> SuiteResult:
    """Suite 6 over ``runs`` seeded AMPC runs (default: the profile's count)."""
    start = time.perf_counter()
    n = RUNS[profile] if runs is None else runs
    result = SuiteResult("solve_time_monitor")
    times: list[float] = []
    slow = misses = 0
    limit_s = period_s = math.nan
    for i in range(n):
        scenario = load_scenario("default", (f"seed:={seed_base + i}", f"time_limit_s:={RUN_S}"))
        ctl = make_controller("ampc", scenario)
        if not isinstance(ctl, AmpcController):
            raise TypeError("the registry's 'ampc' is not the AmpcController")
        timed = TimedBackend(ctl.backend)
        ctl.wrap_backend(functools.partial(_replace_with, timed))
        limit_s = ctl.params.solver_time_limit_s
        period_s = ctl.params.dt_s
        run_docking(scenario, ctl)
        times.extend(timed.times_s)
        slow += timed.slow
        misses += ctl.deadline_misses
    half_ms = period_s / 2 * 1e3
    p999_ms = percentile(times, PERCENTILE) * 1e3
    over_half = sum(1 for t in times if t * 1e3 > half_ms)
    if not math.isfinite(limit_s):
        result.failures.append("the configured solver time limit is not finite")
    if not p999_ms <= half_ms:
        result.failures.append(f"p99.9 solve time {p999_ms:.2f} ms > half the period "
                               f"{half_ms:.1f} ms")
    result.trials = n
    result.figures = {
        "solver_time_limit_s": limit_s,
        "mpc_period_ms": period_s * 1e3,
        "solves": len(times),
        "solve_time_ms": {
            "p50": percentile(times, 50) * 1e3,
            "p99": percentile(times, 99) * 1e3,
            "p99.9": p999_ms,
            "max": max(times) * 1e3 if times else math.nan,
        },
        "half_period_ms": half_ms,
        "solves_over_half_period": over_half,
        "solves_reported_slow": slow,
        "deadline_misses": misses,
    }
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
