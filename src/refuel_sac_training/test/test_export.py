"""Shipped-policy path: SB3 actor -> NumPy file -> same actions; input/output checks; the
controller's decision schedule and its handling of bad input."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from refuel_core.params import ParameterError
from refuel_core.records import Controller, ControllerStatus
from refuel_sac_node.geometry import OBS_DIM
from refuel_sac_node.policy import PolicyStatus, SacPolicy, SacRendezvousController
from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.export import export_sb3_actor

from refuel_sac_node.config import EnvParams


@pytest.fixture(scope="module")
def sb3_and_policy(tmp_path_factory: pytest.TempPathFactory) -> tuple[object, SacPolicy, Path]:
    import torch
    from stable_baselines3 import SAC

    torch.manual_seed(0)
    with RendezvousEnv() as env:
        model = SAC(
            "MlpPolicy",
            env,
            policy_kwargs={"net_arch": [32, 16]},
            seed=3,
            device="cpu",
            learning_starts=0,
        )
    # Perturb the (untrained) weights so the actions are not all near zero.
    with torch.no_grad():
        for p in model.policy.actor.parameters():
            p.add_(torch.randn_like(p) * 0.5)
    policy = export_sb3_actor(model, EnvParams(), {"training_seed": 3, "episodes": 0})
    path = policy.save(tmp_path_factory.mktemp("pol") / "p.npz")
    return model, policy, path


def test_round_trip_matches_the_sb3_actor(sb3_and_policy: tuple[object, SacPolicy, Path]) -> None:
    model, policy, path = sb3_and_policy
    loaded = SacPolicy.load(path)
    assert loaded.metadata["training_seed"] == 3
    assert loaded.metadata["env_version"] == policy.metadata["env_version"]
    rng = np.random.default_rng(1)
    obs = rng.uniform(-3, 3, size=(200, OBS_DIM)).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)  # type: ignore[attr-defined]
    got = np.array([loaded.act(o).action for o in obs])
    np.testing.assert_allclose(got, expected, atol=1e-5)
    assert np.abs(got).max() > 0.3  # actions are not trivially zero
    np.testing.assert_allclose(loaded.forward(obs), got, atol=1e-12)


def test_file_is_small(sb3_and_policy: tuple[object, SacPolicy, Path]) -> None:
    _, _, path = sb3_and_policy
    assert path.stat().st_size < 2_000_000
    assert path.with_suffix(".json").exists()


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_rejected(
    sb3_and_policy: tuple[object, SacPolicy, Path], bad: float
) -> None:
    _, policy, _ = sb3_and_policy
    obs = np.zeros(OBS_DIM)
    obs[4] = bad
    r = policy.act(obs)
    assert r.status is PolicyStatus.INVALID_INPUT
    assert np.all(r.action == 0.0)
    assert policy.act(np.zeros(8)).status is PolicyStatus.INVALID_INPUT


def test_non_finite_weights_fail_at_load(sb3_and_policy: tuple[object, SacPolicy, Path]) -> None:
    _, policy, _ = sb3_and_policy
    w, b = policy.mu
    bad = w.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        SacPolicy(policy.layers, (bad, b), policy.obs_scales, policy.obs_clip)


def test_malformed_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="cannot load"):
        SacPolicy.load(tmp_path / "missing.npz")


def test_controller_schedule_and_bad_input(sb3_and_policy: tuple[object, SacPolicy, Path]) -> None:
    _, policy, _ = sb3_and_policy
    params = EnvParams()
    with RendezvousEnv(params) as env:
        env.reset(seed=4)
        ctrl = SacRendezvousController(policy, params, env.tanker)
        assert isinstance(ctrl, Controller) and ctrl.name == "sac"
        receiver, drogue = env.receiver_state, env.drogue_state
        ctrl.reset(receiver, drogue)
        guidance = []
        for _ in range(2 * params.ticks_per_decision):
            out = ctrl.step(receiver, drogue)
            assert out.status is ControllerStatus.OK and out.command.is_finite()
            guidance.append(ctrl.last_guidance.as_array())
            receiver = env.plant.step(out.command)
            drogue = env._drogue.advance(receiver.t_s, receiver)  # type: ignore[union-attr]
        g = np.array(guidance)
        n = params.ticks_per_decision
        # Constant within a decision period; the first command is the policy's action at the start.
        assert np.all(g[:n] == g[0]) and np.all(g[n:] == g[n])
        np.testing.assert_allclose(
            g[0] / np.array(params.action.as_tuple()),
            policy.act(policy.observe(*_start(env, 4), 0.0)).action,
            atol=1e-12,
        )
        bad = type(receiver)(**{**receiver.__dict__, "euler_rad": np.array([np.nan, 0.0, 0.0])})
        out = ctrl.step(bad, drogue)
        assert out.status is ControllerStatus.INVALID_INPUT and out.command.is_finite()
        assert ctrl.rejected_inputs == 1


def _start(env: RendezvousEnv, seed: int) -> tuple[object, object]:
    env.reset(seed=seed)
    return env.receiver_state, env.drogue_state


def test_controller_refuses_a_target_filter_the_policy_was_not_trained_with(
    sb3_and_policy: tuple[object, SacPolicy, Path],
) -> None:
    """The policy's metadata records its training time constant; parameters that disagree are
    refused at construction, naming the field, and agreeing ones are accepted."""
    _, policy, _ = sb3_and_policy
    trained = float(policy.metadata["target_filter_time_constant_s"])
    SacRendezvousController(policy, EnvParams(target_filter_time_constant_s=trained))
    other = dataclasses.replace(EnvParams(), target_filter_time_constant_s=trained + 1.0)
    with pytest.raises(ParameterError, match="target_filter_time_constant_s"):
        SacRendezvousController(policy, other)
