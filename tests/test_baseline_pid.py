"""Conventional PID in closed loop on the JSBSim plant through the shared mission runner
(station keeping in calm air, docking in light turbulence, windup in a saturating manoeuvre)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from refuel_baseline_node.pid import AntiWindup, PidController
from refuel_baseline_node.presets import calm_scenario, light_scenario, station_keeping_error_m
from refuel_baseline_node.reference import ReferenceParams
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_docking

from refuel_baseline_node.config import load_baseline_params

HOLD = ReferenceParams(closure_enabled=False)
#: Light-turbulence seeds this baseline docks. Over seeds 2000..2011 the shipped gains docked
#: (shared mission runner, wake + light turbulence, 25 s): pid 3/12 (2003, 2004, 2006),
#: fuzzy_pid 4/12 (2002, 2003, 2004, 2010), ndi 7/12 (2000, 2001, 2003, 2005..2008); the misses
#: cross the capture plane 0.3-0.5 m off (lateral lag behind the moving drogue). 2003 is docked
#: by all three, so a regression in any of them shows here.
LIGHT_SEEDS = (2003, 2004)
#: The shipped (tuned) gains of the package YAML: what the closed-loop tests fly.
SHIPPED = load_baseline_params().pid
#: Station-keeping bound after the initial transient (10 s) in calm air [m] (stated requirement).
STATION_BOUND_M = 0.15


# --- closed loop on JSBSim ------------------------------------------------------------------
def station_keeping_errors(controller: object) -> tuple[np.ndarray, np.ndarray]:
    """(t, tracking error) of 20 s of station keeping in calm air."""
    trace = run_docking(calm_scenario(), controller).trace  # type: ignore[arg-type]
    # Held until the time limit, where the switch ends the undecided run.
    assert not trace.crossed and trace.breakaway_reason == "time_limit"
    return trace.t_s, station_keeping_error_m(trace)


def test_pid_holds_station_in_calm_air() -> None:
    t, err = station_keeping_errors(PidController(replace(SHIPPED, reference=HOLD)))
    assert t[-1] == pytest.approx(20.0)
    settled = err[t >= 10.0]
    assert np.max(np.abs(settled)) < STATION_BOUND_M
    # Starting 0.5 m off in Y and Z, the error must have come down, not just stayed bounded.
    assert np.max(np.abs(err[-50:, 1:])) < 0.1


@pytest.mark.parametrize("seed", LIGHT_SEEDS)
def test_pid_docks_in_light_turbulence(seed: int) -> None:
    m = compute_metrics(run_docking(light_scenario(seed), PidController(SHIPPED)).trace)
    assert m.success, m
    assert m.miss_distance_m <= 0.3
    assert 0.5 <= m.closure_speed_mps <= 1.5


def test_windup_off_versus_clamping_in_a_saturating_manoeuvre() -> None:
    """A 10 m lateral step with tight bank limits saturates the Y loop for 20 s: without
    anti-windup its integrator winds up far beyond what clamping allows."""
    base = replace(SHIPPED, reference=HOLD, max_bank_rad=0.05)
    runs = {}
    for mode in (AntiWindup.OFF, AntiWindup.CLAMPING):
        ctrl = PidController(replace(base, anti_windup=mode))
        scenario = replace(calm_scenario(20.0), docking_start_tanker_m=(-8.0, 10.0, 0.0))
        run_docking(scenario, ctrl)
        runs[mode] = ctrl.loop_y.integrator
    assert abs(runs[AntiWindup.CLAMPING]) <= 0.05 + 1e-12
    assert abs(runs[AntiWindup.OFF]) > 2.0 * abs(runs[AntiWindup.CLAMPING])
