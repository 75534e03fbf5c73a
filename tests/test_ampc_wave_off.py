"""The wave-off in the closed loop (JSBSim receiver, hose-drogue, mode switch; paper scenario):
on tuning seed 1043 the basket swings 0.8 m off the probe in the last metre. Without a wave-off
the probe crosses the plane 0.5 m off centre; with the shipped one the plan turns back, the
probe backs off and comes in again, and the second approach docks (DESIGN §5: the first crossing
decides, so backing off before the plane is not a failure).
"""

from __future__ import annotations

import math

from refuel_ampc_node.evaluate_docking import run_seed
from refuel_ampc_node.params import load_ampc_params
from refuel_bringup.scenarios import load_scenario

#: A tuning seed (>= 1000) whose first approach goes wrong in the last metre (package README,
#: fourth round); not an evaluation seed.
SEED = 1043
CAPTURE_RADIUS_M = 0.3
#: One approach at 0.9 m/s from 10 m takes about 12 s; a second one ends later.
FIRST_APPROACH_S = 15.0


def test_the_wave_off_turns_a_miss_into_a_second_approach_that_docks() -> None:
    scenario = load_scenario("paper", ())
    shipped = load_ampc_params()
    assert shipped.wave_off_range_m > 0.0
    without = run_seed(scenario, load_ampc_params(overrides=("wave_off_range_m:=0.0",)), SEED)
    with_wave_off = run_seed(scenario, shipped, SEED)
    miss = without.result.metrics
    assert without.wave_offs == 0
    assert not miss.success and miss.miss_distance_m > CAPTURE_RADIUS_M
    assert without.crossing_t_s < FIRST_APPROACH_S
    docked = with_wave_off.result.metrics
    assert with_wave_off.wave_offs >= 1
    assert docked.success and not docked.breakaway
    assert docked.miss_distance_m <= CAPTURE_RADIUS_M
    assert math.isfinite(with_wave_off.crossing_t_s)
    assert with_wave_off.crossing_t_s > FIRST_APPROACH_S
