"""The AMPC's ablation switches as parameters: defaults that keep the shipped controller as it
was, and validation that names the field."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_ampc_node.controller import AmpcController, make_drogue_predictor
from refuel_ampc_node.drogue_estimate import AmpcDrogueEstimate
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_ampc_node.reference import HoldDroguePredictor
from refuel_ampc_node.wind_predictor import WindArxDroguePredictor
from refuel_core.params import ParameterError


def test_the_defaults_keep_the_observer_and_the_shipped_predictor() -> None:
    assert AmpcParams().observer_enabled is True
    shipped = load_ampc_params()
    assert shipped.observer_enabled and shipped.drogue_predictor == "wind_arx"
    assert isinstance(make_drogue_predictor(shipped), WindArxDroguePredictor)
    held = load_ampc_params(overrides=("drogue_predictor:=hold",))
    assert isinstance(AmpcController(held).predictor, HoldDroguePredictor)


@pytest.mark.parametrize(("override", "field"), [
    ("observer_enabled:=3", "observer_enabled"),
    ("drogue_predictor:=none", "drogue_predictor"),
    ("wave_off_range_m:=-1.0", "wave_off_range_m"),
    ("ltv_points:=-1", "ltv_points"),
])
def test_a_bad_switch_names_its_field(override: str, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        load_ampc_params(overrides=(override,))
    assert err.value.name.endswith(field)


def test_the_drogue_estimate_refuses_a_lead_beyond_the_horizon() -> None:
    params = AmpcParams()
    horizon_s = params.np_steps * params.dt_s
    AmpcDrogueEstimate(params, np.array([120.0, 0.0, 0.0]), horizon_s)
    with pytest.raises(ValueError, match="lead_s"):
        AmpcDrogueEstimate(params, np.array([120.0, 0.0, 0.0]), horizon_s + 0.1)
