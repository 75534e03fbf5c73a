"""The crosswind case through the shared mission runner: the gust of the scenario's wind group
reaches the receiver and the drogue, and the controllers react to it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from refuel_baseline_node.pid import PidController
from refuel_baseline_node.presets import calm_scenario
from refuel_baseline_node.reference import ReferenceParams
from refuel_core.frames import ned_to_tanker, tanker_to_ned
from refuel_core.scenario import ScenarioParams
from refuel_core.wind.crosswind import CrosswindParams
from refuel_mission.inprocess import InProcessResult, run_docking

from refuel_baseline_node.config import load_baseline_params

HOLD = ReferenceParams(closure_enabled=False)
#: A 5 m/s gust towards the tanker's left from 2 s to 5 s (1.5 s 1-cosine flanks).
GUST = CrosswindParams(enabled=True, onset_s=2.0, peak_mps=5.0, rise_s=1.5, duration_s=3.0,
                       direction_tanker_rad=0.5 * math.pi)


def _station_keeping(scenario: ScenarioParams) -> InProcessResult:
    params = replace(load_baseline_params().pid, reference=HOLD)
    return run_docking(scenario, PidController(params))


def _drogue_y_tanker_m(scenario: ScenarioParams, result: InProcessResult) -> np.ndarray:
    """The drogue's lateral offset from the tanker's path (T,) [m]: probe minus relative."""
    trace, track = result.trace, scenario.tanker_track_rad
    drogue_ned = result.receiver_probe_ned_m - tanker_to_ned(trace.rel_tanker_m, track)
    tanker_ned = np.array([scenario.tanker().position_ned_m(float(t)) for t in trace.t_s])
    return np.asarray(ned_to_tanker(drogue_ned - tanker_ned, track)[:, 1])


def test_scenario_crosswind_blows_the_drogue_and_the_receiver() -> None:
    calm = calm_scenario(time_limit_s=9.0, start_tanker_m=(-6.0, 0.0, 0.0))
    gusty = replace(calm, wind=replace(calm.wind, crosswind=GUST))
    still, blown = _station_keeping(calm), _station_keeping(gusty)
    # Both hold on until the time limit, where the switch ends the undecided runs.
    assert still.trace.breakaway_reason == blown.trace.breakaway_reason == "time_limit"
    # The hose-drogue drifts towards the gust's side (+Y), which it does not in calm air.
    dy_still = _drogue_y_tanker_m(calm, still)
    dy_blown = _drogue_y_tanker_m(gusty, blown)
    assert np.ptp(dy_still) < 0.02
    assert np.max(dy_blown - dy_blown[0]) > 0.3
    before = blown.trace.t_s < GUST.onset_s
    assert np.max(np.abs(dy_blown[before] - dy_still[before])) < 1e-6  # nothing before onset
    # The receiver's lateral tracking error and its aileron request react to the gust.
    calm_y = float(np.max(np.abs(still.trace.rel_tanker_m[:, 1])))
    gust_y = float(np.max(np.abs(blown.trace.rel_tanker_m[:, 1])))
    assert calm_y < 0.01 and gust_y > 10.0 * max(calm_y, 0.01)
    assert (np.max(np.abs(blown.trace.surfaces_cmd_rad[:, 1]))
            > 5.0 * np.max(np.abs(still.trace.surfaces_cmd_rad[:, 1])))
