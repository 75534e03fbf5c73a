"""Conventional PID: loop law and anti-windup against hand computation, saturation count, bad
input and parameter validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_baseline_node.limits import ActuatorLimitParams, SaturationMonitor
from refuel_baseline_node.pid import AntiWindup, PidController, PidLoop, PidParams
from refuel_baseline_node.reference import ReferenceParams
from refuel_core.constants import SURFACE_LIMIT_RAD, SURFACE_RATE_LIMIT_RADPS
from refuel_core.records import ActuatorCommand, AircraftState, ControllerStatus, DrogueState

DT = 0.02
HOLD = ReferenceParams(closure_enabled=False)


# --- the loop law ---------------------------------------------------------------------------
def test_pid_loop_matches_hand_computed_law() -> None:
    loop = PidLoop(-10.0, 10.0, AntiWindup.CLAMPING, DT)
    kp, ki, kd = 2.0, 0.5, 0.3
    integ = 0.0
    rng = np.random.default_rng(3)
    for _ in range(50):
        e, de = rng.uniform(-1, 1, 2)
        out = loop.step(e, de, kp, ki, kd)
        expected = kp * e + integ + kd * de
        assert out.output == pytest.approx(expected, abs=1e-12)
        assert not out.saturated
        integ += ki * e * DT
        assert loop.integrator == pytest.approx(integ, abs=1e-12)


def _saturate(mode: AntiWindup, ticks: int) -> tuple[PidLoop, list[float]]:
    """A loop held at a constant error of 1 whose output limit (0.5) is below kp*e (1.0)."""
    loop = PidLoop(-0.5, 0.5, mode, DT)
    history = []
    for _ in range(ticks):
        loop.step(1.0, 0.0, 1.0, 2.0, 0.0)
        history.append(loop.integrator)
    return loop, history


def test_anti_windup_modes_differ_under_saturation() -> None:
    ticks = 500  # 10 s
    off, _ = _saturate(AntiWindup.OFF, ticks)
    clamp, clamp_hist = _saturate(AntiWindup.CLAMPING, ticks)
    back, back_hist = _saturate(AntiWindup.BACK_CALCULATION, ticks)
    # OFF: the integrator grows as ki e t without bound (textbook windup).
    assert off.integrator == pytest.approx(2.0 * 1.0 * DT * ticks, rel=1e-9)
    # Clamping: u = kp e + I is beyond the limit from the first tick, so I never integrates.
    assert max(abs(v) for v in clamp_hist) <= 0.5
    assert clamp.integrator == 0.0
    # Back-calculation: dI/dt = ki e + (u_sat - u)/Tt with Tt = Ti = kp/ki = 0.5 s (kd = 0);
    # fixed point I* = u_sat - kp e + ki e Tt = 0.5 - 1 + 1 = 0.5.
    tt = 1.0 / 2.0
    i_star = 0.5 - 1.0 + 2.0 * 1.0 * tt
    assert back.integrator == pytest.approx(i_star, abs=1e-6)
    assert back_hist[-1] < off.integrator / 10.0


def test_clamping_integrator_recovers_when_error_reverses() -> None:
    loop = PidLoop(-0.5, 0.5, AntiWindup.CLAMPING, DT)
    for _ in range(100):
        loop.step(0.3, 0.0, 1.0, 1.0, 0.0)  # unsaturated: integrates up to its bound
    assert 0.0 < loop.integrator <= 0.5
    before = loop.integrator
    loop.step(-0.2, 0.0, 1.0, 1.0, 0.0)
    assert loop.integrator == pytest.approx(before - 0.2 * DT)


def test_freeze_holds_a_clamping_integrator_only() -> None:
    clamp = PidLoop(-10.0, 10.0, AntiWindup.CLAMPING, DT)
    clamp.step(1.0, 0.0, 1.0, 1.0, 0.0, freeze=True)
    assert clamp.integrator == 0.0
    off = PidLoop(-10.0, 10.0, AntiWindup.OFF, DT)
    off.step(1.0, 0.0, 1.0, 1.0, 0.0, freeze=True)
    assert off.integrator == pytest.approx(DT)


def test_loop_rejects_bad_construction() -> None:
    with pytest.raises(ValueError, match="limits"):
        PidLoop(1.0, -1.0, AntiWindup.OFF, DT)
    with pytest.raises(ValueError, match="dt_s"):
        PidLoop(-1.0, 1.0, AntiWindup.OFF, 0.0)


# --- saturation count -----------------------------------------------------------------------
def test_saturation_monitor_magnitude_and_rate() -> None:
    mon = SaturationMonitor(ActuatorLimitParams(), DT)
    mon.reset(ActuatorCommand(0.0, 0.0, 0.0, 0.5))
    step = SURFACE_RATE_LIMIT_RADPS * DT
    assert not mon.update(ActuatorCommand(0.99 * step, 0.0, 0.0, 0.5))
    assert mon.update(ActuatorCommand(0.99 * step + 1.01 * step, 0.0, 0.0, 0.5))  # rate
    assert mon.update(ActuatorCommand(0.0, 0.0, 0.0, 1.2))  # throttle magnitude
    # From a clipped previous request, a large request is both magnitude and rate saturated.
    assert mon.update(ActuatorCommand(0.0, SURFACE_LIMIT_RAD * 1.4, 0.0, 0.5))
    # Holding the same request is still beyond the magnitude limit.
    assert mon.update(ActuatorCommand(0.0, SURFACE_LIMIT_RAD * 1.4, 0.0, 0.5))
    assert mon.ticks == 5 and mon.saturated_ticks == 4
    assert mon.rate == pytest.approx(0.8)


# --- controller-level behaviour -------------------------------------------------------------
def _state(t: float, **over: object) -> AircraftState:
    base = dict(
        t_s=t, pos_ned_m=np.array([0.0, 0.0, -6000.0]), vel_ned_mps=np.array([120.0, 0.0, 0.0]),
        vel_body_mps=np.array([120.0, 0.0, 5.0]), euler_rad=np.array([0.0, 0.05, 0.0]),
        rates_body_radps=np.zeros(3), airspeed_mps=120.0, alpha_rad=0.05, beta_rad=0.0,
        surfaces_rad=np.array([0.01, 0.0, 0.0]), throttle=0.3, wind_ned_mps=np.zeros(3),
        probe_tip_ned_m=np.array([4.8, 0.45, -6000.65]),
    )
    base.update(over)
    return AircraftState(**base)  # type: ignore[arg-type]


def _drogue(t: float) -> DrogueState:
    return DrogueState(t, np.array([12.0, 0.45, -6000.65]), np.array([120.0, 0.0, 0.0]))


def test_reset_is_bumpless_and_nan_input_is_rejected() -> None:
    ctrl = PidController(PidParams(reference=HOLD))
    s = _state(0.0)
    ctrl.reset(s, _drogue(0.0))
    out = ctrl.step(_state(0.02), _drogue(0.02))
    # Probe exactly on its reference, aircraft at rest: the request equals the held trim.
    assert out.command.elevator_rad == pytest.approx(0.01, abs=1e-9)
    assert out.command.throttle == pytest.approx(0.3, abs=1e-9)
    assert out.status is ControllerStatus.OK
    bad = _state(0.04, alpha_rad=math.nan)
    out_bad = ctrl.step(bad, _drogue(0.04))
    assert out_bad.status is ControllerStatus.INVALID_INPUT
    assert out_bad.command.is_finite()
    assert ctrl.invalid_inputs == 1


def test_params_validation_names_the_field() -> None:
    from refuel_core.params import ParameterError, build

    with pytest.raises(ParameterError, match="anti_windup"):
        build(PidParams, {"anti_windup": "sometimes"})
    with pytest.raises(ParameterError, match="kp"):
        build(PidParams, {"gains": {"z_pitch": {"kp": -1.0}}})
