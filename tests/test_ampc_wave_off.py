"""The wave-off in the closed loop (JSBSim receiver, hose-drogue, mode switch; paper scenario):
on tuning seed 1043 the basket swings 0.8 m off the probe in the last metre. Without a wave-off
the probe crosses the plane 0.5 m off centre; with the shipped one the plan turns back, the
probe backs off and comes in again, and the second approach docks (DESIGN §5: the first crossing
decides, so backing off before the plane is not a failure).
"""

from __future__ import annotations

import math

from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_core.scenarios import load_scenario
from refuel_evaluation.metrics import DockingMetrics, compute_metrics
from refuel_mission.inprocess import run_docking

#: A tuning seed (>= 1000) whose first approach goes wrong in the last metre
#: (experiments/ampc/README.md, fourth round); not an evaluation seed.
SEED = 1043
CAPTURE_RADIUS_M = 0.3
#: One approach at 0.9 m/s from 10 m takes about 12 s; a second one ends later.
FIRST_APPROACH_S = 15.0


def _fly(params: AmpcParams) -> tuple[DockingMetrics, int, float]:
    """(metrics, wave-offs flown, first crossing time [s]) of the seed's docking run."""
    controller = AmpcController(params)
    result = run_docking(load_scenario("paper", ()).with_seed(SEED), controller)
    profile = controller.closure_profile
    wave_offs = profile.wave_offs if profile is not None else 0
    return compute_metrics(result.trace), wave_offs, result.trace.crossing_t_s


def test_the_wave_off_turns_a_miss_into_a_second_approach_that_docks() -> None:
    shipped = load_ampc_params()
    assert shipped.wave_off_range_m > 0.0
    miss, without_wave_offs, without_crossing_t_s = _fly(
        load_ampc_params(overrides=("wave_off_range_m:=0.0",)))
    docked, wave_offs, crossing_t_s = _fly(shipped)
    assert without_wave_offs == 0
    assert not miss.success and miss.miss_distance_m > CAPTURE_RADIUS_M
    assert without_crossing_t_s < FIRST_APPROACH_S
    assert wave_offs >= 1
    assert docked.success and not docked.breakaway
    assert docked.miss_distance_m <= CAPTURE_RADIUS_M
    assert math.isfinite(crossing_t_s)
    assert crossing_t_s > FIRST_APPROACH_S
