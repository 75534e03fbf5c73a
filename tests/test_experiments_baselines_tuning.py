"""Tuning: the same seed reproduces the same gains (tiny budget), another seed searches
elsewhere, the parameter paths and the cost formula, seeds disjoint from the evaluation's."""

from __future__ import annotations

import math

import pytest
import yaml
from refuel_baseline_node.pid import PidParams
from refuel_baseline_node.presets import calm_scenario
from refuel_core.params import build
from refuel_evaluation.metrics import DockingMetrics

from experiments.baselines.tuning import (
    FAILURE_WEIGHT_M,
    MISS_CAP_M,
    NO_CROSSING_WEIGHT_M,
    SATURATION_WEIGHT_M,
    get_path,
    result_yaml,
    run_cost,
    search_space,
    set_path,
    tune,
)

#: A 4 s run from 6 m behind: the probe never reaches the drogue, so the cost is the time-limit
#: penalty plus RMSE and saturation, which still depends on every gain.
TINY_SCENARIO = calm_scenario(time_limit_s=4.0)
TINY_SEEDS = (1000,)


def _tiny(seed: int) -> object:
    return tune("pid", seed=seed, budget=2, tuning_seeds=TINY_SEEDS, scenario=TINY_SCENARIO,
                workers=1, lam=2, progress=False)


def test_same_seed_reproduces_the_gains() -> None:
    a = _tiny(5)
    b = _tiny(5)
    assert a.values == b.values  # type: ignore[attr-defined]
    assert a.history == b.history  # type: ignore[attr-defined]
    assert a.best_cost <= a.initial_cost  # type: ignore[attr-defined]
    # Another seed draws other candidates.
    c = _tiny(6)
    assert c.history[1][1] != a.history[1][1]  # type: ignore[attr-defined]


def test_tuned_yaml_loads_back_into_the_params() -> None:
    result = _tiny(5)
    text = result_yaml(result, "test")  # type: ignore[arg-type]
    doc = yaml.safe_load(text)
    values = doc["baseline_node"]["ros__parameters"]["pid"]
    params = build(PidParams, values)
    for path, value in result.values.items():  # type: ignore[attr-defined]
        assert get_path(params, path) == pytest.approx(value, rel=1e-12)


def test_paths_get_and_set_nested_and_tuple_fields() -> None:
    p = PidParams()
    q = set_path(p, "gains.z_pitch.kd", 0.123)
    assert get_path(q, "gains.z_pitch.kd") == 0.123
    assert get_path(p, "gains.z_pitch.kd") != 0.123  # frozen original untouched
    from refuel_baseline_node.ndi import NdiParams

    n = set_path(NdiParams(), "position_omega_radps.1", 0.9)
    assert n.position_omega_radps == (0.35, 0.9, 0.7)


def test_search_box_brackets_the_defaults() -> None:
    params = PidParams()
    for gain in search_space("pid", params):
        g0 = get_path(params, gain.path)
        assert gain.low < g0 < gain.high
        assert gain.to_value(gain.to_unit(g0)) == pytest.approx(g0, rel=1e-12)


def _metrics(**over: object) -> DockingMetrics:
    base: dict[str, object] = dict(
        success=True, crossed=True, miss_distance_m=0.1, closure_speed_mps=1.0,
        breakaway=False, breakaway_reason="", time_to_dock_s=10.0,
        rmse_x_m=0.3, rmse_y_m=0.4, rmse_z_m=1.2, overshoot_y_m=0.0, overshoot_z_m=0.0,
        pitch_std_deg=1.0, energy_rad2s=0.01, saturation_rate=0.02, duration_s=10.0,
    )
    base.update(over)
    return DockingMetrics(**base)  # type: ignore[arg-type]


def test_cost_formula() -> None:
    ok = _metrics()
    assert run_cost(ok) == pytest.approx(0.1 + 1.3 + SATURATION_WEIGHT_M * 0.02)
    failed = _metrics(success=False, crossed=False, miss_distance_m=math.nan)
    assert run_cost(failed) == pytest.approx(MISS_CAP_M + 1.3 + SATURATION_WEIGHT_M * 0.02
                                             + FAILURE_WEIGHT_M + NO_CROSSING_WEIGHT_M)
    missed = _metrics(success=False, miss_distance_m=0.7)
    assert run_cost(missed) == pytest.approx(0.7 + 1.3 + SATURATION_WEIGHT_M * 0.02
                                             + FAILURE_WEIGHT_M)


def test_tuning_refuses_evaluation_seeds() -> None:
    with pytest.raises(ValueError, match="disjoint"):
        tune("pid", seed=0, budget=0, tuning_seeds=(3,), scenario=TINY_SCENARIO, workers=1,
             progress=False)
