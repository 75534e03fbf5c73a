"""The AMPC's ablation switches as parameters: defaults that keep the shipped controller as it
was, and validation that names the field."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from refuel_ampc_node.controller import AmpcController, make_drogue_predictor
from refuel_ampc_node.drogue_estimate import AmpcDrogueEstimate
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_ampc_node.reference import HoldDroguePredictor
from refuel_ampc_node.wind_predictor import WindArxDroguePredictor
from refuel_core.params import ParameterError
from refuel_core.records import AircraftState, DrogueState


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


def _drogue(t_s: float, pos: np.ndarray) -> DrogueState:
    return DrogueState(t_s, pos, np.array([120.0, 0.0, 0.0]),
                       hose_points_ned_m=np.array([pos - np.array([1.0, 0.0, 0.0]), pos]))


def test_the_estimate_filters_a_measured_drogue_and_moves_the_hose_with_it() -> None:
    params = replace(AmpcParams(), drogue_measured=True, drogue_predictor="hold")
    estimate = AmpcDrogueEstimate(params, np.array([120.0, 0.0, 0.0]), 0.0)
    truth = np.array([0.0, 0.0, -6000.0])
    z = np.zeros(3)
    receiver = AircraftState(t_s=0.0, pos_ned_m=truth - np.array([10.0, 0.0, 0.0]),
                             vel_ned_mps=np.array([120.0, 0.0, 0.0]),
                             vel_body_mps=np.array([120.0, 0.0, 0.0]), euler_rad=z,
                             rates_body_radps=z, airspeed_mps=120.0, alpha_rad=0.0,
                             beta_rad=0.0, surfaces_rad=z, throttle=0.5, wind_ned_mps=z,
                             probe_tip_ned_m=truth - np.array([8.0, 0.0, 0.0]))
    estimate.reset(receiver, _drogue(0.0, truth))
    estimate.estimate(receiver, _drogue(0.0, truth))
    jump = truth + np.array([2.4, 0.1, 0.0])  # one period on, plus a 0.1 m lateral glitch
    seen = estimate.estimate(receiver, _drogue(0.02, jump))
    # The complementary filter (gain 0.02) keeps 98 % of the glitch out.
    assert abs(seen.pos_ned_m[1] - 0.1 * params.drogue_filter_gain) < 1e-9
    assert np.allclose(seen.hose_points_ned_m[-1], seen.pos_ned_m)
