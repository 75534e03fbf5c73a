"""Training smoke test (a few hundred steps, SAC learning on the real environment), resumption,
logs and curves; seed layout of training/validation/evaluation."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from refuel_sac_training.demonstrations import (
    DemonstrationAnchor,
    behaviour_clone,
    collect_demonstrations,
    dagger,
    warm_up_critic,
)
from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.evaluate import wilson_interval
from refuel_sac_training.train import (
    EPISODE_SEED_STRIDE,
    EVALUATION_SEED_BASE,
    MAX_TRAINING_SEED,
    SELECTION_SEED_BASE,
    VALIDATION_SEED_BASE,
    Algorithm,
    TrainConfig,
    TurbulenceCurriculum,
    demonstration_seed,
    episode_seed,
    episodes_to_convergence,
    read_csv,
    train,
)


def test_seed_sets_are_disjoint() -> None:
    largest_training = episode_seed(MAX_TRAINING_SEED, EPISODE_SEED_STRIDE - 1)
    assert largest_training < VALIDATION_SEED_BASE < EVALUATION_SEED_BASE
    # Selection seeds: past every validation seed used in training, short of the held-out set.
    assert VALIDATION_SEED_BASE + 10_000 < SELECTION_SEED_BASE
    assert SELECTION_SEED_BASE + 100_000 < EVALUATION_SEED_BASE
    assert episode_seed(2, 5) == 2 * EPISODE_SEED_STRIDE + 5
    with pytest.raises(ValueError):
        episode_seed(MAX_TRAINING_SEED + 1, 0)


@pytest.mark.parametrize(("k", "n"), [(98, 100), (5, 20), (0, 10), (10, 10)])
def test_wilson_interval_solves_the_score_equation(k: int, n: int) -> None:
    # The Wilson bounds are the roots p of (k/n - p)^2 = z^2 p (1 - p) / n (Wilson 1927).
    z = 1.959963984540054
    ph = k / n
    roots = np.sort(np.roots([1 + z * z / n, -(2 * ph + z * z / n), ph * ph]).real)
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(max(roots[0], 0.0), abs=1e-9)
    assert hi == pytest.approx(min(roots[1], 1.0), abs=1e-9)


def test_convergence_episode() -> None:
    rows = [{"episode": str(k + 1), "success": "1" if k >= 120 else "0"} for k in range(300)]
    ep = episodes_to_convergence(rows, window=50)
    # The 50-episode rate first reaches 0.9 when 45 of the last 50 succeeded: episode 165.
    assert ep == 165
    assert episodes_to_convergence(rows[:100], window=50) is None


def test_sac_training_smoke_and_resume(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "run"
    # SB3 makes an SB3-<date> folder in the temp dir when it configures its own logger.
    system_tmp = tmp_path / "system_tmp"
    system_tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(system_tmp))
    base = dict(
        algorithm=Algorithm.SAC,
        seed=1,
        out_dir=out,
        net_arch=(16, 16),
        checkpoint_every=2,
        validate_every=2,
        learning_starts=20,
        validation_episodes=1,
        progress_bar=False,
    )
    summary = train(TrainConfig(episodes=2, **base))  # type: ignore[arg-type]
    assert summary["episodes"] == 2 and summary["timesteps"] > 20
    rows = read_csv(out / "episodes.csv")
    assert [int(r["episode"]) for r in rows] == [1, 2]
    assert [int(r["seed"]) for r in rows] == [episode_seed(1, k) for k in range(2)]
    for name in (
        "checkpoint.zip",
        "replay_buffer.pkl",
        "progress.json",
        "learning_curve.png",
        "final_model.zip",
        "best_model.zip",
        "validation.csv",
    ):
        assert (out / name).exists(), name
    assert json.loads((out / "progress.json").read_text())["episodes"] == 2
    resumed = train(TrainConfig(episodes=3, resume=True, **base))  # type: ignore[arg-type]
    assert resumed["episodes"] == 3
    rows = read_csv(out / "episodes.csv")
    assert [int(r["episode"]) for r in rows] == [1, 2, 3]
    assert int(rows[2]["seed"]) == episode_seed(1, 2)
    assert int(rows[2]["timesteps"]) > int(rows[1]["timesteps"])
    # SB3's training log lands in the run folder, one per (re)start, none in the temp dir.
    for log in ("sb3_log", "sb3_log_from_episode_2"):
        header = (out / log / "progress.csv").read_text().splitlines()[0].split(",")
        assert {"time/total_timesteps", "train/actor_loss", "train/ent_coef"} <= set(header), log
    assert not list(system_tmp.glob("SB3-*"))


def test_turbulence_curriculum_ramps_linearly_to_full() -> None:
    c = TurbulenceCurriculum(ramp_episodes=400, start_scale=0.25)
    assert c.scale(0) == 0.25
    assert c.scale(200) == pytest.approx(0.625)
    assert c.scale(400) == 1.0 and c.scale(10_000) == 1.0
    assert TurbulenceCurriculum().scale(0) == 1.0
    with pytest.raises(ValueError, match="start_scale"):
        TurbulenceCurriculum(100, 1.5)
    with pytest.raises(ValueError, match="ramp_episodes"):
        TurbulenceCurriculum(-1, 0.5)


@pytest.mark.parametrize("algorithm", [Algorithm.SAC, Algorithm.DDPG])
def test_demonstrations_fill_the_buffer_and_the_clone_imitates_them(
    tmp_path: Path, algorithm: Algorithm
) -> None:
    """Demonstrations land in the replay buffer transition by transition, behaviour cloning
    brings the actor's deterministic action close to the demonstrated one (it starts far), and
    the critic warm-up leaves the actor untouched."""
    import torch
    from refuel_sac_training.train import _build_model

    config = TrainConfig(algorithm, 2, 1, tmp_path, net_arch=(32, 32), learning_starts=0)
    with RendezvousEnv() as env:
        model = _build_model(config, env, 0.99)
        obs, actions, summary = collect_demonstrations(model, env, [demonstration_seed(2, 0)])
        assert summary["transitions"] == len(actions) == model.replay_buffer.size() > 10
        np.testing.assert_allclose(model.replay_buffer.actions[: len(actions), 0], actions)
        x = torch.as_tensor(obs)

        def error() -> float:
            predicted = model.predict(obs, deterministic=True)[0]
            return float(np.mean((predicted - actions) ** 2))

        before = error()
        loss = behaviour_clone(model, obs, actions, steps=600, seed=0, batch_size=256)
        after = error()
        assert after < 0.5 * before and after < 0.05 and loss == pytest.approx(loss)
        weights = [p.detach().clone() for p in model.actor.parameters()]
        critic = [p.detach().clone() for p in model.critic.parameters()]
        warm_up_critic(model, steps=5, batch_size=256)
        assert all(
            torch.equal(a, b) for a, b in zip(weights, model.actor.parameters(), strict=True)
        )
        assert any(
            not torch.equal(a, b) for a, b in zip(critic, model.critic.parameters(), strict=True)
        )
        assert x.shape[1] == env.observation_space.shape[0]  # type: ignore[index]
    assert demonstration_seed(2, 0) not in {episode_seed(2, k) for k in range(1000)}


def test_dagger_labels_the_clones_own_states_with_the_law(tmp_path: Path) -> None:
    """One DAgger round of one episode: the clone flies (its actions are in the replay buffer),
    every state it visits is labelled with the reference law's action there (checked by
    replaying the executed actions in a second environment with a second law), the aggregate
    keeps the demonstrations in front, and the re-fit moves the actor."""
    import torch
    from refuel_sac_training.reference_guidance import ReferenceGuidance
    from refuel_sac_training.train import _build_model

    config = TrainConfig(Algorithm.SAC, 3, 1, tmp_path, net_arch=(32, 32), learning_starts=0)
    with RendezvousEnv() as env, RendezvousEnv() as replay:
        model = _build_model(config, env, 0.99)
        demo_obs, demo_act, _ = collect_demonstrations(model, env, [demonstration_seed(3, 0)])
        behaviour_clone(model, demo_obs, demo_act, steps=50, seed=0, batch_size=64)
        n_demo = len(demo_act)
        weights = [p.detach().clone() for p in model.actor.parameters()]
        seed = demonstration_seed(3, 1)
        obs_all, act_all, rounds = dagger(
            model, env, [[seed]], demo_obs, demo_act, steps=20, seed=0, batch_size=64
        )
        flown = rounds[0]["transitions"]
        assert len(act_all) == len(obs_all) == n_demo + flown and flown > 0
        np.testing.assert_array_equal(obs_all[:n_demo], demo_obs)
        executed = model.replay_buffer.actions[n_demo : n_demo + flown, 0]
        law = ReferenceGuidance(replay.params.action.as_tuple(), 0.2)
        obs, _ = replay.reset(seed=seed)
        for k in range(flown):
            np.testing.assert_allclose(obs, obs_all[n_demo + k], atol=1e-6)
            np.testing.assert_allclose(
                law.action(replay.raw_state()), act_all[n_demo + k], atol=1e-6
            )
            obs, *_ = replay.step(executed[k])
        assert any(
            not torch.equal(a, b) for a, b in zip(weights, model.actor.parameters(), strict=True)
        )


def test_demonstration_anchor_freezes_then_pulls_towards_the_demonstrations(
    tmp_path: Path,
) -> None:
    """During the freeze the actor does not move under the algorithm's updates; afterwards the
    anchor's BC term (its weight here dwarfs the critic's pull) reduces the imitation error, and
    the weight decays linearly to zero."""
    import torch
    from refuel_sac_training.train import _build_model

    config = TrainConfig(Algorithm.SAC, 4, 1, tmp_path, net_arch=(32, 32), learning_starts=0)
    with RendezvousEnv() as env:
        model = _build_model(config, env, 0.99)
        obs, actions, _ = collect_demonstrations(model, env, [demonstration_seed(4, 0)])
        anchor = DemonstrationAnchor(
            model,
            obs,
            actions,
            weight=1000.0,
            freeze_steps=3,
            decay_steps=300,
            seed=0,
            batch_size=256,
        )
        assert anchor.current_weight() == 1000.0
        weights = [p.detach().clone() for p in model.actor.parameters()]
        warm_up_critic(model, steps=0, batch_size=256)  # no-op
        from stable_baselines3.common.logger import Logger

        model.set_logger(Logger(folder=None, output_formats=[]))
        model.train(gradient_steps=3, batch_size=64)
        assert anchor.updates == 3
        assert all(
            torch.equal(a, b) for a, b in zip(weights, model.actor.parameters(), strict=True)
        )

        def error() -> float:
            return float(np.mean((model.predict(obs, deterministic=True)[0] - actions) ** 2))

        before = error()
        model.train(gradient_steps=350, batch_size=64)
        ratio = error() / before
        assert ratio < 0.5, ratio  # 300 Adam steps of a decaying pull; measured 0.26
        assert anchor.updates == 353 and anchor.current_weight() == 0.0
        anchor.remove()
        anchor.remove()
        assert model.actor.optimizer.step == anchor._original_step
