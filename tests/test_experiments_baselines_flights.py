"""The baseline studies' flights: the product's campaign runner, in seed order whatever the pool
size, the same figures as a direct run, and the scenario's parameters reaching every controller
(the AMPC's drogue filter under sensing)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from refuel_baseline_node.pid import PidController
from refuel_baseline_node.presets import light_scenario
from refuel_core.scenarios import load_scenario
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_docking

from experiments.baselines.flights import ControllerSpec, build, default_params, fly_campaign
from refuel_baseline_node.config import load_baseline_params


def test_campaign_results_do_not_depend_on_the_workers() -> None:
    """The runs are the shared runner's, in seed order, whatever the pool size."""
    spec = ControllerSpec("pid", load_baseline_params().pid)
    scenario = light_scenario(0, time_limit_s=3.0)
    serial = fly_campaign(spec, scenario, [2001, 2002], workers=1, progress=False)
    pooled = fly_campaign(spec, scenario, [2001, 2002], workers=2, progress=False)
    assert [r.seed for r in serial] == [2001, 2002]
    # assert_equal: NaN figures (no crossing in 3 s) compare equal to NaN.
    np.testing.assert_equal([r.metrics.as_dict() for r in serial],
                            [r.metrics.as_dict() for r in pooled])
    direct = run_docking(scenario.with_seed(2002), PidController(spec.params)).trace
    np.testing.assert_equal(serial[1].metrics.as_dict(), compute_metrics(direct).as_dict())
    # Without explicit parameters the registry's controller flies: the package YAML's gains.
    registry = fly_campaign(ControllerSpec("pid"), scenario, [2002], workers=1, progress=False)
    np.testing.assert_equal(registry[0].metrics.as_dict(), serial[1].metrics.as_dict())


def test_scenario_parameters_reach_the_ampc() -> None:
    """Under modest sensing the AMPC sees a measured drogue (its filter on), with explicit
    parameters as with the registry's; on the truth it does not."""
    truth = replace(load_scenario("paper"), tanker_track_rad=0.3)
    modest = load_scenario("paper", ("sensing.preset:=modest", "tanker_track_rad:=0.3"))
    for spec in (ControllerSpec("ampc"), ControllerSpec("ampc", default_params("ampc"))):
        on_truth, measured = build(spec, truth), build(spec, modest)
        assert not on_truth.params.drogue_measured  # type: ignore[attr-defined]
        assert measured.params.drogue_measured  # type: ignore[attr-defined]
        assert measured.params.tanker_track_rad == 0.3  # type: ignore[attr-defined]
