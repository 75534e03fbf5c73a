"""The example plug-in: built through the registry (entry point and module:callable), flown in
process for a few seconds, with finite, limited commands."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.constants import SURFACE_LIMIT_RAD, SURFACE_RATE_LIMIT_RADPS
from refuel_core.records import (
    AircraftState,
    Controller,
    ControllerStatus,
    DrogueState,
    Mode,
)
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_example_controller.law import CONTROLLER_NAME, ProportionalDockingController
from refuel_mission.inprocess import run_docking
from refuel_mission.registry import available_controllers, make_controller

#: A short run [s]: long enough for the law to act, short for CI.
TIME_LIMIT_S = 4.0
#: The probe starts about 10 m behind the drogue; a sane few seconds keep it within this [m].
MAX_RANGE_M = 20.0
ENTRY_POINT = "example_p"
SPEC = "refuel_example_controller.law:make"


@pytest.fixture(scope="module")
def scenario() -> ScenarioParams:
    return load_scenario(
        "default", (f"time_limit_s:={TIME_LIMIT_S}", f"docking_controller:={ENTRY_POINT}")
    )


def test_the_entry_point_is_registered() -> None:
    assert ENTRY_POINT in available_controllers()


@pytest.mark.parametrize("name", [ENTRY_POINT, SPEC])
def test_registry_builds_it(name: str, scenario: ScenarioParams) -> None:
    controller = make_controller(name, scenario)
    assert isinstance(controller, ProportionalDockingController)
    assert isinstance(controller, Controller)
    assert controller.name == CONTROLLER_NAME


def test_short_in_process_run(scenario: ScenarioParams) -> None:
    result = run_docking(scenario, make_controller(ENTRY_POINT, scenario))
    trace = result.trace
    steps = round(TIME_LIMIT_S / scenario.control_period_s)
    assert len(trace.surfaces_cmd_rad) >= steps - 1
    assert np.all(np.isfinite(trace.surfaces_cmd_rad))
    assert np.all(np.abs(trace.surfaces_cmd_rad) <= SURFACE_LIMIT_RAD + 1e-12)
    step_limit = SURFACE_RATE_LIMIT_RADPS * scenario.control_period_s
    # The controller's own commands (the last one is the mode switch's breakaway at the limit).
    flown = trace.surfaces_cmd_rad[:trace.controller_commands]
    assert np.all(np.abs(np.diff(flown, axis=0)) <= step_limit + 1e-9)
    assert np.all(np.isfinite(trace.rel_tanker_m))
    # Sane: no breakaway before the run's time limit, where the switch ends the undecided run;
    # the probe stays near the drogue and has started closing on it.
    assert trace.breakaway_reason == "time_limit" and result.final_mode is Mode.BREAKAWAY
    assert np.max(np.linalg.norm(trace.rel_tanker_m, axis=1)) < MAX_RANGE_M
    assert trace.rel_tanker_m[-1, 0] > trace.rel_tanker_m[0, 0]


def test_bad_input_is_reported_not_raised(scenario: ScenarioParams) -> None:
    controller = make_controller(SPEC, scenario)
    nan3 = np.full(3, math.nan)
    receiver = AircraftState(0.0, nan3, nan3, nan3, nan3, nan3, math.nan, 0.0, 0.0, nan3, 0.5,
                             nan3, nan3)
    drogue = DrogueState(0.0, np.zeros(3), np.zeros(3))
    output = controller.step(receiver, drogue)
    assert output.status is ControllerStatus.INVALID_INPUT
    assert output.command.is_finite()
