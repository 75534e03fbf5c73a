"""The AMPC's reference: the AR-RLS drogue predictor (learns an oscillation, falls back when it
cannot be trusted), the fixed increment-AR predictor (exact on its own process, validated
parameters; its identification: tests/test_experiments_ampc_identify.py), the velocity
predictor's formulas and the gated closure plan."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.reference import (
    ArDroguePredictor,
    ClosurePlanner,
    ClosureProfile,
    DroguePredictor,
    HoldDroguePredictor,
    IncrementArDroguePredictor,
    WaveOff,
)
from refuel_core.params import ParameterError

DT = 0.1
HORIZON: npt.NDArray[np.float64] = DT * np.arange(1, 21, dtype=float)


def _ar(order: int = 4) -> ArDroguePredictor:
    return ArDroguePredictor(order, 0.99, DT, 5.0, DroguePredictor(0.3, 1.0, DT))


def test_ar_predictor_learns_a_damped_oscillation() -> None:
    """A sampled damped sinusoid plus offset obeys an exact AR(2) recursion with a constant, so
    after a few seconds the 2 s prediction must be nearly exact - where the velocity
    extrapolation is off by metres."""
    w, zeta, amp = 2 * math.pi * 0.2, 0.02, 0.8

    def pos(t: float) -> np.ndarray:
        y = amp * math.exp(-zeta * w * t) * math.sin(w * t)
        return np.array([0.1, y, 0.5 * y + 0.3])

    def vel(t: float, h: float = 1e-6) -> np.ndarray:
        return (pos(t + h) - pos(t - h)) / (2 * h)

    ar = _ar(order=4)
    cv = DroguePredictor(0.3, math.inf, DT)
    ar.reset(vel(0.0))
    cv.reset(vel(0.0))
    for k in range(150):
        t = k * DT
        ar.observe(pos(t), vel(t))
        cv.observe(pos(t), vel(t))
    t_now = 149 * DT
    truth = np.array([pos(t_now + s) for s in HORIZON])
    p_ar, v_ar = ar.predict(pos(t_now), HORIZON)
    p_cv, _ = cv.predict(pos(t_now), HORIZON)
    assert np.max(np.abs(p_ar - truth)) < 0.01
    assert np.max(np.abs(p_cv - truth)) > 0.3
    # Velocities are the differences of the predicted positions.
    np.testing.assert_allclose(v_ar[1:], np.diff(p_ar, axis=0) / DT)
    assert ar.fallback_predictions == 0


def test_ar_predictor_falls_back_until_trained_and_when_implausible() -> None:
    ar = _ar(order=3)
    ar.reset(np.array([0.0, 1.0, 0.0]))
    ar.observe(np.zeros(3), np.array([0.0, 1.0, 0.0]))
    fallback = DroguePredictor(0.3, 1.0, DT)
    fallback.reset(np.array([0.0, 1.0, 0.0]))
    expected, _ = fallback.predict(np.zeros(3), HORIZON)
    got, _ = ar.predict(np.zeros(3), HORIZON)
    np.testing.assert_allclose(got, expected)
    assert ar.fallback_predictions == 1
    # A violently growing sequence makes the fitted model extrapolate beyond max_excursion.
    ar = _ar(order=2)
    ar.reset(np.zeros(3))
    for k in range(40):
        x = 1.3**k * 1e-3
        ar.observe(np.array([x, x, x]), np.zeros(3))
    before = ar.fallback_predictions
    p, v = ar.predict(np.full(3, 1.3**39 * 1e-3), HORIZON)
    assert ar.fallback_predictions == before + 1
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(v))


def test_velocity_predictor_formulas() -> None:
    pr = DroguePredictor(filter_tau_s=0.5, decay_s=2.0, dt_s=DT)
    pr.reset(np.array([1.0, 0.0, 0.0]))
    pr.update(np.array([0.0, 0.0, 0.0]))
    alpha = math.exp(-DT / 0.5)
    assert pr.velocity_mps[0] == pytest.approx(alpha)
    p, v = pr.predict(np.zeros(3), np.array([1.0]))
    assert p[0, 0] == pytest.approx(alpha * 2.0 * (1 - math.exp(-0.5)))
    assert v[0, 0] == pytest.approx(alpha * math.exp(-0.5))
    with pytest.raises(ValueError):
        DroguePredictor(0.0, 1.0, DT)


def test_closure_profile_ramp_and_cruise() -> None:
    prof = ClosureProfile(t0_s=2.0, x0_m=-10.0, v0_mps=0.2, closure_speed_mps=1.0,
                          accel_mps2=0.4)
    assert prof.ramp_end_s == pytest.approx(2.0)
    t = np.array([2.0, 3.0, 4.0, 6.0])
    np.testing.assert_allclose(prof.velocity_mps(t), [0.2, 0.6, 1.0, 1.0])
    np.testing.assert_allclose(prof.position_m(t), [-10.0, -9.6, -8.8, -6.8])


def test_closure_planner_holds_in_the_gate_until_aligned() -> None:
    plan = ClosurePlanner(1.0, 0.5, gate_window_m=(3.0, 1.0), gate_radius_m=0.3)
    plan.reset(0.0, -6.0, 1.0)
    t = 0.0
    # Misaligned all the way: it advances at 1 m/s until the gate, then stops inside it.
    for _ in range(100):
        t += DT
        plan.update(t, radial_error_m=0.8)
    x_held = float(plan.position_m(np.array(t)))
    assert -3.0 - 1.0 <= x_held <= -1.0
    assert plan.holding and plan.speed_mps == pytest.approx(0.0)
    xs, vs = plan.horizon(t, t + HORIZON)
    np.testing.assert_allclose(xs, x_held)
    # Aligned: it accelerates at 0.5 m/s^2 back to the closure speed and crosses the plane.
    for _ in range(100):
        t += DT
        plan.update(t, radial_error_m=0.1)
    assert not plan.holding
    assert plan.speed_mps == pytest.approx(1.0)
    assert float(plan.position_m(np.array(t))) > 0.0
    # Past the gate's end, misalignment no longer stops it (the last metre is committed).
    plan.reset(0.0, -0.9, 1.0)
    plan.update(DT, radial_error_m=5.0)
    assert not plan.holding and plan.speed_mps == pytest.approx(1.0)


def test_wave_off_backs_the_plan_off_and_approaches_again_through_the_gate() -> None:
    """Misaligned inside the wave-off range: the plan turns back to the stand-off distance; there
    the gate holds it until aligned; aligned, it closes again and crosses (one wave-off)."""
    wave = WaveOff(range_m=1.0, radius_m=0.3, back_to_m=3.2, speed_mps=0.5, accel_mps2=2.0)
    plan = ClosurePlanner(1.0, 0.5, gate_window_m=(6.0, 3.2), gate_radius_m=0.5, wave_off=wave)
    plan.reset(0.0, -2.0, 1.0)
    t = 0.0
    xs = []
    for _ in range(30):  # 3 s, aligned: it reaches the wave-off range at full closure speed
        t += DT
        plan.update(t, radial_error_m=0.1)
        xs.append(plan.position_now_m)
    assert plan.wave_offs == 0 and xs[-1] > -1.0
    plan.update(t + DT, radial_error_m=0.6)  # the basket swings off the probe
    t += DT
    assert plan.waving_off and plan.wave_offs == 1
    # The horizon turns back at the wave-off's 2 m/s^2 (from 1 m/s: stopped 0.25 m on, backing
    # off at 0.5 m/s 0.75 s after the wave-off began).
    horizon_x, horizon_v = plan.horizon(t, t + HORIZON)
    assert horizon_v[-1] == pytest.approx(-0.5)
    assert float(np.max(horizon_x)) - plan.position_now_m < 0.25
    lowest = math.inf
    for _ in range(200):  # misaligned (0.6 m > gate 0.5 m): back to 3.2 m, then held there
        t += DT
        plan.update(t, radial_error_m=0.6)
        lowest = min(lowest, plan.position_now_m)
    assert not plan.waving_off and plan.holding
    assert -3.2 - 0.5 < lowest <= -3.2
    assert plan.position_now_m < -3.2 + 0.05
    for _ in range(100):  # aligned: through the gate and across the plane, no second wave-off
        t += DT
        plan.update(t, radial_error_m=0.1)
    assert plan.position_now_m > 0.0 and plan.wave_offs == 1
    plan.reset(t, -5.0, 0.0)
    assert plan.wave_offs == 0 and not plan.waving_off


def test_wave_off_is_decided_by_the_probe_not_the_plan() -> None:
    """The probe lags its plan: a misaligned probe 0.8 m behind the drogue starts a wave-off
    even while the plan is still 2 m out, and a plan inside the range does not when the probe
    is still 3 m behind."""
    wave = WaveOff(range_m=1.0, radius_m=0.3, back_to_m=3.2, speed_mps=0.5, accel_mps2=2.0)
    plan = ClosurePlanner(1.0, 0.5, gate_window_m=(6.0, 3.2), gate_radius_m=0.5, wave_off=wave)
    plan.reset(0.0, -2.0, 1.0)
    plan.update(DT, radial_error_m=0.6, x_probe_m=-0.8)
    assert plan.waving_off
    plan.reset(0.0, -0.5, 1.0)
    plan.update(DT, radial_error_m=0.6, x_probe_m=-3.0)
    assert not plan.waving_off
    plan.update(2 * DT, radial_error_m=0.6, x_probe_m=math.nan)  # no measurement: the plan's X
    assert plan.waving_off


def _first_wave_off_x(lookahead_s: float, growth_mps: float) -> float:
    """The probe's X [m] at which a wave-off starts for a probe closing at 1 m/s from 2 m out
    whose radial error grows from 0.1 m at ``growth_mps`` (nan: never)."""
    wave = WaveOff(range_m=2.0, radius_m=0.4, back_to_m=3.2, speed_mps=0.5, accel_mps2=2.0,
                   lookahead_s=lookahead_s)
    plan = ClosurePlanner(1.0, 0.5, gate_window_m=(6.0, 3.2), gate_radius_m=0.5, wave_off=wave)
    plan.reset(0.0, -2.0, 1.0)
    for k in range(1, 20):
        x_probe = -2.0 + 1.0 * k * DT
        plan.update(k * DT, radial_error_m=0.1 + growth_mps * k * DT, x_probe_m=x_probe)
        if plan.waving_off:
            return x_probe
    return math.nan


def test_the_look_ahead_waves_off_where_the_error_is_heading() -> None:
    """At 0.3 m/s of outward drift the error reaches 0.4 m at 1 m from the drogue: without the
    look-ahead the wave-off starts there; with 0.5 s it starts where error + 0.3 m/s x 0.5 s
    first exceeds 0.4 m (one cycle after 0.5 m out, as cycles fall), a steady error never
    waves off early, and a shrinking one counts as steady."""
    now = _first_wave_off_x(0.0, 0.3)
    ahead = _first_wave_off_x(0.5, 0.3)
    assert now == pytest.approx(-1.0, abs=DT + 1e-9)
    assert ahead == pytest.approx(-1.5, abs=DT + 1e-9)
    assert math.isnan(_first_wave_off_x(0.5, 0.0))
    assert math.isnan(_first_wave_off_x(0.5, -0.01))
    with pytest.raises(ValueError, match="wave-off"):
        WaveOff(range_m=1.0, radius_m=0.3, back_to_m=3.2, speed_mps=0.5, accel_mps2=2.0,
                lookahead_s=-1.0)


def test_without_wave_off_the_last_metre_is_committed() -> None:
    plan = ClosurePlanner(1.0, 0.5, gate_window_m=(6.0, 3.2), gate_radius_m=0.5)
    plan.reset(0.0, -0.9, 1.0)
    plan.update(DT, radial_error_m=5.0)
    assert not plan.waving_off and plan.wave_offs == 0 and plan.speed_mps == pytest.approx(1.0)


@pytest.mark.parametrize("kwargs", [
    {"range_m": 0.0, "radius_m": 0.3, "back_to_m": 3.2, "speed_mps": 0.5, "accel_mps2": 2.0},
    {"range_m": 1.0, "radius_m": -0.3, "back_to_m": 3.2, "speed_mps": 0.5, "accel_mps2": 2.0},
    {"range_m": 1.0, "radius_m": 0.3, "back_to_m": 0.5, "speed_mps": 0.5, "accel_mps2": 2.0},
    {"range_m": 1.0, "radius_m": 0.3, "back_to_m": math.inf, "speed_mps": 0.5,
     "accel_mps2": 2.0},
    {"range_m": 1.0, "radius_m": 0.3, "back_to_m": 3.2, "speed_mps": 0.0, "accel_mps2": 2.0},
    {"range_m": 1.0, "radius_m": 0.3, "back_to_m": 3.2, "speed_mps": 0.5, "accel_mps2": 0.0},
])
def test_wave_off_is_validated(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError, match="wave-off"):
        WaveOff(**kwargs)


def test_wave_off_parameters_are_validated_naming_the_field() -> None:
    with pytest.raises(ParameterError, match="wave_off_back_to_m"):
        AmpcParams(wave_off_range_m=2.0, wave_off_back_to_m=1.5)
    AmpcParams(wave_off_range_m=0.0, wave_off_back_to_m=0.5)  # off: the stand-off is unused


def _increment_ar(coeffs: np.ndarray) -> IncrementArDroguePredictor:
    return IncrementArDroguePredictor(coeffs, DT, len(HORIZON), 5.0, DroguePredictor(0.3, 1.0, DT))


def test_increment_ar_prediction_is_exact_for_a_noise_free_process() -> None:
    """Positions whose increments follow the model exactly (a damped 0.2 Hz oscillation of the
    increments, any offset) are predicted exactly over the whole horizon, at any level."""
    w, zeta = 2 * math.pi * 0.2, 0.05
    pole = math.exp(-zeta * w * DT)
    b = np.array([2 * pole * math.cos(w * DT * math.sqrt(1 - zeta**2)), -pole**2])
    coeffs = np.array([b, b, b])
    inc = [0.05, 0.04]
    for _ in range(60):
        inc.append(b[0] * inc[-1] + b[1] * inc[-2])
    pos = np.cumsum(inc) + 3.7  # an arbitrary level: the model is offset-free
    pred = _increment_ar(coeffs)
    k = 30
    for j in range(k + 1):
        pred.observe(np.full(3, pos[j]), np.zeros(3))
    out, vel = pred.predict(np.full(3, pos[k]), HORIZON)
    np.testing.assert_allclose(out[:, 1], pos[k + 1:k + 1 + len(HORIZON)], atol=1e-12)
    np.testing.assert_allclose(vel[:, 2], np.diff(pos[k:k + 1 + len(HORIZON)]) / DT, atol=1e-10)
    assert pred.fallback_predictions == 0


def test_increment_ar_falls_back_until_it_has_p_plus_one_samples() -> None:
    coeffs = np.array([[0.9, -0.2]] * 3)
    pred = _increment_ar(coeffs)
    for j in range(2):
        pred.observe(np.full(3, 0.1 * j), np.ones(3))
        pred.predict(np.full(3, 0.1 * j), HORIZON)
    assert pred.fallback_predictions == 2
    pred.observe(np.full(3, 0.2), np.ones(3))
    pred.predict(np.full(3, 0.2), HORIZON)
    assert pred.fallback_predictions == 2


def test_shipped_increment_ar_coefficients_are_stable_and_validated() -> None:
    p = AmpcParams()
    assert p.drogue_predictor == "increment_ar"
    with pytest.raises(ParameterError, match="drogue_increment_ar_y"):
        AmpcParams(drogue_increment_ar_y=(1.5, 0.0))  # increments would grow: pole at 1.5
    with pytest.raises(ParameterError, match="drogue_increment_ar_x"):
        AmpcParams(drogue_increment_ar_x=(0.5,))  # order differs from the other axes


def test_the_hold_predictor_keeps_the_drogue_where_it_is_seen() -> None:
    predictor = HoldDroguePredictor()
    predictor.observe(np.array([1.0, 2.0, 3.0]), np.array([0.5, 0.5, 0.5]))
    pos, vel = predictor.predict(np.array([0.1, -0.2, 0.3]), np.arange(1, 21) * 0.1)
    assert pos.shape == (20, 3) and vel.shape == (20, 3)
    assert np.all(pos == np.array([0.1, -0.2, 0.3])) and np.all(vel == 0.0)
