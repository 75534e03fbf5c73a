"""The registry's controller variants fly what they claim: each AMPC ablation switch changes
the AMPC's behaviour, the fair baselines track the AMPC's drogue estimate, and a variant is a
set of node parameters (so the graph flies it in its base's node)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.drogue_estimate import AmpcDrogueEstimate
from refuel_baseline_node.drogue_estimate import EstimatedDrogueController
from refuel_core.params import ParameterError
from refuel_core.records import AircraftState, ControlOutput, DrogueState
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_mission.inprocess import run_docking
from refuel_mission.registry import (
    VARIANTS,
    ControllerError,
    ControllerVariant,
    build_variant,
    controller_source,
    make_controller,
    node_parameters,
)

#: A tuning seed (>= 1000), never an evaluation seed.
SEED = 1010
#: Simulated time of each check [s]: 20 MPC cycles after the handover.
FLIGHT_S = 2.0
ABLATIONS = ("ampc_no_observer", "ampc_no_predictor", "ampc_no_ltv", "ampc_paper")


@pytest.fixture(scope="module")
def scenario() -> ScenarioParams:
    return replace(load_scenario("paper"), time_limit_s=FLIGHT_S).with_seed(SEED)


def _commands(name: str, scenario: ScenarioParams) -> tuple[np.ndarray, object]:
    controller = make_controller(name, scenario)
    trace = run_docking(scenario, controller).trace
    return trace.surfaces_cmd_rad, controller


@pytest.fixture(scope="module")
def shipped(scenario: ScenarioParams) -> np.ndarray:
    return _commands("ampc", scenario)[0]


@pytest.mark.parametrize("name", ABLATIONS)
def test_each_ablation_changes_the_ampcs_commands(
        name: str, scenario: ScenarioParams, shipped: np.ndarray) -> None:
    commands, controller = _commands(name, scenario)
    assert isinstance(controller, AmpcController) and controller.name == "ampc"
    n = min(len(commands), len(shipped))
    assert n > 50
    assert np.max(np.abs(commands[:n] - shipped[:n])) > 1e-4, name


def test_without_the_observer_d_hat_stays_zero(scenario: ScenarioParams) -> None:
    _, off = _commands("ampc_no_observer", scenario)
    _, on = _commands("ampc", scenario)
    assert isinstance(off, AmpcController) and isinstance(on, AmpcController)
    assert off.last_diagnostics is not None and on.last_diagnostics is not None
    assert np.all(off.last_diagnostics.d_hat == 0.0)
    assert np.any(on.last_diagnostics.d_hat != 0.0)


def test_without_the_wave_off_the_plan_never_turns_back(scenario: ScenarioParams) -> None:
    # The closed-loop effect is tests/test_ampc_wave_off.py; here the same off-axis probe 1 m
    # behind the drogue turns the shipped plan back and not the variant's.
    for name, turns_back in (("ampc", True), ("ampc_no_wave_off", False)):
        _, controller = _commands(name, scenario)
        assert isinstance(controller, AmpcController)
        profile = controller.closure_profile
        assert profile is not None
        profile.update(FLIGHT_S + 0.1, radial_error_m=0.8, x_probe_m=-1.0)
        assert profile.waving_off is turns_back, name


def test_a_variant_is_its_bases_node_parameters(scenario: ScenarioParams) -> None:
    for name, variant in VARIANTS.items():
        base = node_parameters(variant.base, scenario)
        pairs = node_parameters(name, scenario)
        assert pairs == (*base, *variant.parameters)
        assert controller_source(name, scenario) == variant.base


class _Recorder:
    """A baseline stand-in recording the drogue it is given."""

    name = "pid"

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.seen: list[np.ndarray] = []

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        self.inner.reset(receiver, drogue)  # type: ignore[attr-defined]

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        self.seen.append(drogue.pos_ned_m.copy())
        return self.inner.step(receiver, drogue)  # type: ignore[attr-defined, no-any-return]


def test_a_fair_baseline_tracks_the_ampcs_predicted_drogue(scenario: ScenarioParams) -> None:
    fair = make_controller("pid_fair", scenario)
    assert isinstance(fair, EstimatedDrogueController)
    assert isinstance(fair.estimator, AmpcDrogueEstimate)
    assert fair.estimator.params.drogue_predictor == "wind_arx"  # the shipped AMPC's
    assert fair.estimator.lead_s == 0.5
    recorder = _Recorder(fair.inner)
    fair.inner = recorder  # type: ignore[assignment]
    truth: list[np.ndarray] = []
    estimate = fair.estimator.estimate

    def spy(receiver: AircraftState, drogue: DrogueState) -> DrogueState:
        truth.append(drogue.pos_ned_m.copy())
        return estimate(receiver, drogue)

    fair.estimator.estimate = spy  # type: ignore[method-assign]
    run_docking(scenario, fair)
    seen, real = np.array(recorder.seen), np.array(truth[1:])
    n = min(len(seen), len(real))
    offset = np.linalg.norm(seen[:n] - real[:n], axis=1)
    assert n > 50 and np.max(offset) > 0.02  # the predicted drogue, not the one measured
    assert np.max(offset) < 2.0  # half a second ahead of a drogue that moves < 1 m/s
    raw = make_controller("pid", scenario)
    assert not isinstance(raw, EstimatedDrogueController)  # the default is unchanged
    # The fair gains are the ones retuned on the estimate (config/baseline_node_fair.yaml).
    assert fair.inner.inner.params != raw.params  # type: ignore[attr-defined]


def test_a_study_builds_its_own_variant(scenario: ScenarioParams) -> None:
    lead = ControllerVariant("ndi_lead", "ndi", (("drogue_estimate", "filtered_predicted"),
                                                  ("drogue_lead_s", 1.0)), "a study's")
    built = build_variant(lead, scenario)
    assert isinstance(built, EstimatedDrogueController) and built.name == "ndi"
    assert isinstance(built.estimator, AmpcDrogueEstimate) and built.estimator.lead_s == 1.0
    with pytest.raises(ControllerError, match="sac"):
        build_variant(ControllerVariant("x", "sac", (), ""), scenario)
    with pytest.raises(ParameterError) as err:
        build_variant(ControllerVariant("y", "ampc", (("ltv_points", 99),), ""), scenario)
    assert err.value.name == "ltv_points"
