"""RendezvousEnv: Gymnasium API, spaces, start area, determinism, termination on the plant."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from refuel_sac_node.geometry import OBS_DIM
from refuel_sac_training.drogue_models import DrogueModelKind
from refuel_sac_training.env import RendezvousEnv, action_to_command

from refuel_sac_node.config import (
    CorridorParams,
    EnvParams,
    ParameterError,
    default_params_file,
    load_sac_params,
)


def test_check_env_passes() -> None:
    with RendezvousEnv() as env:
        check_env(env, skip_render_check=True)


def test_spaces_and_start_area() -> None:
    p = EnvParams()
    with RendezvousEnv(p) as env:
        assert env.observation_space.shape == (OBS_DIM,) and env.action_space.shape == (3,)
        for seed in range(3):
            obs, info = env.reset(seed=seed)
            s = env.raw_state()
            assert (
                -p.start.behind_m - p.start.jitter_x_m - 0.1
                <= s[0]
                <= -p.start.behind_m + p.start.jitter_x_m + 0.1
            )
            assert abs(s[1]) <= p.start.jitter_y_m + 0.6
            assert (
                -p.start.below_m - p.start.jitter_z_m - 0.1
                <= s[2]
                <= -p.start.below_m + p.start.jitter_z_m + 0.1
            )
            np.testing.assert_allclose(
                obs[:9],
                np.clip(s / np.array(p.observation.as_tuple()), -5, 5),
                rtol=1e-5,
                atol=1e-6,
            )
            # At the start of an episode the previous action is zero and the previous
            # relative velocity is the current one (no heave yet).
            assert np.all(obs[9:12] == 0.0)
            np.testing.assert_array_equal(obs[12:15], obs[3:6])
            assert isinstance(info["turbulence_seed"], int)


def test_same_seed_same_episode_and_different_seed_differs() -> None:
    with RendezvousEnv() as env:
        traj = []
        for seed in (11, 11, 12):
            obs, _ = env.reset(seed=seed)
            seq = [obs]
            for _ in range(5):
                obs, *_ = env.step(np.array([0.2, 0.1, 0.3]))
                seq.append(obs)
            traj.append(np.array(seq))
        np.testing.assert_array_equal(traj[0], traj[1])
        assert not np.allclose(traj[0], traj[2])


def test_one_step_is_ticks_per_decision_plant_periods() -> None:
    p = EnvParams()
    with RendezvousEnv(p) as env:
        env.reset(seed=3)
        t0 = env.receiver_state.t_s
        env.step(np.zeros(3))
        assert env.receiver_state.t_s - t0 == pytest.approx(p.ticks_per_decision * p.tracker_dt_s)
        assert p.ticks_per_decision == 10


def test_action_scaling_and_rejection() -> None:
    p = EnvParams()
    cmd = action_to_command([1.0, -0.5, 2.0], p)
    assert cmd.psi_dot_radps == pytest.approx(p.action.psi_dot_max_radps)
    assert cmd.theta_dot_radps == pytest.approx(-0.5 * p.action.theta_dot_max_radps)
    assert cmd.accel_mps2 == pytest.approx(p.action.accel_max_mps2)  # clipped to 1
    with RendezvousEnv(p) as env:
        env.reset(seed=0)
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array([np.nan, 0.0, 0.0]))


def test_leaving_a_narrow_corridor_ends_with_r_safe() -> None:
    # A corridor only 1 m wide at the start's lateral jitter forces an exit within a few steps
    # under a hard turn; the step pays R_safe and terminates.
    p = dataclasses.replace(EnvParams(), corridor=CorridorParams(half_width_m=6.0))
    with RendezvousEnv(p) as env:
        env.reset(seed=5)
        for _ in range(100):
            _, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0, 0.0]))
            if terminated or truncated:
                break
        assert terminated and info["outcome"] == "corridor_exit"
        assert info["reward_terms"]["safety"] == p.reward.r_safe
        assert reward < p.reward.r_safe + 5.0


def test_full_hose_drogue_runs() -> None:
    with RendezvousEnv(drogue_kind=DrogueModelKind.HOSE) as env:
        env.reset(seed=1)
        d0 = env.drogue_state.pos_ned_m.copy()
        obs, *_ = env.step(np.zeros(3))
        assert np.all(np.isfinite(obs))
        assert env.drogue_state.hose_points_ned_m.shape[0] > 2
        assert np.linalg.norm(env.drogue_state.pos_ned_m - d0) > 10.0  # it flies with the tanker


def test_yaml_matches_defaults_and_bad_values_are_named() -> None:
    assert load_sac_params(default_params_file()) == EnvParams()
    with pytest.raises(ParameterError, match="decision_rate_hz"):
        load_sac_params(None, ["decision_rate_hz:=7.0"])
    with pytest.raises(ParameterError, match="closure_min_mps"):
        load_sac_params(None, ["gate.closure_min_mps:=6.0"])


def test_observation_carries_the_previous_action() -> None:
    with RendezvousEnv(EnvParams()) as env:
        env.reset(seed=3)
        action = np.array([0.4, -0.7, 2.0])  # the last component is clipped to 1
        obs, *_ = env.step(action)
        np.testing.assert_allclose(obs[9:12], [0.4, -0.7, 1.0], atol=1e-7)
        obs, *_ = env.step(np.zeros(3))
        assert np.all(obs[9:12] == 0.0)


def test_turbulence_scale_option_scales_the_gusts() -> None:
    """scale 0 removes the turbulence (only the steady wake is left), scale 1 is the default, and
    values outside [0, 1] are refused."""
    with RendezvousEnv(EnvParams()) as env:
        _, info = env.reset(seed=5, options={"turbulence_scale": 0.0})
        assert info["turbulence_scale"] == 0.0
        calm = env.plant._wind  # type: ignore[attr-defined]
        pts = env.receiver_state.pos_ned_m.reshape(1, 3) + np.arange(0.0, 500.0, 25.0)[:, None] * [
            1.0,
            0.0,
            0.0,
        ]
        wake = env.wake
        assert wake is not None
        np.testing.assert_allclose(
            calm.velocity_ned_mps(pts, 0.0), wake.velocity_ned_mps(pts, 0.0), atol=1e-12
        )
        env.reset(seed=5, options={"turbulence_scale": 0.5})
        half = env.plant._wind.velocity_ned_mps(pts, 0.0) - wake.velocity_ned_mps(pts, 0.0)  # type: ignore[attr-defined]
        env.reset(seed=5)
        full = env.plant._wind.velocity_ned_mps(pts, 0.0) - wake.velocity_ned_mps(pts, 0.0)  # type: ignore[attr-defined]
        assert np.abs(full).max() > 0.5
        np.testing.assert_allclose(half, 0.5 * full, atol=1e-9)
        for bad in (-0.1, 1.5, float("nan")):
            with pytest.raises(ValueError, match="turbulence_scale"):
                env.reset(seed=5, options={"turbulence_scale": bad})


def test_observation_carries_the_previous_relative_velocity() -> None:
    """obs[12:15] is the normalised (du, dv, dw) that obs[3:6] held one decision earlier."""
    with RendezvousEnv(EnvParams()) as env:
        obs0, _ = env.reset(seed=4)
        obs1, *_ = env.step(np.zeros(3))
        obs2, *_ = env.step(np.zeros(3))
        np.testing.assert_array_equal(obs1[12:15], obs0[3:6])
        np.testing.assert_array_equal(obs2[12:15], obs1[3:6])
        assert not np.array_equal(obs2[12:15], obs2[3:6])


def test_start_holds_station_with_the_tanker() -> None:
    """The formation start: the receiver's velocity relative to the (resting) drogue is the start
    jitter only (speed +/- 1 m/s, heading +/- 0.5 deg: <= 1.05 m/s sideways), not the gust it
    starts in; the cold start drifts with the local air (sigma 3 m/s per axis)."""
    p = EnvParams()
    cold = EnvParams(start=dataclasses.replace(p.start, formation=False))
    worst_formation = np.zeros(3)
    worst_cold = np.zeros(3)
    with RendezvousEnv(p) as env, RendezvousEnv(cold) as env_cold:
        for seed in range(6):
            env.reset(seed=seed)
            env_cold.reset(seed=seed)
            worst_formation = np.maximum(worst_formation, np.abs(env.true_state()[3:6]))
            worst_cold = np.maximum(worst_cold, np.abs(env_cold.true_state()[3:6]))
    assert worst_formation[0] <= p.start.jitter_speed_mps + 0.05
    assert worst_formation[1] <= 1.05
    assert worst_formation[2] <= 0.05
    assert worst_cold.max() > 2.0


def test_policy_sees_the_low_passed_drogue_and_the_gate_the_true_one() -> None:
    """raw_state() (the observation) is relative to the filtered target, true_state() to the
    drogue itself: equal at the start, apart once the hose swings, and the target moves less
    than the drogue about the tanker."""
    with RendezvousEnv(EnvParams(), drogue_kind=DrogueModelKind.HOSE) as env:
        env.reset(seed=5)
        np.testing.assert_array_equal(env.raw_state(), env.true_state())
        drogue_z, target_z = [], []
        for _ in range(40):
            env.step(np.zeros(3))
            drogue_z.append(env.true_state()[2])
            target_z.append(env.raw_state()[2])
        gap = np.abs(np.array(drogue_z) - np.array(target_z))
        assert gap.max() > 0.05
        # Receiver motion is common to both; the difference is the drogue's swing alone.
        assert np.std(np.diff(target_z)) < np.std(np.diff(drogue_z))
