"""Fuzzy PID in closed loop on the JSBSim plant through the shared mission runner (station
keeping in calm air, docking in light turbulence)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from refuel_baseline_node.fuzzy_pid import (
    FuzzyPidController,
)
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
#: Station-keeping bound after the initial transient (10 s) in calm air [m] (stated requirement).
STATION_BOUND_M = 0.15


def _fuzzy(reference: ReferenceParams) -> FuzzyPidController:
    base = load_baseline_params().fuzzy_pid  # the shipped (tuned) parameters
    return FuzzyPidController(replace(base, pid=replace(base.pid, reference=reference)))


def test_fuzzy_pid_holds_station_in_calm_air() -> None:
    trace = run_docking(calm_scenario(), _fuzzy(HOLD)).trace
    # Held until the time limit, where the switch ends the undecided run.
    assert not trace.crossed and trace.breakaway_reason == "time_limit"
    settled = station_keeping_error_m(trace)[trace.t_s >= 10.0]
    assert np.max(np.abs(settled)) < STATION_BOUND_M


@pytest.mark.parametrize("seed", LIGHT_SEEDS)
def test_fuzzy_pid_docks_in_light_turbulence(seed: int) -> None:
    m = compute_metrics(run_docking(light_scenario(seed), _fuzzy(ReferenceParams())).trace)
    assert m.success, m
