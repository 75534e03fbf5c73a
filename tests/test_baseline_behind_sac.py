"""The baselines behind the SAC rendezvous (whole missions, campaign names ``sac-<baseline>``):
the mission plan turns their engagement on in a whole mission only, and on tuning seeds a whole
mission with a baseline reaches the handover, restarts the baseline there and flies the docking
phase without the implausible command that broke every such mission away before the restart
(refuel_baseline_node.engagement)."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_baseline_node.engagement import STANDBY_DETAIL, BumplessEngagement
from refuel_core.records import AircraftState, ControlOutput, DrogueState
from refuel_core.scenario import MissionPhase
from refuel_core.scenarios import load_scenario
from refuel_drogue_node.capture import CaptureOutcome
from refuel_evaluation.campaign import (
    BEHIND_SAC_NAMES,
    FULL_CHAIN_NAME,
    docking_name,
    full_chain_docking,
    paper_comparison,
    phase_of,
)
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_mission
from refuel_mission.registry import ENGAGEMENT_PARAMETER, make_controller, node_parameters

#: Tuning seeds (>= 1000) on which each baseline behind the SAC flies its docking phase to the
#: drogue's plane (it misses there; before the restart all three broke away with an
#: implausible command within 2 s of the handover on fuzzy_pid 1002, and the NDI on 1009 flew
#: off for 29 s first).
BEHIND_SAC_SEEDS = {"pid": 1009, "fuzzy_pid": 1002, "ndi": 1009}


def test_sac_names_fly_the_whole_mission_with_their_docking_controller() -> None:
    assert BEHIND_SAC_NAMES == ("sac-pid", "sac-fuzzy_pid", "sac-ndi")
    for name in (FULL_CHAIN_NAME, *BEHIND_SAC_NAMES, "sac-pid_fair"):
        assert phase_of(name) is MissionPhase.FULL
        assert full_chain_docking(name) == name.removeprefix("sac-") == docking_name(name)
    for name in ("pid", "ampc", "pid_fair", "sac", "sac-"):
        assert phase_of(name) is MissionPhase.DOCKING and full_chain_docking(name) is None
        assert docking_name(name) == name
    world = load_scenario("paper")
    assert paper_comparison(world, "sac-ndi") == paper_comparison(world, FULL_CHAIN_NAME)


def test_the_mission_plan_enables_the_engagement_in_a_whole_mission_only() -> None:
    full = load_scenario("full")
    docking = load_scenario("paper")
    for name in ("pid", "fuzzy_pid", "ndi", "pid_fair"):
        assert (ENGAGEMENT_PARAMETER, True) in node_parameters(name, full)
        assert (ENGAGEMENT_PARAMETER, False) in node_parameters(name, docking)
        assert isinstance(make_controller(name, full), BumplessEngagement)
        assert not isinstance(make_controller(name, docking), BumplessEngagement)


@pytest.mark.parametrize("baseline", sorted(BEHIND_SAC_SEEDS))
def test_a_baseline_behind_the_sac_is_restarted_at_the_handover(baseline: str) -> None:
    scenario = paper_comparison(load_scenario("paper"), f"sac-{baseline}").with_seed(
        BEHIND_SAC_SEEDS[baseline])
    controller = make_controller(baseline, scenario)
    assert isinstance(controller, BumplessEngagement)
    ticks: list[tuple[float, float, ControlOutput]] = []
    step = controller.step

    def recording(receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        out = step(receiver, drogue)
        rng = float(np.linalg.norm(receiver.probe_tip_ned_m - drogue.pos_ned_m))
        ticks.append((receiver.t_s, rng, out))
        return out

    controller.step = recording  # type: ignore[method-assign]
    result = run_mission(scenario, controller, make_controller("sac", scenario))
    trace = result.trace
    # No implausible command: the docking phase is flown to the drogue's plane.
    assert trace.breakaway_reason != "implausible_command"
    assert compute_metrics(trace).duration_s > 5.0
    crossing = result.first_crossing
    assert crossing is not None and crossing.outcome is not CaptureOutcome.CLOSURE_TOO_FAST
    # The rendezvous reached the handover range once, and the baseline restarted there: it
    # stood by beyond 12 m and flew from its first tick within 10 m to the crossing.
    assert controller.restarts >= 1
    first_near = next(i for i, (_, rng, _) in enumerate(ticks) if rng <= 10.0)
    assert all(out.detail == STANDBY_DETAIL for _, rng, out in ticks[:first_near] if rng > 12.0)
    assert all(out.detail != STANDBY_DETAIL for t, _, out in ticks[first_near:]
               if t <= crossing.t_s)
