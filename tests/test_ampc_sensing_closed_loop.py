"""The AMPC on a measured drogue in the closed loop (JSBSim receiver, hose-drogue, mode switch,
the scenario's relative navigation): the complementary drogue filter is what makes the
``modest`` navigation flyable. The filter's own unit tests are beside the package
(src/refuel_ampc_node/test/test_ampc_drogue_filter.py)."""

from __future__ import annotations

from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams, load_ampc_params, scenario_overrides
from refuel_core.constants import CAPTURE_RADIUS_M
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_evaluation.metrics import DockingMetrics, compute_metrics
from refuel_mission.inprocess import run_docking

#: A tuning seed (>= 1000), not an evaluation seed.
SEED = 1001


def _params(scenario: ScenarioParams, *overrides: str) -> AmpcParams:
    """The shipped YAML with what the scenario sets (as the runners and the launch do)."""
    return load_ampc_params(overrides=(*scenario_overrides(scenario), *overrides))


def _fly(scenario: ScenarioParams, params: AmpcParams) -> DockingMetrics:
    result = run_docking(scenario.with_seed(SEED), AmpcController(params))
    return compute_metrics(result.trace)


def test_the_filter_makes_the_modest_sensing_flyable() -> None:
    """Tuning seed 1001 under the modest relative navigation (2 cm, 5 cm/s, one period late):
    the raw measurement (gain 1) leaves the probe wandering (no docking), the shipped filter
    docks. The runners tell the AMPC its drogue is measured from the scenario."""
    scenario = load_scenario("paper", ("sensing.preset:=modest",))
    shipped = _params(scenario)
    assert shipped.drogue_measured and shipped.drogue_filter_gain < 1.0
    raw = _fly(scenario, _params(scenario, "drogue_filter_gain:=1.0"))
    m = _fly(scenario, shipped)
    assert not raw.success
    assert m.success and m.miss_distance_m <= CAPTURE_RADIUS_M
    assert m.rmse_y_m < raw.rmse_y_m
