"""The rendezvous target filter against its formulas: no lag on constant velocity, a first-order
decay (1 - a)^n of a position offset, attenuation of a drogue swing, pass-through at tau = 0,
rejection of bad records."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_core.records import DrogueState
from refuel_sac_node.target_filter import DrogueTargetFilter

TANKER_VEL_NED_MPS = np.array([120.0, 5.0, 0.0])
DT_S = 0.2  # the SAC decision period [s]


def _drogue(t_s: float, offset_m: np.ndarray, offset_vel_mps: np.ndarray) -> DrogueState:
    base = np.array([0.0, 0.0, -6000.0]) + TANKER_VEL_NED_MPS * t_s
    return DrogueState(t_s, base + offset_m, TANKER_VEL_NED_MPS + offset_vel_mps)


def test_constant_velocity_is_followed_without_lag() -> None:
    f = DrogueTargetFilter(1.5)
    f.reset(_drogue(0.0, np.zeros(3), np.zeros(3)))
    for k in range(1, 200):
        est = f.update(_drogue(k * DT_S, np.zeros(3), np.zeros(3)))
    truth = _drogue(199 * DT_S, np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(est.pos_ned_m, truth.pos_ned_m, atol=1e-8)
    np.testing.assert_allclose(est.vel_ned_mps, truth.vel_ned_mps, atol=1e-12)


def test_position_offset_decays_as_first_order() -> None:
    """A 1 m jump with unchanged velocity: the error after n updates is (1 - a)^n,
    a = dt / (tau + dt)."""
    tau = 1.5
    a = DT_S / (tau + DT_S)
    f = DrogueTargetFilter(tau)
    f.reset(_drogue(0.0, np.zeros(3), np.zeros(3)))
    jump = np.array([0.0, 1.0, 0.0])
    for n in range(1, 15):
        est = f.update(_drogue(n * DT_S, jump, np.zeros(3)))
        error = _drogue(n * DT_S, jump, np.zeros(3)).pos_ned_m[1] - est.pos_ned_m[1]
        assert error == pytest.approx((1.0 - a) ** n, rel=1e-9)


def _discrete_gain(freq_hz: float, tau_s: float) -> float:
    """|H| of the filter's difference equations for p = e^{j w k T}, v = j w p:
    V_f = a j w / (1 - (1-a) z^-1), P_f = ((1-a) T V_f + a) / (1 - (1-a) z^-1)."""
    a = DT_S / (tau_s + DT_S)
    w = 2.0 * math.pi * freq_hz
    z_inv = complex(math.cos(w * DT_S), -math.sin(w * DT_S))
    v_f = a * 1j * w / (1.0 - (1.0 - a) * z_inv)
    return abs(((1.0 - a) * DT_S * v_f + a) / (1.0 - (1.0 - a) * z_inv))


def test_hose_swing_is_attenuated_as_the_transfer_function_says() -> None:
    """A 1 m lateral swing comes through at the difference equations' gain (within 1 %): about
    0.74 at 0.22 Hz (the hose's first lateral mode) and 0.37 at 0.5 Hz with tau = 1.5 s; a
    0.01 Hz drift comes through whole."""

    def amplitude(freq_hz: float) -> float:
        w = 2.0 * math.pi * freq_hz
        f = DrogueTargetFilter(1.5)
        f.reset(_drogue(0.0, np.zeros(3), np.array([0.0, w, 0.0])))
        out, times = [], []
        n = int(round(24.0 / freq_hz / DT_S))
        for k in range(1, n + 1):
            t = k * DT_S
            swing = np.array([0.0, math.sin(w * t), 0.0])
            est = f.update(_drogue(t, swing, np.array([0.0, w * math.cos(w * t), 0.0])))
            out.append(est.pos_ned_m[1] - TANKER_VEL_NED_MPS[1] * t)
            times.append(t)
        # Amplitude by projection on the swing's frequency over the last 12 periods, once the
        # double pole's k (1 - a)^k transient has died out (the samples are too sparse at
        # 0.5 Hz for a max - min).
        y, t_arr = np.array(out[n // 2 :]), np.array(times[n // 2 :])
        return float(2.0 * abs(np.mean(y * np.exp(-1j * w * t_arr))))

    for freq_hz in (0.22, 0.5):
        gain = _discrete_gain(freq_hz, 1.5)
        assert amplitude(freq_hz) == pytest.approx(gain, rel=0.01)
        assert gain < 0.8
    assert amplitude(0.01) == pytest.approx(1.0, abs=0.01)


def test_zero_time_constant_passes_through() -> None:
    f = DrogueTargetFilter(0.0)
    f.reset(_drogue(0.0, np.zeros(3), np.zeros(3)))
    d = _drogue(0.2, np.array([0.3, -0.4, 0.5]), np.array([1.0, 2.0, 3.0]))
    est = f.update(d)
    np.testing.assert_array_equal(est.pos_ned_m, d.pos_ned_m)
    np.testing.assert_array_equal(est.vel_ned_mps, d.vel_ned_mps)


def test_bad_records_leave_the_estimate_and_bad_tau_is_refused() -> None:
    f = DrogueTargetFilter(1.5)
    start = f.reset(_drogue(0.0, np.zeros(3), np.zeros(3)))
    nan = _drogue(0.2, np.array([math.nan, 0.0, 0.0]), np.zeros(3))
    assert f.update(nan) is start
    stale = _drogue(0.0, np.ones(3), np.zeros(3))
    assert f.update(stale) is start
    assert np.isfinite(f.update(_drogue(0.4, np.ones(3), np.zeros(3))).pos_ned_m).all()
    with pytest.raises(ValueError, match="time_constant_s"):
        DrogueTargetFilter(-1.0)
    with pytest.raises(ValueError, match="time_constant_s"):
        DrogueTargetFilter(math.inf)
    with pytest.raises(ValueError, match="finite"):
        DrogueTargetFilter(1.0).reset(nan)


def test_clear_starts_afresh_from_the_next_record() -> None:
    """After clear(), a record earlier than the old estimate is taken as the new start (an
    episode restarted at t = 0), not refused as stale."""
    f = DrogueTargetFilter(1.5)
    f.reset(_drogue(10.0, np.zeros(3), np.zeros(3)))
    restart = _drogue(0.0, np.array([1.0, 2.0, 3.0]), np.zeros(3))
    assert f.update(restart).t_s == 10.0  # stale without clear()
    f.clear()
    est = f.update(restart)
    assert est.t_s == 0.0
    np.testing.assert_array_equal(est.pos_ned_m, restart.pos_ned_m)
