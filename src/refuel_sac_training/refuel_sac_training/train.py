"""Training of the rendezvous agent: Stable-Baselines3 SAC (paper §3, §5.2) or DDPG, same budget.

    python -m refuel_sac_training.train sac|ddpg --seed S --episodes N --out DIR [--resume]

Writes into DIR: ``episodes.csv`` (one row per training episode: return, length, outcome,
success, steps, wall time), ``validation.csv`` (deterministic policy on fixed validation seeds
every ``--validate-every`` episodes), ``learning_curve.png``, checkpoints ``checkpoint.zip`` +
``replay_buffer.pkl`` + ``progress.json`` every ``--checkpoint-every`` episodes (``--resume``
continues from them), ``best_model.zip`` (highest validation success, then return) and
``final_model.zip``.

Seeds: training episode k of seed S is reset with ``episode_seed(S, k) = S * 100000 + k``
(S < 1000), validation uses ``VALIDATION_SEED_BASE + j`` and the held-out evaluation
(``evaluate.py``) ``EVALUATION_SEED_BASE + j``: the three sets never overlap.

Speed levers (DESIGN §7): 5 Hz decisions over the 50 Hz tracker, 64x64 networks, one gradient
step per decision, torch on one thread (the machine has two cores shared with other work).
Hyper-parameters from the paper (Table 1): learning rate 3e-4, batch 256, for both algorithms.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import enum
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt

from refuel_sac_node.config import ENV_VERSION, EnvParams, load_sac_params
from refuel_sac_training.demonstrations import (
    DEFAULT_ANCHOR_DECAY_STEPS,
    DEFAULT_ANCHOR_FREEZE_STEPS,
    DEFAULT_ANCHOR_WEIGHT,
    DEFAULT_BC_STEPS,
    DEFAULT_CRITIC_WARMUP_STEPS,
    DEFAULT_DAGGER_BC_STEPS,
    DEFAULT_DAGGER_EPISODES,
    DemonstrationAnchor,
    behaviour_clone,
    collect_demonstrations,
    dagger,
    warm_up_critic,
)
from refuel_sac_training.drogue_models import DrogueModelKind
from refuel_sac_training.env import RendezvousEnv

#: Paper Table 1: SAC learning rate and batch size (used for DDPG too: same budget).
LEARNING_RATE = 3e-4
BATCH_SIZE = 256
#: Replay buffer [transitions]: larger than the whole budget of ~2000 episodes x ~100 steps.
BUFFER_SIZE = 300_000
#: Discount per 0.2 s decision: a 0.99 horizon of ~100 decisions is ~20 s, one approach.
GAMMA = 0.99
#: Random-action warm-up before learning [steps] (SB3 ``learning_starts``): ~20 episodes.
LEARNING_STARTS = 2_000
#: Polyak coefficient of the target networks (SB3/Haarnoja et al. 2018 default).
TAU = 0.005
#: DDPG exploration: Gaussian action noise of this standard deviation on the [-1, 1] actions
#: (Fujimoto et al. 2018 use 0.1 for TD3/DDPG).
DDPG_ACTION_NOISE_STD = 0.1
#: Default hidden layers (64x64: the speed lever of DESIGN §7; the task has 9 inputs, 3 outputs).
DEFAULT_NET_ARCH = (64, 64)
#: Seed layout (module docstring).
EPISODE_SEED_STRIDE = 100_000
MAX_TRAINING_SEED = 999
VALIDATION_SEED_BASE = 500_000_000
#: Demonstration episode k of run S is reset with DEMONSTRATION_SEED_BASE + S * stride + k.
DEMONSTRATION_SEED_BASE = 200_000_000
EVALUATION_SEED_BASE = 1_000_000_000
#: Model selection among a run's checkpoints (``evaluate --selection``): validation-range seeds
#: past the ones validated during training, so that choosing a checkpoint never sees the
#: held-out evaluation seeds.
SELECTION_SEED_BASE = VALIDATION_SEED_BASE + 1_000_000
#: Validation episodes per check.
VALIDATION_EPISODES = 20
#: Moving-average window of the learning curves [episodes].
CURVE_WINDOW = 50
#: Torch CPU threads (the brief: 1 or 2 on this 2-core machine).
TORCH_THREADS = 1


class Algorithm(enum.Enum):
    """Which SB3 algorithm trains the agent."""

    SAC = "sac"
    DDPG = "ddpg"


def episode_seed(training_seed: int, episode: int) -> int:
    """Reset seed of training episode ``episode`` (0-based) of run ``training_seed``."""
    if not 0 <= training_seed <= MAX_TRAINING_SEED:
        raise ValueError(f"training seed must be in [0, {MAX_TRAINING_SEED}], got {training_seed}")
    if not 0 <= episode < EPISODE_SEED_STRIDE:
        raise ValueError(f"episode index must be in [0, {EPISODE_SEED_STRIDE}), got {episode}")
    return training_seed * EPISODE_SEED_STRIDE + episode


@dataclass(frozen=True)
class TurbulenceCurriculum:
    """Training curriculum on the turbulence intensity: episode k flies every Dryden sigma times
    ``scale(k) = start + (1 - start) min(1, k / ramp_episodes)`` (a linear ramp to the full
    paper intensity; Bengio et al., "Curriculum learning", ICML 2009). ``ramp_episodes = 0`` is
    no curriculum. Validation and held-out evaluation always fly the full intensity."""

    ramp_episodes: int = 0
    start_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.ramp_episodes < 0:
            raise ValueError(f"turbulence ramp_episodes must be >= 0, got {self.ramp_episodes}")
        if not (math.isfinite(self.start_scale) and 0.0 <= self.start_scale <= 1.0):
            raise ValueError(f"turbulence start_scale must be in [0, 1], got {self.start_scale}")

    def scale(self, episode: int) -> float:
        """Sigma multiplier in [start_scale, 1] of training episode ``episode`` (0-based)."""
        if self.ramp_episodes == 0:
            return 1.0
        share = min(1.0, episode / self.ramp_episodes)
        return self.start_scale + (1.0 - self.start_scale) * share


class SeededEpisodes(gym.Wrapper[Any, Any, Any, Any]):
    """Resets episode k with ``episode_seed(seed, k)`` so that every episode is reproducible,
    at the turbulence intensity the curriculum gives episode k."""

    def __init__(
        self,
        env: gym.Env[Any, Any],
        training_seed: int,
        first_episode: int = 0,
        curriculum: TurbulenceCurriculum | None = None,
    ) -> None:
        super().__init__(env)
        self.training_seed = training_seed
        self.episode = first_episode
        self.curriculum = curriculum if curriculum is not None else TurbulenceCurriculum()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Ignore SB3's seed: use the episode's own."""
        s = episode_seed(self.training_seed, self.episode)
        opts = dict(options or {})
        opts["turbulence_scale"] = self.curriculum.scale(self.episode)
        self.episode += 1
        return self.env.reset(seed=s, options=opts)


@dataclass
class _Progress:
    """Mutable training progress shared with the callback."""

    episode: int
    best: tuple[float, float]


@dataclass(frozen=True)
class TrainConfig:
    """One training run."""

    algorithm: Algorithm
    seed: int
    episodes: int
    out_dir: Path
    net_arch: tuple[int, ...] = DEFAULT_NET_ARCH
    gradient_steps: int = 1
    train_freq: int = 1
    checkpoint_every: int = 100
    validate_every: int = 100
    drogue: DrogueModelKind = DrogueModelKind.SURROGATE
    params_file: Path | None = None
    resume: bool = False
    progress_bar: bool = True
    learning_starts: int = LEARNING_STARTS
    validation_episodes: int = VALIDATION_EPISODES
    curriculum: TurbulenceCurriculum = TurbulenceCurriculum()
    max_wall_s: float = math.inf
    demonstration_episodes: int = 0
    behaviour_cloning_steps: int = DEFAULT_BC_STEPS
    critic_warmup_steps: int = DEFAULT_CRITIC_WARMUP_STEPS
    dagger_rounds: int = 0
    dagger_episodes: int = DEFAULT_DAGGER_EPISODES
    dagger_bc_steps: int = DEFAULT_DAGGER_BC_STEPS
    initial_entropy_coef: float = 1.0
    anchor_weight: float = DEFAULT_ANCHOR_WEIGHT
    anchor_freeze_steps: int = DEFAULT_ANCHOR_FREEZE_STEPS
    anchor_decay_steps: int = DEFAULT_ANCHOR_DECAY_STEPS

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError("episodes must be >= 1")
        if not 0 <= self.seed <= MAX_TRAINING_SEED:
            raise ValueError(f"seed must be in [0, {MAX_TRAINING_SEED}]")
        if not self.net_arch or any(n < 1 for n in self.net_arch):
            raise ValueError("net_arch must list positive layer widths")
        if self.gradient_steps < 1 or self.train_freq < 1:
            raise ValueError("gradient_steps and train_freq must be >= 1")
        if self.checkpoint_every < 1 or self.validate_every < 1:
            raise ValueError("checkpoint_every and validate_every must be >= 1")
        if self.learning_starts < 0 or self.validation_episodes < 1:
            raise ValueError("learning_starts must be >= 0 and validation_episodes >= 1")
        if not self.max_wall_s > 0.0:
            raise ValueError(f"max_wall_s must be > 0, got {self.max_wall_s}")
        if not 0 <= self.demonstration_episodes < EPISODE_SEED_STRIDE:
            raise ValueError(
                f"demonstration_episodes must be in [0, {EPISODE_SEED_STRIDE}), "
                f"got {self.demonstration_episodes}"
            )
        if self.behaviour_cloning_steps < 0 or self.critic_warmup_steps < 0:
            raise ValueError("behaviour_cloning_steps and critic_warmup_steps must be >= 0")
        if self.dagger_rounds < 0 or self.dagger_episodes < 1 or self.dagger_bc_steps < 0:
            raise ValueError(
                "dagger_rounds and dagger_bc_steps must be >= 0 and dagger_episodes >= 1"
            )
        if self.dagger_rounds > 0 and self.demonstration_episodes == 0:
            raise ValueError("dagger_rounds needs demonstration_episodes > 0 (a clone to fly)")
        labelled = self.demonstration_episodes + self.dagger_rounds * self.dagger_episodes
        if labelled >= EPISODE_SEED_STRIDE:
            raise ValueError(
                f"demonstration_episodes + dagger_rounds * dagger_episodes must be below "
                f"{EPISODE_SEED_STRIDE}, got {labelled}"
            )
        if not (math.isfinite(self.anchor_weight) and self.anchor_weight >= 0.0):
            raise ValueError(f"anchor_weight must be >= 0, got {self.anchor_weight}")
        if self.anchor_freeze_steps < 0 or self.anchor_decay_steps < 1:
            raise ValueError("anchor_freeze_steps must be >= 0 and anchor_decay_steps >= 1")
        if not (math.isfinite(self.initial_entropy_coef) and self.initial_entropy_coef > 0.0):
            raise ValueError(f"initial_entropy_coef must be > 0, got {self.initial_entropy_coef}")


EPISODE_FIELDS = (
    "episode",
    "seed",
    "return",
    "length",
    "outcome",
    "success",
    "timesteps",
    "wall_s",
)
VALIDATION_FIELDS = ("episode", "success_rate", "mean_return", "collisions", "wall_s")


def run_policy_episode(
    env: RendezvousEnv, act: Any, seed: int
) -> tuple[float, int, str, list[npt.NDArray[np.float64]]]:
    """Fly one episode with ``act(obs) -> action``; (return, length, outcome, CG path list)."""
    obs, _ = env.reset(seed=seed)
    total, length, done = 0.0, 0, False
    info: dict[str, Any] = {}
    path = [env.receiver_state.pos_ned_m.copy()]
    while not done:
        obs, reward, terminated, truncated, info = env.step(act(obs))
        total += reward
        length += 1
        path.append(env.receiver_state.pos_ned_m.copy())
        done = terminated or truncated
    return total, length, str(info.get("outcome", "")), path


def validate(
    model: Any, env: RendezvousEnv, episodes: int = VALIDATION_EPISODES
) -> dict[str, float]:
    """Deterministic policy on the validation seeds: success rate, mean return, collisions."""
    successes, collisions, returns = 0, 0, []
    for j in range(episodes):
        ret, _, outcome, _ = run_policy_episode(
            env, lambda o: model.predict(o, deterministic=True)[0], VALIDATION_SEED_BASE + j
        )
        returns.append(ret)
        successes += outcome == "gate"
        collisions += outcome in ("vortex_core", "tanker_body", "hose")
    return {
        "success_rate": successes / episodes,
        "mean_return": float(np.mean(returns)),
        "collisions": float(collisions),
    }


def _append_csv(path: Path, fields: Sequence[str], row: dict[str, Any]) -> None:
    new = not path.exists()
    with path.open("a", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(fields))
        if new:
            writer.writeheader()
        writer.writerow(row)


def read_csv(path: Path) -> list[dict[str, str]]:
    """Rows of a CSV written here (empty when the file does not exist)."""
    if not path.exists():
        return []
    with path.open(newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def moving_average(values: Sequence[float], window: int) -> npt.NDArray[np.float64]:
    """Trailing mean over up to ``window`` values (same length as ``values``)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 0:
        return v
    c = np.cumsum(np.insert(v, 0, 0.0))
    idx = np.arange(1, v.size + 1)
    lo = np.maximum(idx - window, 0)
    return np.asarray((c[idx] - c[lo]) / (idx - lo), dtype=np.float64)


def plot_learning_curves(runs: dict[str, Path], out_png: Path, window: int = CURVE_WINDOW) -> None:
    """Return and success rate (moving averages) against episodes for each run's episodes.csv."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_r, ax_s) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for label, csv_path in runs.items():
        rows = read_csv(csv_path)
        if not rows:
            continue
        ep = [int(r["episode"]) for r in rows]
        ax_r.plot(ep, moving_average([float(r["return"]) for r in rows], window), label=label)
        ax_s.plot(ep, moving_average([float(r["success"]) for r in rows], window), label=label)
    ax_r.set_ylabel(f"episode return ({window}-episode mean)")
    ax_s.set_ylabel(f"gate success rate ({window}-episode mean)")
    ax_s.set_xlabel("episode")
    ax_s.set_ylim(-0.02, 1.02)
    for ax in (ax_r, ax_s):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def demonstration_seed(training_seed: int, episode: int) -> int:
    """Reset seed of demonstration episode ``episode`` of run ``training_seed``."""
    return DEMONSTRATION_SEED_BASE + episode_seed(training_seed, episode)


def make_env(config: TrainConfig, params: EnvParams) -> RendezvousEnv:
    """A fresh environment for ``config`` (the caller closes it)."""
    return RendezvousEnv(params, drogue_kind=config.drogue)


def _build_model(config: TrainConfig, env: gym.Env[Any, Any], gamma: float) -> Any:
    """SAC or DDPG with the paper's learning rate and batch size and discount ``gamma``."""
    from stable_baselines3 import DDPG, SAC
    from stable_baselines3.common.noise import NormalActionNoise

    policy_kwargs = {"net_arch": list(config.net_arch)}
    common: dict[str, Any] = {
        "learning_rate": LEARNING_RATE,
        "batch_size": BATCH_SIZE,
        "buffer_size": BUFFER_SIZE,
        "learning_starts": config.learning_starts,
        "gamma": gamma,
        "tau": TAU,
        "train_freq": config.train_freq,
        "gradient_steps": config.gradient_steps,
        "policy_kwargs": policy_kwargs,
        "seed": config.seed,
        "device": "cpu",
        "verbose": 0,
    }
    if config.algorithm is Algorithm.SAC:
        return SAC("MlpPolicy", env, ent_coef=f"auto_{config.initial_entropy_coef}", **common)
    noise = NormalActionNoise(np.zeros(3), DDPG_ACTION_NOISE_STD * np.ones(3))
    return DDPG("MlpPolicy", env, action_noise=noise, **common)


def _load_model(config: TrainConfig, path: Path, env: gym.Env[Any, Any]) -> Any:
    from stable_baselines3 import DDPG, SAC
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit

    cls = SAC if config.algorithm is Algorithm.SAC else DDPG
    model = cls.load(str(path), env=env, device="cpu")
    # The command line decides the update schedule of the resumed part (it may differ from the
    # checkpoint's); everything else (networks, optimisers, entropy) continues as saved.
    model.train_freq = TrainFreq(config.train_freq, TrainFrequencyUnit.STEP)  # type: ignore[assignment]
    model.gradient_steps = config.gradient_steps
    return model


def train(config: TrainConfig) -> dict[str, Any]:
    """Run (or resume) one training run; returns a summary (also in ``summary.json``)."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.monitor import Monitor
    from tqdm import tqdm

    torch.set_num_threads(TORCH_THREADS)
    out = config.out_dir
    out.mkdir(parents=True, exist_ok=True)
    params = load_sac_params(config.params_file) if config.params_file else EnvParams()
    episodes_csv = out / "episodes.csv"
    validation_csv = out / "validation.csv"
    progress_path = out / "progress.json"
    checkpoint = out / "checkpoint.zip"
    buffer_path = out / "replay_buffer.pkl"

    start_episode = 0
    wall_offset = 0.0
    best = (-1.0, -math.inf)
    if config.resume and progress_path.exists() and checkpoint.exists():
        progress = json.loads(progress_path.read_text(encoding="utf-8"))
        start_episode = int(progress["episodes"])
        wall_offset = float(progress["wall_s"])
        best = (float(progress["best_success"]), float(progress["best_return"]))
        # Drop log rows written after the checkpoint (they will be replayed).
        for path, fields in ((episodes_csv, EPISODE_FIELDS), (validation_csv, VALIDATION_FIELDS)):
            rows = [r for r in read_csv(path) if int(r["episode"]) <= start_episode]
            path.unlink(missing_ok=True)
            for r in rows:
                _append_csv(path, fields, r)
    else:
        for path in (episodes_csv, validation_csv):
            path.unlink(missing_ok=True)

    base_env = make_env(config, params)
    env = Monitor(
        SeededEpisodes(
            base_env, config.seed, first_episode=start_episode, curriculum=config.curriculum
        )
    )
    val_env = make_env(config, params)
    if start_episode > 0:
        model = _load_model(config, checkpoint, env)
        if buffer_path.exists():
            model.load_replay_buffer(str(buffer_path))
    else:
        model = _build_model(config, env, GAMMA)

    t_start = time.perf_counter()
    bar = tqdm(
        total=config.episodes,
        initial=start_episode,
        desc=f"{config.algorithm.value} seed {config.seed}",
        unit="ep",
        disable=not config.progress_bar,
    )
    state = _Progress(start_episode, best)

    def wall() -> float:
        return wall_offset + time.perf_counter() - t_start

    def record_validation(policy_model: Any, done_eps: int) -> dict[str, float]:
        """Validate, log the row, keep the best model (success minus collisions, then return)."""
        v = validate(policy_model, val_env, config.validation_episodes)
        _append_csv(
            validation_csv,
            VALIDATION_FIELDS,
            {
                "episode": done_eps,
                "success_rate": v["success_rate"],
                "mean_return": f"{v['mean_return']:.3f}",
                "collisions": int(v["collisions"]),
                "wall_s": f"{wall():.1f}",
            },
        )
        key = (v["success_rate"] - v["collisions"], v["mean_return"])
        if key > state.best:
            state.best = key
            policy_model.save(str(out / "best_model.zip"))
            (out / "best_model.json").write_text(
                json.dumps(
                    {
                        "episode": done_eps,
                        "validation": v,
                        "seed": config.seed,
                        "algorithm": config.algorithm.value,
                        "env_version": ENV_VERSION,
                    },
                    indent=2,
                ),
                encoding="utf-8",
            )
        return v

    demonstrations: dict[str, Any] = {}
    if start_episode == 0 and config.demonstration_episodes > 0:
        demo_seeds = [
            demonstration_seed(config.seed, k) for k in range(config.demonstration_episodes)
        ]
        demo_obs, demo_act, demonstrations = collect_demonstrations(model, val_env, demo_seeds)
        demonstrations["behaviour_cloning_loss"] = behaviour_clone(
            model, demo_obs, demo_act, config.behaviour_cloning_steps, config.seed, BATCH_SIZE
        )
        if config.dagger_rounds > 0:
            first = config.demonstration_episodes
            dagger_seeds = [
                [
                    demonstration_seed(config.seed, first + r * config.dagger_episodes + k)
                    for k in range(config.dagger_episodes)
                ]
                for r in range(config.dagger_rounds)
            ]
            demo_obs, demo_act, demonstrations["dagger_rounds"] = dagger(
                model,
                val_env,
                dagger_seeds,
                demo_obs,
                demo_act,
                config.dagger_bc_steps,
                config.seed,
                BATCH_SIZE,
            )
        warm_up_critic(model, config.critic_warmup_steps, BATCH_SIZE)
        if config.anchor_weight > 0.0 or config.anchor_freeze_steps > 0:
            DemonstrationAnchor(
                model,
                demo_obs,
                demo_act,
                config.anchor_weight,
                config.anchor_freeze_steps,
                config.anchor_decay_steps,
                config.seed,
                BATCH_SIZE,
            )
        demonstrations["wall_s"] = wall()
        (out / "demonstrations.json").write_text(
            json.dumps(demonstrations, indent=2), encoding="utf-8"
        )
        # The pre-trained policy is validated as episode 0: what the clone does before any
        # online update, and a candidate best model in its own right.
        record_validation(model, 0)

    class EpisodeLog(BaseCallback):  # type: ignore[misc]
        def _on_step(self) -> bool:
            for info in self.locals.get("infos", []):
                ep_info = info.get("episode")
                if ep_info is None:
                    continue
                k = state.episode
                _append_csv(
                    episodes_csv,
                    EPISODE_FIELDS,
                    {
                        "episode": k + 1,
                        "seed": episode_seed(config.seed, k),
                        "return": f"{float(ep_info['r']):.4f}",
                        "length": int(ep_info["l"]),
                        "outcome": info.get("outcome", ""),
                        "success": int(bool(info.get("is_success", False))),
                        "timesteps": self.num_timesteps,
                        "wall_s": f"{wall():.1f}",
                    },
                )
                state.episode = k + 1
                bar.update(1)
                done_eps = state.episode
                if done_eps % config.validate_every == 0 or done_eps == config.episodes:
                    v = record_validation(self.model, done_eps)
                    bar.set_postfix(val_success=f"{v['success_rate']:.2f}")
                if done_eps % config.checkpoint_every == 0 or done_eps == config.episodes:
                    self.model.save(str(checkpoint))
                    self.model.save_replay_buffer(str(buffer_path))  # type: ignore[attr-defined]
                    progress_path.write_text(
                        json.dumps(
                            {
                                "episodes": done_eps,
                                "timesteps": self.num_timesteps,
                                "wall_s": wall(),
                                "best_success": state.best[0],
                                "best_return": state.best[1],
                            }
                        ),
                        encoding="utf-8",
                    )
                    plot_learning_curves(
                        {f"{config.algorithm.value} seed {config.seed}": episodes_csv},
                        out / "learning_curve.png",
                    )
                if done_eps >= config.episodes or wall() >= config.max_wall_s:
                    if done_eps % config.checkpoint_every != 0 and done_eps != config.episodes:
                        self.model.save(str(checkpoint))
                    return False
            return True

    try:
        if state.episode < config.episodes:
            # An upper bound on steps; the callback stops at the episode budget.
            budget = (config.episodes - state.episode + 1) * params.max_decisions
            # SB3's own training log (losses, entropy coefficient) as CSV in the run folder, one
            # file per (re)start so that a resume does not overwrite the first part; without a
            # logger of our own, learn() makes an empty SB3-<date> folder in the temp dir.
            log_dir = out / ("sb3_log" if start_episode == 0
                             else f"sb3_log_from_episode_{start_episode}")
            model.set_logger(configure(str(log_dir), ["csv"]))
            model.learn(
                total_timesteps=budget,
                callback=EpisodeLog(),
                # One row of the SB3 log per episode, beside episodes.csv's.
                log_interval=1,
                reset_num_timesteps=start_episode == 0,
            )
            # The callback ends learn() inside the last episode, before SB3 writes its row.
            model.logger.record("time/total_timesteps", model.num_timesteps)
            model.logger.dump(model.num_timesteps)
        model.save(str(out / "final_model.zip"))
    finally:
        bar.close()
        env.close()
        val_env.close()
    rows = read_csv(episodes_csv)
    summary = {
        "algorithm": config.algorithm.value,
        "seed": config.seed,
        "episodes": state.episode,
        "timesteps": int(rows[-1]["timesteps"]) if rows else 0,
        "wall_s": wall(),
        "env_steps_per_s": (int(rows[-1]["timesteps"]) / wall()) if rows and wall() > 0 else 0.0,
        "net_arch": list(config.net_arch),
        "env_version": ENV_VERSION,
        "drogue": config.drogue.value,
        "turbulence_curriculum": dataclasses.asdict(config.curriculum),
        "demonstration_episodes": config.demonstration_episodes,
        "dagger_rounds": config.dagger_rounds,
        "dagger_episodes": config.dagger_episodes,
        "initial_entropy_coef": config.initial_entropy_coef,
        "demonstration_anchor": {
            "weight": config.anchor_weight,
            "freeze_steps": config.anchor_freeze_steps,
            "decay_steps": config.anchor_decay_steps,
        },
        "max_wall_s": config.max_wall_s if math.isfinite(config.max_wall_s) else None,
        "episodes_to_convergence": episodes_to_convergence(rows),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    plot_learning_curves(
        {f"{config.algorithm.value} seed {config.seed}": episodes_csv}, out / "learning_curve.png"
    )
    return summary


#: Convergence: the first episode after which the success rate over ``CURVE_WINDOW`` episodes
#: stays at or above this share until the end of the run.
CONVERGENCE_SUCCESS = 0.9


def episodes_to_convergence(
    rows: Sequence[dict[str, str]], window: int = CURVE_WINDOW
) -> int | None:
    """First episode from which the ``window``-episode success rate stays >= 0.9 (None: never)."""
    if len(rows) < window:
        return None
    rate = moving_average([float(r["success"]) for r in rows], window)
    ok = rate >= CONVERGENCE_SUCCESS
    ok[: window - 1] = False
    if not ok[-1]:
        return None
    last_bad = np.flatnonzero(~ok)
    first = int(last_bad[-1]) + 1 if last_bad.size else 0
    return int(rows[first]["episode"])


def parse_args(argv: Sequence[str] | None = None) -> TrainConfig:
    """CLI of ``python -m refuel_sac_training.train``."""
    ap = argparse.ArgumentParser(
        prog="refuel_sac_training.train", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("algorithm", choices=[a.value for a in Algorithm])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument(
        "--net",
        default=",".join(str(n) for n in DEFAULT_NET_ARCH),
        help="hidden widths, e.g. 64,64",
    )
    ap.add_argument("--gradient-steps", type=int, default=1)
    ap.add_argument("--train-freq", type=int, default=1)
    ap.add_argument("--checkpoint-every", type=int, default=100)
    ap.add_argument("--validate-every", type=int, default=100)
    ap.add_argument("--validation-episodes", type=int, default=VALIDATION_EPISODES)
    ap.add_argument("--learning-starts", type=int, default=LEARNING_STARTS)
    ap.add_argument(
        "--drogue",
        choices=[k.value for k in DrogueModelKind],
        default=DrogueModelKind.SURROGATE.value,
    )
    ap.add_argument(
        "--turbulence-ramp",
        type=int,
        default=0,
        metavar="EPISODES",
        help="curriculum: ramp the Dryden sigmas from --turbulence-start to full over EPISODES",
    )
    ap.add_argument("--turbulence-start", type=float, default=1.0, metavar="SCALE")
    ap.add_argument(
        "--max-wall-min",
        type=float,
        default=math.inf,
        help="stop after this many minutes of wall time (at an episode end)",
    )
    ap.add_argument(
        "--demonstrations",
        type=int,
        default=0,
        metavar="EPISODES",
        help="seed the replay buffer with EPISODES of the reference guidance law, behaviour-"
        "clone the actor on them and warm up the critic before online training",
    )
    ap.add_argument("--bc-steps", type=int, default=DEFAULT_BC_STEPS)
    ap.add_argument("--anchor-weight", type=float, default=DEFAULT_ANCHOR_WEIGHT)
    ap.add_argument("--anchor-freeze-steps", type=int, default=DEFAULT_ANCHOR_FREEZE_STEPS)
    ap.add_argument("--anchor-decay-steps", type=int, default=DEFAULT_ANCHOR_DECAY_STEPS)
    ap.add_argument("--critic-warmup-steps", type=int, default=DEFAULT_CRITIC_WARMUP_STEPS)
    ap.add_argument(
        "--dagger-rounds",
        type=int,
        default=0,
        help="after cloning, fly the clone ROUNDS times on --dagger-episodes new seeds, label "
        "its states with the reference law and re-fit (DAgger; needs --demonstrations)",
    )
    ap.add_argument("--dagger-episodes", type=int, default=DEFAULT_DAGGER_EPISODES)
    ap.add_argument("--dagger-bc-steps", type=int, default=DEFAULT_DAGGER_BC_STEPS)
    ap.add_argument(
        "--initial-entropy-coef",
        type=float,
        default=1.0,
        help="SAC's starting entropy weight (auto-tuned from there; SB3's default 1.0)",
    )
    ap.add_argument("--params-file", type=Path, default=None)
    ap.add_argument("--resume", action="store_true", help="continue from DIR's checkpoint")
    ap.add_argument("--no-progress", action="store_true")
    a = ap.parse_args(argv)
    return TrainConfig(
        algorithm=Algorithm(a.algorithm),
        seed=a.seed,
        episodes=a.episodes,
        out_dir=a.out,
        net_arch=tuple(int(x) for x in a.net.split(",")),
        gradient_steps=a.gradient_steps,
        train_freq=a.train_freq,
        checkpoint_every=a.checkpoint_every,
        validate_every=a.validate_every,
        drogue=DrogueModelKind(a.drogue),
        params_file=a.params_file,
        resume=a.resume,
        progress_bar=not a.no_progress,
        learning_starts=a.learning_starts,
        validation_episodes=a.validation_episodes,
        curriculum=TurbulenceCurriculum(a.turbulence_ramp, a.turbulence_start),
        max_wall_s=60.0 * a.max_wall_min,
        demonstration_episodes=a.demonstrations,
        behaviour_cloning_steps=a.bc_steps,
        critic_warmup_steps=a.critic_warmup_steps,
        dagger_rounds=a.dagger_rounds,
        dagger_episodes=a.dagger_episodes,
        dagger_bc_steps=a.dagger_bc_steps,
        initial_entropy_coef=a.initial_entropy_coef,
        anchor_weight=a.anchor_weight,
        anchor_freeze_steps=a.anchor_freeze_steps,
        anchor_decay_steps=a.anchor_decay_steps,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; prints the summary as JSON."""
    summary = train(parse_args(argv))
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
