"""The fair baselines in the studies: a spec with ``drogue_lead_s`` flies the baseline on the
AMPC's drogue estimate, and the tuning writes the estimate's parameters beside the gains."""

from __future__ import annotations

import pytest
import yaml
from refuel_ampc_node.drogue_estimate import AmpcDrogueEstimate
from refuel_baseline_node.drogue_estimate import EstimatedDrogueController
from refuel_baseline_node.pid import PidParams
from refuel_core.scenarios import load_scenario

from experiments.baselines.flights import ControllerSpec, build
from experiments.baselines.tuning import TuningResult, result_yaml


def test_a_spec_with_a_lead_flies_on_the_ampcs_estimate() -> None:
    scenario = load_scenario("paper").with_seed(1000)
    fair = build(ControllerSpec("pid", PidParams(), 0.75), scenario)
    assert isinstance(fair, EstimatedDrogueController)
    assert isinstance(fair.estimator, AmpcDrogueEstimate) and fair.estimator.lead_s == 0.75
    assert not isinstance(build(ControllerSpec("pid", PidParams()), scenario),
                          EstimatedDrogueController)
    with pytest.raises(ValueError, match="drogue_lead_s"):
        ControllerSpec("ampc", None, 0.5)


def test_the_tuned_yaml_carries_the_estimate() -> None:
    result = TuningResult("pid", PidParams(), {}, 1.0, 0.5, 0, [])
    doc = yaml.safe_load(result_yaml(result, "header", 0.5))
    group = doc["baseline_node"]["ros__parameters"]
    assert group["drogue_estimate"] == "filtered_predicted" and group["drogue_lead_s"] == 0.5
    assert "drogue_estimate" not in yaml.safe_load(result_yaml(result, "header"))[
        "baseline_node"]["ros__parameters"]
