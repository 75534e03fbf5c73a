"""Docking metrics against hand-computed values on synthetic traces."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_evaluation.metrics import (
    RunTrace,
    compute_metrics,
    docking_phase,
    saturation_rate,
    transient_overshoot,
)

DT = 0.02


def trace(surfaces: np.ndarray, controller_commands: int = -1,
          rel: np.ndarray | None = None) -> RunTrace:
    n = len(surfaces) + 1
    t = np.arange(n, dtype=np.float64) * DT
    if rel is None:
        rel = np.column_stack([-10.0 + t, 0.1 * np.ones(n), -0.2 * np.ones(n)])
    return RunTrace(
        t_s=t,
        rel_tanker_m=rel,
        pitch_rad=np.full(n, 0.05),
        command_t_s=t[:-1],
        surfaces_cmd_rad=surfaces,
        contact=False,
        crossed=False,
        miss_distance_m=math.nan,
        closure_speed_mps=math.nan,
        breakaway=controller_commands >= 0,
        breakaway_reason="x",
        crossing_t_s=math.nan,
        controller_commands=controller_commands,
    )


def test_saturation_counts_magnitude_and_rate_excess() -> None:
    limit = math.radians(25.0)
    step_limit = math.radians(60.0) * DT
    cmds = np.zeros((5, 3))
    cmds[1, 0] = limit * 1.01  # beyond magnitude (and a rate jump from 0)
    cmds[3, 1] = 0.5 * step_limit  # within both
    cmds[4, 2] = cmds[3, 2] + 2.0 * step_limit  # rate only
    assert saturation_rate(cmds, np.full(4, DT)) == pytest.approx(3 / 5)  # rows 1, 2 (back), 4


def test_breakaway_commands_do_not_count_as_saturation() -> None:
    cmds = np.zeros((10, 3))
    cmds[6:, 0] = math.radians(40.0)  # the mode switch's own back-off, from command 6 on
    assert compute_metrics(trace(cmds)).saturation_rate == pytest.approx(4 / 10)
    assert compute_metrics(trace(cmds, controller_commands=6)).saturation_rate == 0.0


def test_rmse_against_the_closure_profile_and_the_drogue() -> None:
    cmds = np.full((200, 3), 0.01)
    m = compute_metrics(trace(cmds), closure_mps=1.0, window_start_s=1.0)
    # X already closes at 1 m/s at t0 (so the profile needs no ramp) and moves exactly on it;
    # Y and Z sit at constant offsets on one side (never crossing: no overshoot).
    assert m.rmse_x_m == pytest.approx(0.0, abs=1e-9)
    assert m.rmse_y_m == pytest.approx(0.1) and m.rmse_z_m == pytest.approx(0.2)
    assert m.overshoot_y_m == 0.0 and m.overshoot_z_m == 0.0
    # J_u = sum of squared surfaces x dt over 199 intervals.
    assert m.energy_rad2s == pytest.approx(3 * 0.01**2 * DT * 199)


def ramped_x(tau: np.ndarray, x0: float, v0: float, v_c: float, accel: float) -> np.ndarray:
    """The ramped closure profile written out by hand (constant acceleration, then V_c)."""
    t_r = (v_c - v0) / accel
    tr = np.minimum(tau, t_r)
    return x0 + v0 * tr + 0.5 * accel * tr**2 + v_c * np.maximum(tau - t_r, 0.0)


def test_x_reference_is_the_ramped_planned_profile() -> None:
    n = 500
    tau = np.arange(n + 1) * DT
    v_c, accel, v0 = 0.8, 0.5, 0.1
    on_plan = np.column_stack([ramped_x(tau, -10.0, v0, v_c, accel), np.zeros((n + 1, 2))])
    m = compute_metrics(trace(np.zeros((n, 3)), rel=on_plan), closure_mps=v_c,
                        window_start_s=0.0, accel_mps2=accel)
    # Flying the ramp from its measured initial speed is zero X error (an un-ramped reference
    # X0 + V_c t would charge the ramp's lag (V_c - v0)^2 / (2 a) = 0.49 m here).
    assert m.rmse_x_m == pytest.approx(0.0, abs=1e-6)


def test_station_holding_x_error_is_the_planned_advance() -> None:
    n = 400
    tau = np.arange(n + 1) * DT
    v_c, accel, start = 0.8, 0.5, 2.0
    held = np.column_stack([np.full(n + 1, -10.0), np.zeros((n + 1, 2))])
    m = compute_metrics(trace(np.zeros((n, 3)), rel=held), closure_mps=v_c,
                        window_start_s=start, accel_mps2=accel)
    # From rest: ramp 1.6 s covering 0.64 m, then 0.8 m/s (all of the window is past the ramp).
    in_window = tau[tau >= start]
    expected = np.sqrt(np.mean((0.64 + 0.8 * (in_window - 1.6)) ** 2))
    assert m.rmse_x_m == pytest.approx(expected, rel=1e-6)


def test_overshoot_is_the_excursion_past_the_reference_after_the_first_crossing() -> None:
    t = np.arange(0.0, 10.0, DT)
    # Y: starts at +0.5, first grows to +1.0 (same side: no overshoot), crosses zero at 3 s,
    # swings to -0.3 at 4 s, back to +0.1 (same side as the start again) and settles.
    y = np.interp(t, [0.0, 1.0, 3.0, 4.0, 6.0, 10.0], [0.5, 1.0, 0.0, -0.3, 0.1, 0.0])
    expected_y = 0.3
    # Z: starts at -0.4 and decays without crossing: no overshoot.
    z = -0.4 * np.exp(-t)
    rel = np.column_stack([-10.0 + 0.8 * t, y, z])
    m = compute_metrics(trace(np.zeros((len(t) - 1, 3)), rel=rel))
    assert m.overshoot_y_m == pytest.approx(expected_y)
    assert m.overshoot_z_m == 0.0
    # An error starting exactly on the reference: every excursion counts.
    assert transient_overshoot(np.array([0.0, 0.2, -0.3, 0.1])) == pytest.approx(0.3)


def test_full_mission_metrics_start_at_the_handover_range() -> None:
    """A FULL run (starts 50 m out) is measured from its first sample within 10 m: the
    rendezvous' large errors and its commands do not enter the docking figures, while a run
    that starts at the handover point is measured whole."""
    n = 3001
    t = np.arange(n) * DT
    x = np.where(t < 40.0, -50.0 + t, -10.0 + (t - 40.0))  # reaches -10 m at t = 40 s
    y = np.where(t < 40.0, 5.0, 0.1)
    rel = np.column_stack([x, y, np.where(t < 40.0, -4.0, -0.2)])
    cmds = np.full((n - 1, 3), 0.01)
    cmds[: int(40.0 / DT), 1] = math.radians(40.0)  # saturating only during the rendezvous
    full = compute_metrics(trace(cmds, rel=rel), closure_mps=1.0, window_start_s=1.0)
    assert full.rmse_y_m == pytest.approx(0.1) and full.rmse_z_m == pytest.approx(0.2)
    assert full.rmse_x_m == pytest.approx(0.0, abs=1e-9)
    assert full.saturation_rate == 0.0
    assert full.duration_s == pytest.approx(20.0, abs=2 * DT)
    docking_only = trace(cmds[: 1000])
    assert docking_phase(docking_only) is docking_only
    # A hand-back (the range grows past 12 m again at t = 50 s) ends the docking phase there.
    rel_back = rel.copy()
    rel_back[t >= 50.0, 0] = -30.0
    back = compute_metrics(trace(cmds, rel=rel_back), closure_mps=1.0, window_start_s=1.0)
    assert back.duration_s == pytest.approx(10.0, abs=2 * DT)
    assert back.rmse_x_m == pytest.approx(0.0, abs=1e-9)
