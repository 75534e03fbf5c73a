"""Whole-run benchmarks for ``refuel bench`` (see refuel_bringup.bench): issue 19's in-process
and campaign figures.

Every run is :func:`refuel_evaluation.campaign.run_one`'s (controller built from its name, the
in-process runner with the full lumped-mass hose, the metrics), in the ``paper`` scenario (the
docking phase from the 10 m handover point, paper-level turbulence and the tanker's wake), on
seeds from :data:`FIRST_SEED`, with one math thread as in a campaign worker. Simulated time is
a run's own (runs end when their outcome is decided, so seeds differ); the first run of each
controller in this process is a warm-up (imports, Numba cache loads, the fuzzy tables) and is
not timed.

Metrics:

* ``inprocess_rtf``: simulated seconds per wall-clock second of one in-process run, for the
  slowest of the four docking controllers (target >= 50, goal >= 100);
* ``inprocess_rtf_<controller>``: the same per controller (ampc, pid, fuzzy_pid, ndi);
* ``inprocess_rtf_cpu``: the slowest controller's simulated seconds per CPU second of this
  process (what an idle core would give, whatever else shares the machine);
* ``inprocess_step_ms``: wall time per control period of that slowest controller's runs [ms];
* ``campaign_s_per_run`` (full mode): wall seconds per run of a campaign of the four docking
  controllers on :data:`CAMPAIGN_WORKERS` worker processes, pool start-up included (target
  <= 1.5, goal <= 0.5).
"""

from __future__ import annotations

import time

from refuel_core.scenarios import load_scenario
from refuel_mission.inprocess import run_mission
from refuel_mission.registry import CONTROLLER_NAMES, make_controller
from threadpoolctl import threadpool_limits

from refuel_evaluation.campaign import RunResult, map_with_progress, run_one

#: Scenario of the figures (issue 19: the paper scenario, full hose).
SCENARIO = "paper"
#: First seed of the timed runs (issue 19 measured on seeds 5000-5002).
FIRST_SEED = 5000
#: Timed in-process runs per controller (quick, full).
INPROCESS_RUNS = (1, 3)
#: Runs per controller of the timed campaign (full mode only) and its worker processes (the
#: issue's figure: 2 workers).
CAMPAIGN_RUNS = 10
CAMPAIGN_WORKERS = 2


def _timed_run(controller: str, seed: int) -> tuple[float, float, float]:
    """(simulated [s], wall [s], CPU [s]) of one run, controller construction included."""
    scenario = load_scenario(SCENARIO).with_seed(seed)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    result = run_mission(scenario, make_controller(controller, scenario))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    t = result.trace.t_s
    return float(t[-1] - t[0]), wall, cpu


def _campaign_job(job: tuple[str, int]) -> RunResult:
    """One campaign run (a top-level function, so a pool can pickle it)."""
    controller, seed = job
    return run_one(load_scenario(SCENARIO), controller, seed)


def run_benchmarks(quick: bool) -> dict[str, float]:
    """Metric name -> value; ``quick`` about 10 s of runs, the full set about a minute (a
    2-core machine)."""
    runs = INPROCESS_RUNS[0] if quick else INPROCESS_RUNS[1]
    # One math thread, as every campaign worker runs (refuel_core.threads): OpenBLAS's idle
    # threads would otherwise spin on the other core and the figure would depend on the load.
    with threadpool_limits(limits=1):
        out = _inprocess(runs)
    if not quick:
        jobs = [(c, FIRST_SEED + k) for c in CONTROLLER_NAMES for k in range(CAMPAIGN_RUNS)]
        start = time.perf_counter()
        map_with_progress(_campaign_job, jobs, CAMPAIGN_WORKERS, "bench campaign", False)
        out["campaign_s_per_run"] = (time.perf_counter() - start) / len(jobs)
    return out


def _inprocess(runs: int) -> dict[str, float]:
    """The in-process figures from ``runs`` timed runs per controller (see the module notes)."""
    out: dict[str, float] = {}
    period_s = load_scenario(SCENARIO).control_period_s
    worst: tuple[float, float, float] | None = None  # rtf, rtf_cpu, step_ms
    for controller in CONTROLLER_NAMES:
        _timed_run(controller, FIRST_SEED - 1)
        sim = wall = cpu = 0.0
        for k in range(runs):
            s, w, c = _timed_run(controller, FIRST_SEED + k)
            sim, wall, cpu = sim + s, wall + w, cpu + c
        rtf = sim / wall
        out[f"inprocess_rtf_{controller}"] = rtf
        step_ms = 1e3 * wall / (sim / period_s)
        if worst is None or rtf < worst[0]:
            worst = (rtf, sim / cpu, step_ms)
    assert worst is not None
    out["inprocess_rtf"], out["inprocess_rtf_cpu"], out["inprocess_step_ms"] = worst
    return out
