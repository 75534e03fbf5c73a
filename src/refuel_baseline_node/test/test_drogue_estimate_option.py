"""The baselines' drogue-estimate option: raw by default (the paper's baselines, unchanged),
filtered_predicted only with an estimator, and the estimator's drogue is the one tracked."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_baseline_node.drogue_estimate import DrogueEstimate, EstimatedDrogueController
from refuel_baseline_node.pid import PidController
from refuel_core.params import ParameterError
from refuel_core.records import AircraftState, DrogueState

from refuel_baseline_node.config import (
    BaselineKind,
    BaselineNodeParams,
    build_controller,
    load_baseline_params,
)


class _Shift:
    """An estimator that moves the drogue 1 m forward."""

    def __init__(self) -> None:
        self.resets = 0

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        self.resets += 1

    def estimate(self, receiver: AircraftState, drogue: DrogueState) -> DrogueState:
        return DrogueState(drogue.t_s, drogue.pos_ned_m + np.array([1.0, 0.0, 0.0]),
                           drogue.vel_ned_mps)


def test_the_default_is_the_raw_drogue() -> None:
    params = load_baseline_params()
    assert params.drogue_estimate is DrogueEstimate.RAW
    assert isinstance(build_controller(params), PidController)


def test_filtered_predicted_needs_an_estimator_and_raw_refuses_one() -> None:
    fair = load_baseline_params(overrides=("drogue_estimate:=filtered_predicted",))
    with pytest.raises(ParameterError) as err:
        build_controller(fair)
    assert err.value.name == "drogue_estimate"
    with pytest.raises(ParameterError) as err:
        build_controller(BaselineNodeParams(), estimator=_Shift())
    assert err.value.name == "drogue_estimate"
    wrapped = build_controller(fair, BaselineKind.NDI, estimator=_Shift())
    assert isinstance(wrapped, EstimatedDrogueController) and wrapped.name == "ndi"


@pytest.mark.parametrize(("override", "field"), [("drogue_estimate:=predicted",
                                                  "drogue_estimate"),
                                                 ("drogue_lead_s:=5.0", "drogue_lead_s"),
                                                 ("drogue_lead_s:=-0.1", "drogue_lead_s")])
def test_a_bad_estimate_option_names_its_field(override: str, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        load_baseline_params(overrides=(override,))
    assert err.value.name == field


class _Inner:
    name = "pid"

    def __init__(self) -> None:
        self.drogues: list[np.ndarray] = []

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        self.drogues.append(drogue.pos_ned_m)

    def step(self, receiver: AircraftState, drogue: DrogueState) -> object:
        self.drogues.append(drogue.pos_ned_m)
        return None


def test_the_wrapped_baseline_sees_the_estimated_drogue() -> None:
    inner, shift = _Inner(), _Shift()
    controller = EstimatedDrogueController(inner, shift)  # type: ignore[arg-type]
    z = np.zeros(3)
    receiver = AircraftState(t_s=0.0, pos_ned_m=z, vel_ned_mps=np.array([120.0, 0.0, 0.0]),
                             vel_body_mps=np.array([120.0, 0.0, 0.0]), euler_rad=z,
                             rates_body_radps=z, airspeed_mps=120.0, alpha_rad=0.0,
                             beta_rad=0.0, surfaces_rad=z, throttle=0.5, wind_ned_mps=z,
                             probe_tip_ned_m=np.array([2.0, 0.0, 0.0]))
    drogue = DrogueState(0.0, np.array([10.0, 0.0, -5.0]), np.array([120.0, 0.0, 0.0]))
    controller.reset(receiver, drogue)
    controller.step(receiver, drogue)
    assert shift.resets == 1
    assert all(np.allclose(p, [11.0, 0.0, -5.0]) for p in inner.drogues)
