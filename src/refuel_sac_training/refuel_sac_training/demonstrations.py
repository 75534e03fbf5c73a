"""Training from demonstrations: the reference guidance law's episodes in the replay buffer,
a behaviour-cloned actor, a critic warm-up and an anchor that keeps the actor near the
demonstrations early in online training.

Why: trained from scratch under the paper's turbulence (sigma_w = 3 m/s) the agent spends most
of a 60-minute budget learning to stay in the corridor (rendezvous-v4: 56 % of held-out episodes
at the gate after 57 minutes). The reference law (:mod:`refuel_sac_training.reference_guidance`)
reaches the gate in most episodes; its flights are demonstrations in the sense of Vecerik et
al., "Leveraging demonstrations for deep RL on robotics problems with sparse rewards" (2017)
and Nair et al., "Overcoming exploration in RL with demonstrations" (ICRA 2018): stored in the
replay buffer, cloned into the actor, and kept as a decaying behaviour-cloning term of the
actor's loss. The algorithm (SB3 SAC or DDPG) and its hyper-parameters are unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.reference_guidance import ReferenceGuidance

#: Behaviour-cloning gradient steps on the demonstrations (actor mean vs demonstrated action;
#: about 10 passes over 100 demonstration episodes at batch 256).
DEFAULT_BC_STEPS = 4_000
#: DAgger (:func:`dagger`): clone episodes per round, and cloning steps on the aggregate after
#: each round (about two passes over it at batch 256). One round already took the clone from
#: 0 to 25 of 25 gate arrivals in our trial (rounds 2-4: 25/25 each).
DEFAULT_DAGGER_EPISODES = 25
DEFAULT_DAGGER_BC_STEPS = 6_000
#: Demonstration anchor (:class:`DemonstrationAnchor`): BC weight at the first actor update
#: (comparable to the critic's action gradient, |dQ/da| of order 10-50 per unit action with
#: returns of order 100), actor updates skipped at the start (about 40 episodes), and the
#: number of updates over which the weight decays to zero (about half of a 60-minute budget).
DEFAULT_ANCHOR_WEIGHT = 50.0
DEFAULT_ANCHOR_FREEZE_STEPS = 5_000
DEFAULT_ANCHOR_DECAY_STEPS = 80_000
#: Standard deviation (pre-squash) that behaviour cloning gives SAC's actor: exploration around
#: the cloned action of about +/- 0.2 of the action range, where SB3 starts at 1.
BC_EXPLORATION_STD = 0.2
#: Critic-only gradient steps on the demonstrations before online training, so that the first
#: actor updates follow a critic that has seen the demonstrated returns rather than a random one
#: (the "critic pre-training" of Vecerik et al. 2017 / Nair et al. 2018).
DEFAULT_CRITIC_WARMUP_STEPS = 4_000


def _fly_labelled(
    model: Any,
    env: RendezvousEnv,
    seed: int,
    guide: ReferenceGuidance,
    act: Callable[[npt.NDArray[np.float32]], npt.NDArray[np.float32]] | None,
    observations: list[npt.NDArray[np.float32]],
    labels: list[npt.NDArray[np.float32]],
) -> str:
    """One episode: execute ``act(obs)`` (None: the reference law itself), label every visited
    observation with the law's action, add each executed transition to ``model.replay_buffer``
    (SB3 layout: truncations flagged so the target still bootstraps). Returns the outcome."""
    obs, _ = env.reset(seed=int(seed))
    guide.reset()
    done = False
    info: dict[str, Any] = {}
    while not done:
        # The law is called every decision, whoever flies, so that its heave memory follows.
        label = guide.action(env.raw_state()).astype(np.float32)
        action = label if act is None else np.asarray(act(obs), np.float32).reshape(3)
        next_obs, reward, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        model.replay_buffer.add(
            obs[None],
            next_obs[None],
            action[None],
            np.array([reward], np.float32),
            np.array([done]),
            [{"TimeLimit.truncated": truncated and not terminated}],
        )
        observations.append(obs)
        labels.append(label)
        obs = next_obs
    return str(info.get("outcome", ""))


def _summary(outcomes: dict[str, int], episodes: int, transitions: int) -> dict[str, Any]:
    return {
        "episodes": episodes,
        "transitions": transitions,
        "outcomes": outcomes,
        "success_rate": outcomes.get("gate", 0) / episodes if episodes else 0.0,
    }


def collect_demonstrations(
    model: Any, env: RendezvousEnv, seeds: Sequence[int]
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], dict[str, Any]]:
    """Fly one episode per reset seed in ``seeds`` with :class:`ReferenceGuidance` at full
    turbulence and add every transition to ``model.replay_buffer``. Returns the observations
    (M, 15), actions (M, 3) and a summary."""
    guide = ReferenceGuidance(env.params.action.as_tuple(), 1.0 / env.params.decision_rate_hz)
    observations: list[npt.NDArray[np.float32]] = []
    actions: list[npt.NDArray[np.float32]] = []
    outcomes: dict[str, int] = {}
    for seed in seeds:
        outcome = _fly_labelled(model, env, seed, guide, None, observations, actions)
        outcomes[outcome] = outcomes.get(outcome, 0) + 1
    return (
        np.asarray(observations),
        np.asarray(actions),
        _summary(outcomes, len(seeds), len(actions)),
    )


def dagger(
    model: Any,
    env: RendezvousEnv,
    seeds_per_round: Sequence[Sequence[int]],
    observations: npt.NDArray[np.float32],
    actions: npt.NDArray[np.float32],
    steps: int,
    seed: int,
    batch_size: int,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], list[dict[str, Any]]]:
    """DAgger (Ross, Gordon and Bagnell, "A reduction of imitation learning and structured
    prediction to no-regret online learning", AISTATS 2011) after behaviour cloning.

    Why: a clone trained on the law's own states only drifts, once its small errors add up,
    into states the law never visits (closure speeds above the law's 4 m/s cap), where it has
    no data and flies on into a gate miss: with 12,000 cloning steps the clone reached the gate
    in 0 of 30 validation episodes although the law reaches it in 99 of 100. Each round flies
    the clone (deterministic action) on its seeds, labels every visited state with the law's
    action, adds the flown transitions to the replay buffer, and re-fits the actor on all labels
    so far with ``steps`` cloning steps. The law's action is a function of the observation (its
    heave term uses the previous relative velocity, which the observation carries), so the
    labels are consistent. Returns the aggregated observations (M, 15), labels (M, 3) and one
    summary per round (the clone's outcomes on that round's episodes, before the re-fit)."""
    guide = ReferenceGuidance(env.params.action.as_tuple(), 1.0 / env.params.decision_rate_hz)
    obs_all: list[npt.NDArray[np.float32]] = list(observations)
    act_all: list[npt.NDArray[np.float32]] = list(actions)
    rounds: list[dict[str, Any]] = []

    def clone_action(obs: npt.NDArray[np.float32]) -> npt.NDArray[np.float32]:
        return np.asarray(model.predict(obs, deterministic=True)[0], np.float32)

    for k, seeds in enumerate(seeds_per_round):
        outcomes: dict[str, int] = {}
        before = len(act_all)
        for episode_seed in seeds:
            outcome = _fly_labelled(model, env, episode_seed, guide, clone_action, obs_all, act_all)
            outcomes[outcome] = outcomes.get(outcome, 0) + 1
        summary = _summary(outcomes, len(seeds), len(act_all) - before)
        summary["behaviour_cloning_loss"] = behaviour_clone(
            model, np.asarray(obs_all), np.asarray(act_all), steps, seed + 1 + k, batch_size
        )
        rounds.append(summary)
    return np.asarray(obs_all), np.asarray(act_all), rounds


def behaviour_clone(
    model: Any,
    observations: npt.NDArray[np.float32],
    actions: npt.NDArray[np.float32],
    steps: int,
    seed: int,
    batch_size: int,
) -> float:
    """Fit the actor's deterministic action to the demonstrated ``actions`` (M, 3) by ``steps``
    Adam steps of mean-squared error at ``batch_size``; returns the final loss."""
    import torch
    from stable_baselines3 import SAC

    if steps == 0 or len(actions) == 0:
        return math.nan
    stochastic = isinstance(model, SAC)
    rng = np.random.default_rng(seed)
    x = torch.as_tensor(observations, dtype=torch.float32)
    y = torch.as_tensor(actions, dtype=torch.float32)
    actor = model.actor
    loss = torch.zeros(())
    for _ in range(steps):
        idx = torch.as_tensor(rng.integers(0, len(x), batch_size))
        if stochastic:
            # SAC: the squashed Gaussian's mean to the demonstrated action, and its log std to
            # the chosen exploration spread (the mean alone would leave SB3's initial std of 1
            # in pre-squash units, near-uniform actions that would throw the clone away).
            mean, log_std, _ = actor.get_action_dist_params(x[idx])
            loss = torch.mean((torch.tanh(mean) - y[idx]) ** 2) + torch.mean(
                (log_std - math.log(BC_EXPLORATION_STD)) ** 2
            )
        else:
            loss = torch.mean((actor(x[idx]) - y[idx]) ** 2)  # DDPG: deterministic tanh actor
        actor.optimizer.zero_grad()
        loss.backward()
        actor.optimizer.step()
    if hasattr(model, "actor_target"):
        model.actor_target.load_state_dict(actor.state_dict())
    return float(loss.detach())


def warm_up_critic(model: Any, steps: int, batch_size: int) -> None:
    """``steps`` gradient steps of the algorithm's own update with the actor held fixed (its
    optimiser's step is a no-op meanwhile), so only the critic (and SAC's entropy weight) learn
    from the replay buffer."""
    from stable_baselines3.common.logger import Logger

    if steps == 0:
        return
    if getattr(model, "_logger", None) is None:
        # train() logs; before learn() the model has no logger yet. A silent one is kept by
        # learn() (verbose is 0 anyway).
        model.set_logger(Logger(folder=None, output_formats=[]))
    optimizer = model.actor.optimizer
    original_step = optimizer.step
    optimizer.step = lambda *args, **kwargs: None
    try:
        model.train(gradient_steps=steps, batch_size=batch_size)
    finally:
        optimizer.step = original_step


class DemonstrationAnchor:
    """Keeps the actor near the demonstrations early in online training: wraps the actor
    optimiser's ``step`` so that

    * for the first ``freeze_steps`` actor updates the step is skipped (the critic first learns
      the values of the cloned policy's own, noisy online flights; an actor that climbs a critic
      trained only on demonstrations follows its extrapolation errors off the demonstrated
      actions and loses the clone within a few episodes: measured, 0/40 at episode 100);
    * afterwards the behaviour-cloning loss w(n) * mean ||pi(s_d) - a_d||^2 on a batch of
      demonstrations is added to the algorithm's own actor loss before the step (the BC term
      of Nair et al., ICRA 2018), with w decaying linearly from ``weight`` to 0 over
      ``decay_steps`` updates, so that the learned policy may later depart from the demonstrator.
    """

    def __init__(
        self,
        model: Any,
        observations: npt.NDArray[np.float32],
        actions: npt.NDArray[np.float32],
        weight: float,
        freeze_steps: int,
        decay_steps: int,
        seed: int,
        batch_size: int,
    ) -> None:
        import torch
        from stable_baselines3 import SAC

        self._model = model
        self._x = torch.as_tensor(observations, dtype=torch.float32)
        self._y = torch.as_tensor(actions, dtype=torch.float32)
        self._stochastic = isinstance(model, SAC)
        self.weight = float(weight)
        self.freeze_steps = int(freeze_steps)
        self.decay_steps = max(1, int(decay_steps))
        self._rng = np.random.default_rng(seed)
        self._batch_size = int(batch_size)
        self.updates = 0
        self._optimizer = model.actor.optimizer
        self._original_step = self._optimizer.step
        self._optimizer.step = self._step

    def current_weight(self) -> float:
        """w(n) of the next actor update (0 while frozen is irrelevant: no step is taken)."""
        past = max(0, self.updates - self.freeze_steps)
        return self.weight * max(0.0, 1.0 - past / self.decay_steps)

    def _step(self, *args: Any, **kwargs: Any) -> Any:
        import torch

        self.updates += 1
        if self.updates <= self.freeze_steps:
            self._optimizer.zero_grad()
            return None
        w = self.current_weight()
        if w > 0.0 and len(self._y) > 0:
            idx = torch.as_tensor(self._rng.integers(0, len(self._y), self._batch_size))
            actor = self._model.actor
            if self._stochastic:
                mean, _, _ = actor.get_action_dist_params(self._x[idx])
                predicted = torch.tanh(mean)
            else:
                predicted = actor(self._x[idx])
            (w * torch.mean((predicted - self._y[idx]) ** 2)).backward()
        return self._original_step(*args, **kwargs)

    def remove(self) -> None:
        """Restore the optimiser's own step (idempotent)."""
        self._optimizer.step = self._original_step
