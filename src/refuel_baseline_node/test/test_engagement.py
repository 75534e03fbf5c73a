"""Bumpless engagement behind the SAC rendezvous (refuel_baseline_node.engagement): the plant's
own command while far, a restart at the entry into the handover range that equals a fresh
docking start to the bit, re-arming after a fall-back, no gate at all for the docking phase
alone, and the parameters' checks."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from refuel_baseline_node.drogue_estimate import EstimatedDrogueController
from refuel_baseline_node.engagement import (
    STANDBY_DETAIL,
    BumplessEngagement,
    EngagementParams,
    EngagementState,
    plant_command,
)
from refuel_baseline_node.ndi import NdiController
from refuel_baseline_node.pid import PidController
from refuel_core.params import ParameterError
from refuel_core.records import AircraftState, Controller, ControllerStatus, DrogueState

from refuel_baseline_node.config import (
    BaselineKind,
    BaselineNodeParams,
    build_controller,
    load_baseline_params,
)

DT = 0.02
#: Probe tip ahead of the CG (NED, wings level) [m].
LEVER_NED_M = np.array([7.2, 0.0, -0.65])
#: Ground speed of the tanker, the drogue and (at rest relative to it) the receiver [m/s].
V_NED_MPS = np.array([120.0, 0.0, 0.0])
ENABLED = ("engagement.enabled:=true",)


def _pair(t: float, rel_tanker_m: tuple[float, float, float],
          rel_vel_tanker_mps: tuple[float, float, float] = (0.0, 0.0, 0.0),
          **over: Any) -> tuple[AircraftState, DrogueState]:
    """Receiver and drogue at ``t``, the probe ``rel_tanker_m`` from the drogue (tanker frame at
    track 0: X north, Y left = -east, Z up = -down) moving ``rel_vel_tanker_mps`` relative to
    it."""
    drogue_pos = np.array([120.0 * t, 0.0, -6000.0])
    rel = np.array([rel_tanker_m[0], -rel_tanker_m[1], -rel_tanker_m[2]])
    rel_v = np.array([rel_vel_tanker_mps[0], -rel_vel_tanker_mps[1], -rel_vel_tanker_mps[2]])
    probe = drogue_pos + rel
    base: dict[str, Any] = dict(
        t_s=t, pos_ned_m=probe - LEVER_NED_M, vel_ned_mps=V_NED_MPS + rel_v,
        vel_body_mps=np.array([120.0, 0.0, 5.0]), euler_rad=np.array([0.0, 0.05, 0.0]),
        rates_body_radps=np.zeros(3), airspeed_mps=120.0, alpha_rad=0.05, beta_rad=0.0,
        surfaces_rad=np.array([0.01, 0.0, 0.0]), throttle=0.3, wind_ned_mps=np.zeros(3),
        probe_tip_ned_m=probe,
    )
    base.update(over)
    return AircraftState(**base), DrogueState(t, drogue_pos, V_NED_MPS.copy())


#: The far part of a whole mission: the receiver closing from 50 m while another controller
#: flies it (surfaces and throttle moving, errors large).
def _far_states(n: int = 200) -> list[tuple[AircraftState, DrogueState]]:
    out = []
    for k in range(n):
        x = -50.0 + 38.0 * k / n                       # 50 m out to 12 m out
        out.append(_pair(k * DT, (x, 3.0, -8.0), (2.0, -0.5, 0.8),
                         surfaces_rad=np.array([0.02 + 1e-4 * k, -0.01, 0.003]),
                         throttle=0.4 + 1e-3 * (k % 7)))
    return out


#: The tick at which the probe enters the handover range: offsets, relative velocity, body
#: rates, sideslip and surfaces far from the far part's.
def _near_state(t: float) -> tuple[AircraftState, DrogueState]:
    return _pair(t, (-9.9, 0.8, -0.6), (1.6, -0.4, 0.9),
                 rates_body_radps=np.array([0.05, -0.02, 0.01]), beta_rad=0.01,
                 euler_rad=np.array([0.08, 0.04, 0.01]),
                 surfaces_rad=np.array([0.05, -0.03, 0.004]), throttle=0.55)


def _kinds() -> list[BaselineKind]:
    return [BaselineKind.PID, BaselineKind.FUZZY_PID, BaselineKind.NDI]


def _fresh(kind: BaselineKind) -> Controller:
    return build_controller(load_baseline_params(), kind)


def test_docking_phase_builds_no_gate_and_the_mission_plan_enables_it() -> None:
    params = load_baseline_params()
    assert params.engagement == EngagementParams()
    assert not params.engagement.enabled
    assert (params.engagement.handover_range_m, params.engagement.restart_arm_range_m) == (
        10.0, 12.0)
    assert isinstance(build_controller(params), PidController)
    gated = build_controller(load_baseline_params(overrides=ENABLED), BaselineKind.NDI)
    assert isinstance(gated, BumplessEngagement) and gated.name == "ndi"


@pytest.mark.parametrize(("override", "field"), [
    ("engagement.restart_arm_range_m:=9.0", "restart_arm_range_m"),
    ("engagement.handover_range_m:=0.1", "handover_range_m"),
    ("engagement.handover_range_m:=.nan", "handover_range_m"),
])
def test_a_bad_engagement_range_names_its_field(override: str, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        load_baseline_params(overrides=(override,))
    assert err.value.name.split(".")[-1] == field
    with pytest.raises(ParameterError):
        EngagementParams(handover_range_m=10.0, restart_arm_range_m=9.99)


@pytest.mark.parametrize("kind", _kinds(), ids=lambda k: k.value)
def test_far_the_baseline_stands_by_with_the_plant_command(kind: BaselineKind) -> None:
    gated = build_controller(load_baseline_params(overrides=ENABLED), kind)
    assert isinstance(gated, BumplessEngagement)
    far = _far_states()
    gated.reset(*far[0])
    for receiver, drogue in far:
        out = gated.step(receiver, drogue)
        assert out.command == plant_command(receiver)
        assert (out.status, out.saturated, out.detail) == (ControllerStatus.OK, False,
                                                           STANDBY_DETAIL)
    assert gated.state is EngagementState.STANDBY and gated.restarts == 0
    inner = gated.inner
    assert isinstance(inner, PidController | NdiController)
    # Nothing was computed while far: no tracking error, the integrators as reset left them.
    assert inner.last_error is None
    if isinstance(inner, PidController):
        assert inner.loop_x.integrator == far[0][0].throttle
        assert inner.loop_y.integrator == inner.loop_z.integrator == 0.0


@pytest.mark.parametrize("kind", _kinds(), ids=lambda k: k.value)
def test_the_restart_is_a_fresh_docking_start_at_the_handover(kind: BaselineKind) -> None:
    gated = build_controller(load_baseline_params(overrides=ENABLED), kind)
    far = _far_states()
    gated.reset(*far[0])
    for receiver, drogue in far:
        gated.step(receiver, drogue)
    near = [_near_state(len(far) * DT + k * DT) for k in range(25)]
    fresh = _fresh(kind)
    fresh.reset(*near[0])
    for receiver, drogue in near:
        ours, theirs = gated.step(receiver, drogue), fresh.step(receiver, drogue)
        assert np.array_equal(ours.command.as_array(), theirs.command.as_array())
        assert (ours.status, ours.saturated) == (theirs.status, theirs.saturated)
    assert gated.state is EngagementState.ENGAGED and gated.restarts == 1
    inner = gated.inner
    if isinstance(inner, PidController) and isinstance(fresh, PidController):
        for name, loop in inner.loops.items():
            assert loop.integrator == fresh.loops[name].integrator, name


def test_without_the_gate_the_far_part_winds_the_pid_up() -> None:
    bare = _fresh(BaselineKind.PID)
    far = _far_states()
    bare.reset(*far[0])
    for receiver, drogue in far:
        bare.step(receiver, drogue)
    receiver, drogue = _near_state(len(far) * DT)
    wound = bare.step(receiver, drogue).command.as_array()
    fresh = _fresh(BaselineKind.PID)
    fresh.reset(receiver, drogue)
    started = fresh.step(receiver, drogue).command.as_array()
    # The far part's closure profile and integrators are not the handover's.
    assert np.max(np.abs(wound - started)) > 0.05


def test_the_first_command_after_the_restart_is_the_plants_when_nothing_is_off() -> None:
    gated = build_controller(load_baseline_params(overrides=ENABLED), BaselineKind.PID)
    far = _far_states()
    gated.reset(*far[0])
    for receiver, drogue in far:
        gated.step(receiver, drogue)
    # On the drogue's axis, at its speed, wings level, no rates: no error to correct, so the
    # restarted loops ask for what the plant holds (inner integrators from the surfaces and
    # throttle, outer integrators zero, derivative filters started from the rates).
    receiver, drogue = _pair(len(far) * DT, (-9.8, 0.0, 0.0),
                             surfaces_rad=np.array([0.04, -0.02, 0.003]), throttle=0.62)
    out = gated.step(receiver, drogue)
    assert gated.restarts == 1 and out.detail == ""
    assert np.allclose(out.command.as_array(), plant_command(receiver).as_array(), atol=1e-12)
    inner = gated.inner
    assert isinstance(inner, PidController)
    assert inner.loop_y.integrator == inner.loop_z.integrator == 0.0


def test_a_fall_back_past_the_arm_range_rearms_the_restart() -> None:
    gated = build_controller(load_baseline_params(overrides=ENABLED), BaselineKind.PID)
    assert isinstance(gated, BumplessEngagement)
    t = 0.0
    sequence = [(-40.0, "standby"), (-9.5, "engaged"), (-11.5, "engaged"), (-12.5, "standby"),
                (-11.0, "standby"), (-9.9, "engaged")]
    gated.reset(*_pair(t, (-40.0, 1.0, -5.0)))
    for x, expected in sequence:
        t += DT
        out = gated.step(*_pair(t, (x, 0.5, -0.5)))
        assert gated.state.value == expected, x
        assert (out.detail == STANDBY_DETAIL) is (expected == "standby")
    assert gated.restarts == 2


def test_a_start_inside_the_arm_range_flies_as_without_the_gate() -> None:
    gated = build_controller(load_baseline_params(overrides=ENABLED), BaselineKind.FUZZY_PID)
    bare = _fresh(BaselineKind.FUZZY_PID)
    states = [_pair(k * DT, (-10.4 + 0.01 * k, 0.7, -0.4), (0.3, -0.1, 0.1)) for k in range(50)]
    gated.reset(*states[0])
    bare.reset(*states[0])
    for receiver, drogue in states:
        assert gated.step(receiver, drogue) == bare.step(receiver, drogue)
    assert isinstance(gated, BumplessEngagement) and gated.restarts == 0


class _CountingShift:
    """An estimator that moves the drogue 1 m forward and counts its calls."""

    def __init__(self) -> None:
        self.resets = 0
        self.estimates = 0

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        self.resets += 1

    def estimate(self, receiver: AircraftState, drogue: DrogueState) -> DrogueState:
        self.estimates += 1
        return DrogueState(drogue.t_s, drogue.pos_ned_m + np.array([1.0, 0.0, 0.0]),
                           drogue.vel_ned_mps)


def test_a_fair_baseline_restarts_its_drogue_estimate_with_it() -> None:
    params = load_baseline_params(overrides=(*ENABLED, "drogue_estimate:=filtered_predicted"))
    shift = _CountingShift()
    gated = build_controller(params, BaselineKind.PID, estimator=shift)
    assert isinstance(gated, BumplessEngagement)
    assert isinstance(gated.inner, EstimatedDrogueController)
    far = _far_states(20)
    gated.reset(*far[0])
    for receiver, drogue in far:
        gated.step(receiver, drogue)
    assert (shift.resets, shift.estimates) == (1, 1)   # the reset's estimate only
    gated.step(*_near_state(1.0))
    # The gate judges the drogue as measured (9.9 m), not the estimate (8.9 m), and the
    # restart starts the estimate afresh with the baseline.
    assert (shift.resets, shift.estimates) == (2, 3)
    assert gated.restarts == 1


def test_node_params_default_is_the_dataclass_default() -> None:
    assert BaselineNodeParams().engagement == EngagementParams()
