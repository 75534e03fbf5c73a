"""Benchmarks of the SAC rendezvous for ``refuel bench`` (see refuel_bringup.bench).

Metrics:

* ``sac_infer_p99_ms`` / ``sac_infer_median_ms``: one decision of the shipped policy, from the
  typed records to the action (observation + NumPy MLP + checks) [ms]; target p99 <= 1 ms;
* ``sac_controller_step_p99_ms``: one ``SacRendezvousController.step`` on a decision tick
  (inference + guidance tracker) [ms];
* ``sac_env_steps_per_s`` (full mode only): environment decisions per second with zero actions
  (JSBSim plant, the full lumped-mass hose, 10 tracker ticks per decision), no learning (issue
  19: target >= 500, goal >= 1000), episodes restarted as they end (a reset, about 0.1 s, is
  mostly the seed's Dryden synthesis and a fresh JSBSim); ``sac_env_steps_per_s_surrogate``: the
  same with the training surrogate drogue; ``sac_env_steps_per_s_reference``: the full hose on
  the interpreted tick (``RendezvousEnv(reference=True)``, the definition the compiled one is
  tested against), timed right after, so that the ratio to ``sac_env_steps_per_s`` is taken
  under the same load.

When no shipped policy exists yet, a policy of the default architecture with seeded random
weights is timed (inference cost depends only on the layer sizes).
"""

from __future__ import annotations

import time

import numpy as np
from refuel_core.records import AircraftState, DrogueState
from refuel_sac_node.geometry import OBS_DIM
from refuel_sac_node.policy import SHIPPED_POLICY_PATH, SacPolicy, SacRendezvousController

from refuel_sac_node.config import EnvParams
from refuel_sac_training.drogue_models import DrogueModelKind
from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.train import DEFAULT_NET_ARCH

#: Seed of the stand-in policy's weights.
_WEIGHTS_SEED = 7
#: Timed environment decisions (0.2 s of simulated flight each).
ENV_DECISIONS = 200


def _policy() -> SacPolicy:
    if SHIPPED_POLICY_PATH.exists():
        return SacPolicy.load(SHIPPED_POLICY_PATH)
    rng = np.random.default_rng(_WEIGHTS_SEED)
    widths = (OBS_DIM, *DEFAULT_NET_ARCH)
    layers = tuple(
        (rng.normal(0, 0.3, (widths[k + 1], widths[k])), np.zeros(widths[k + 1]))
        for k in range(len(widths) - 1)
    )
    mu = (rng.normal(0, 0.3, (3, widths[-1])), np.zeros(3))
    p = EnvParams()
    return SacPolicy(layers, mu, np.asarray(p.observation.as_tuple()), p.observation.clip)


def _states() -> tuple[AircraftState, DrogueState]:
    z3 = np.zeros(3)
    receiver = AircraftState(
        t_s=0.0,
        pos_ned_m=np.array([-90.0, 1.0, -5980.0]),
        vel_ned_mps=np.array([121.0, 0.0, 0.0]),
        vel_body_mps=np.array([121.0, 0.0, 5.0]),
        euler_rad=np.array([0.01, 0.05, 0.0]),
        rates_body_radps=z3,
        airspeed_mps=121.0,
        alpha_rad=0.05,
        beta_rad=0.0,
        surfaces_rad=np.array([0.015, 0.0, 0.0]),
        throttle=0.26,
        wind_ned_mps=z3,
        probe_tip_ned_m=np.array([-85.0, 1.4, -5980.6]),
    )
    drogue = DrogueState(
        t_s=0.0, pos_ned_m=np.array([-41.0, 0.3, -5988.3]), vel_ned_mps=np.array([120.0, 0.0, 0.0])
    )
    return receiver, drogue


def _env_steps_per_s(params: EnvParams, kind: DrogueModelKind, reference: bool = False) -> float:
    """Environment decisions per wall-clock second with zero actions, episodes restarted as
    they end (:data:`ENV_DECISIONS` after one untimed episode start)."""
    with RendezvousEnv(params, drogue_kind=kind, reference=reference) as env:
        env.reset(seed=0)
        steps, t0 = 0, time.perf_counter()
        while steps < ENV_DECISIONS:
            _, _, term, trunc, _ = env.step(np.zeros(3))
            steps += 1
            if term or trunc:
                env.reset(seed=steps)
        wall_s = time.perf_counter() - t0
    return steps / wall_s


def run_benchmarks(quick: bool) -> dict[str, float]:
    """See the module docstring."""
    policy = _policy()
    params = EnvParams()
    receiver, drogue = _states()
    n = 2000 if quick else 20000
    infer = np.empty(n)
    for k in range(n):
        t0 = time.perf_counter()
        policy.act(policy.observe(receiver, drogue, 0.0))
        infer[k] = time.perf_counter() - t0
    controller = SacRendezvousController(policy, params)
    m = 500 if quick else 5000
    step = np.empty(m)
    for k in range(m):
        controller.reset(receiver, drogue)
        t0 = time.perf_counter()
        controller.step(receiver, drogue)
        step[k] = time.perf_counter() - t0
    out = {
        "sac_infer_p99_ms": float(np.percentile(infer, 99) * 1e3),
        "sac_infer_median_ms": float(np.median(infer) * 1e3),
        "sac_controller_step_p99_ms": float(np.percentile(step, 99) * 1e3),
    }
    if not quick:
        for kind, name in ((DrogueModelKind.HOSE, "sac_env_steps_per_s"),
                           (DrogueModelKind.SURROGATE, "sac_env_steps_per_s_surrogate")):
            out[name] = _env_steps_per_s(params, kind)
        out["sac_env_steps_per_s_reference"] = _env_steps_per_s(
            params, DrogueModelKind.HOSE, reference=True
        )
    return out
