"""``RendezvousEnv``: the Gymnasium environment of the SAC rendezvous (paper §3, §5.2).

Dynamics: the JSBSim receiver (:class:`~refuel_sim_node.jsbsim_plant.JSBSimPlant`) in the shared
wind field (Burnham-Hallock wake + seeded Dryden turbulence, :func:`build_wind_field`), flown
by :class:`~refuel_sac_node.guidance_tracker.GuidanceTracker` at ``tracker_rate_hz`` (50 Hz);
the policy decides at ``decision_rate_hz`` (5 Hz), so one ``step`` is ten tracker/plant ticks.
The drogue is the full hose (``DrogueModelKind.HOSE``) or the training surrogate
(``DrogueModelKind.SURROGATE``, see :mod:`refuel_sac_training.drogue_models`).

Spaces:

* observation: Box(-clip, clip, (15,), float32) = [dx, dy, dz, du, dv, dw, phi, theta, psi]
  relative to the low-passed drogue (:mod:`refuel_sac_node.target_filter`, updated at each
  decision; the gate, the corridor and the envelope use the true drogue), normalised by
  :class:`~refuel_sac_node.config.ObservationScales` (see
  :mod:`refuel_sac_node.geometry` for frames), then the previous normalised action (3,) and
  the normalised (du, dv, dw) of the previous decision (3,)
  (:data:`~refuel_sac_node.geometry.OBS_DIM`: the smoothness reward and the heave);
* action: Box(-1, 1, (3,), float32), scaled by :class:`~refuel_sac_node.config.ActionScales` to
  [psi_dot_cmd rad/s, theta_dot_cmd rad/s, a_cmd m/s^2].

Episodes start in the observation area (``StartParams``: 50 m behind, 10 m below the drogue,
uniform jitter of position, speed and heading), holding station with the tanker by default
(``StartParams.formation``, the mission's start; v4 started trimmed in the local air and drifted
with the start gust, up to 9 m/s sideways) with a fresh turbulence seed drawn from the
episode's seed (and, for a training curriculum, ``reset(options={"turbulence_scale": f})``
scales every Dryden sigma by f in [0, 1]; evaluation always flies f = 1), and end with success
at the docking gate, with R_safe on a breach of the collision envelope (checked every tick), a
corridor exit or a gate miss, or by time-out
(``truncated``). ``info`` carries the outcome and the reward terms.

Speed (issue 19): each tick's guidance tracker and outcome checks run as compiled twins of
``GuidanceTracker.step`` and the ``geometry`` checks (:mod:`refuel_sac_training.env_kernels`),
and a decision's starting state is the one the last decision ended with, not recomputed.
``RendezvousEnv(reference=True)`` keeps the interpreted path; the same seeds and actions give
the same observations, rewards and outcomes on both (``test/test_env_kernels.py``).
``reset`` and ``step`` run with one BLAS thread (:func:`one_math_thread`), as the project's
campaign workers and nodes run (:mod:`refuel_core.threads`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import os
from typing import Any

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from refuel_core.frames import dcm_body_to_ned, tanker_to_ned
from refuel_core.records import AircraftState, DrogueState
from refuel_core.tanker import TankerTrack
from refuel_core.threads import SINGLE_THREAD_ENV
from refuel_core.wind.field import build_wind_field
from refuel_core.wind.wake import BurnhamHallockWake
from refuel_sac_node.geometry import (
    OBS_DIM,
    STATE_DIM,
    Outcome,
    envelope_check,
    gate_status,
    in_corridor,
    policy_input,
    relative_state,
)
from refuel_sac_node.guidance_tracker import GuidanceCommand, GuidanceTracker
from refuel_sac_node.target_filter import DrogueTargetFilter
from refuel_sim_node.aircraft_params import RECEIVER
from refuel_sim_node.jsbsim_plant import InitialCondition, JSBSimPlant, PlantParams, PlantStatus
from threadpoolctl import ThreadpoolController

from refuel_sac_node.config import EnvParams
from refuel_sac_training import env_kernels
from refuel_sac_training.drogue_models import (
    DrogueModel,
    DrogueModelKind,
    HoseDrogueModel,
    SurrogateDrogue,
    turbulence_of,
)
from refuel_sac_training.reward import RewardTerms, reward_terms

FloatArray = npt.NDArray[np.float64]

#: JSBSim steps per tracker tick: 3 x (1/150 s) per 20 ms tick, the plant's default (issue 3).
FDM_SUBSTEPS = 3
#: Turbulence seeds are drawn below this bound (the Dryden seed is any non-negative int).
_SEED_BOUND = 2**31 - 1
#: Hose points of a drogue record that carries none (the envelope then uses the drogue alone).
_NO_POINTS = np.zeros((0, 3))


def action_to_command(action: npt.ArrayLike, params: EnvParams) -> GuidanceCommand:
    """Normalised action (3,) in [-1, 1] (clipped) -> physical :class:`GuidanceCommand`."""
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), -1.0, 1.0)
    s = params.action.as_tuple()
    return GuidanceCommand(float(a[0] * s[0]), float(a[1] * s[1]), float(a[2] * s[2]))


_blas: ThreadpoolController | None = None


def one_math_thread() -> contextlib.AbstractContextManager[Any]:
    """A context in which the BLAS libraries loaded in this process use one thread, restored on
    exit; nothing where the caller's environment sets a thread count (refuel_core.threads:
    an explicit setting wins).

    Why: OpenBLAS starts a worker per core; on a 2-core machine shared with other processes a
    reset's one large product (the Dryden table, 131072 x 3 by 3 x 3) took 60-80 ms on two
    threads against 0.6 ms on one, and the workers, spinning after it, slowed the ticks that
    followed (measured at load 3.6: resets 139 -> 70 ms, tick-only decisions 287 -> 366 per
    second, medians of 8). The products are split by rows, so the numbers do not change."""
    global _blas
    if any(name in os.environ for name in SINGLE_THREAD_ENV):
        return contextlib.nullcontext()
    if _blas is None:
        _blas = ThreadpoolController()
    return _blas.limit(limits=1, user_api="blas")


def _terms_dict(terms: RewardTerms) -> dict[str, float]:
    """``dataclasses.asdict(terms)`` (same keys, order and values) without its deep copy."""
    return {
        "distance": terms.distance,
        "heading": terms.heading,
        "smoothness": terms.smoothness,
        "safety": terms.safety,
        "gate": terms.gate,
        "progress": terms.progress,
    }


class RendezvousEnv(gym.Env[npt.NDArray[np.float32], npt.NDArray[np.float32]]):
    """Gymnasium environment of the rendezvous (module docstring). Close it (or use ``with``)
    to release JSBSim."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        params: EnvParams | None = None,
        drogue_kind: DrogueModelKind = DrogueModelKind.SURROGATE,
        tanker: TankerTrack | None = None,
        reference: bool = False,
    ) -> None:
        """``reference``: tick with the interpreted tracker and checks (the definition the
        compiled ones are tested against; slower, same numbers)."""
        super().__init__()
        self.reference = bool(reference)
        self.params = params if params is not None else EnvParams()
        self.drogue_kind = DrogueModelKind(drogue_kind)
        self.tanker = tanker if tanker is not None else TankerTrack()
        p = self.params
        clip = p.observation.clip
        self.observation_space = gym.spaces.Box(-clip, clip, shape=(OBS_DIM,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self._scales = p.observation.as_tuple()
        self._dt = p.tracker_dt_s
        self.plant = JSBSimPlant(RECEIVER, self._plant_params(InitialCondition()))
        self.tracker = GuidanceTracker(p.tracker, self._dt, RECEIVER)
        self._fast_tracker = env_kernels.CompiledTracker(self.tracker)
        self._outcome_consts = np.zeros(env_kernels.N_OUTCOME_CONSTANTS)
        self._clearances = np.zeros(3)
        # raw_state() of the (receiver, target) records it was computed from.
        self._raw_cache: tuple[AircraftState, DrogueState, FloatArray] | None = None
        self._probe_body_m = np.asarray(RECEIVER.geometry.probe_tip_body_m, dtype=float)
        # The wake is the same every episode (only the turbulence seed changes): one field
        # without turbulence gives the surrogate's equilibrium hose once.
        wake_only = build_wind_field(
            dataclasses.replace(p.wind, turbulence_enabled=False), self.tanker
        )
        self._wake_template = wake_only.find_source(BurnhamHallockWake)
        self._surrogate_offsets: FloatArray | None = None
        if self.drogue_kind is DrogueModelKind.SURROGATE:
            template = SurrogateDrogue.from_hose(self._wake_template, self.tanker, None)
            self._surrogate_offsets = template._offsets.copy()
        self.wake: BurnhamHallockWake | None = self._wake_template
        self._drogue: DrogueModel | None = None
        self._receiver: AircraftState | None = None
        self._drogue_state: DrogueState | None = None
        self._target = DrogueTargetFilter(p.target_filter_time_constant_s)
        self._target_state: DrogueState | None = None
        self._prev_action = np.zeros(3)
        self._prev_velocity: FloatArray | None = None
        self._decisions = 0
        self.last_command = GuidanceCommand(0.0, 0.0, 0.0)
        self.turbulence_seed = 0
        self.turbulence_scale = 1.0
        self._closed = False

    # ------------------------------------------------------------------ helpers
    def _plant_params(self, ic: InitialCondition) -> PlantParams:
        return PlantParams(control_period_s=self._dt, fdm_substeps=FDM_SUBSTEPS, initial=ic)

    @property
    def receiver_state(self) -> AircraftState:
        """The receiver's current state (after reset)."""
        if self._receiver is None:
            raise RuntimeError("call reset() first")
        return self._receiver

    @property
    def drogue_state(self) -> DrogueState:
        """The drogue's current state (after reset)."""
        if self._drogue_state is None:
            raise RuntimeError("call reset() first")
        return self._drogue_state

    @property
    def target_state(self) -> DrogueState:
        """The low-passed drogue the policy observes (after reset)."""
        if self._target_state is None:
            raise RuntimeError("call reset() first")
        return self._target_state

    def raw_state(self) -> FloatArray:
        """The unnormalised observed state (9,): relative to the low-passed drogue target
        (geometry.relative_state; what the policy and the reference law see)."""
        receiver, target = self.receiver_state, self.target_state
        cache = self._raw_cache
        if cache is not None and cache[0] is receiver and cache[1] is target:
            return cache[2].copy()
        state = relative_state(receiver, target, self.tanker.track_rad)
        self._raw_cache = (receiver, target, state)
        return state.copy()

    def true_state(self) -> FloatArray:
        """The unnormalised state (9,) relative to the true drogue (gate and corridor)."""
        return relative_state(self.receiver_state, self.drogue_state, self.tanker.track_rad)

    def _obs(self) -> npt.NDArray[np.float32]:
        return policy_input(
            self.raw_state(),
            self._prev_action,
            self._prev_velocity,
            self._scales,
            self.params.observation.clip,
        )

    # ------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        """New episode: turbulence seed, start offsets, trimmed receiver, drogue at rest.

        ``options["turbulence_scale"]`` (default 1.0, in [0, 1]) multiplies every Dryden sigma
        (a training curriculum; raises ``ValueError`` outside [0, 1] or when not finite)."""
        with one_math_thread():
            return self._reset(seed, options)

    def _reset(
        self, seed: int | None, options: dict[str, Any] | None
    ) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        rng = self.np_random
        p = self.params
        st = p.start
        scale = float((options or {}).get("turbulence_scale", 1.0))
        if not (math.isfinite(scale) and 0.0 <= scale <= 1.0):
            raise ValueError(f"turbulence_scale must be in [0, 1], got {scale!r}")
        self.turbulence_seed = int(rng.integers(0, _SEED_BOUND))
        self.turbulence_scale = scale
        turbulence = dataclasses.replace(p.wind.turbulence, seed=self.turbulence_seed)
        if scale != 1.0:
            sigmas = turbulence.sigmas_mps(self.tanker.altitude_m)
            turbulence = dataclasses.replace(
                turbulence,
                sigma_u_mps=scale * sigmas[0],
                sigma_v_mps=scale * sigmas[1],
                sigma_w_mps=scale * sigmas[2],
            )
        wind_params = dataclasses.replace(p.wind, turbulence=turbulence)
        field = build_wind_field(wind_params, self.tanker)
        self.wake = field.find_source(BurnhamHallockWake)
        self._outcome_consts = env_kernels.outcome_constants(
            self.tanker, self.wake, p.envelope, p.gate, p.corridor
        )
        t0 = 0.0
        if self.drogue_kind is DrogueModelKind.HOSE:
            self._drogue = HoseDrogueModel(field, self.tanker)
        else:
            assert self._surrogate_offsets is not None
            self._drogue = SurrogateDrogue(
                self._surrogate_offsets,
                self.tanker,
                turbulence_of(field),
                compiled=not self.reference,
            )
        drogue = self._drogue.reset(t0)
        offset = np.array(
            [
                -st.behind_m + rng.uniform(-st.jitter_x_m, st.jitter_x_m),
                rng.uniform(-st.jitter_y_m, st.jitter_y_m),
                -st.below_m + rng.uniform(-st.jitter_z_m, st.jitter_z_m),
            ]
        )
        heading = self.tanker.track_rad + rng.uniform(-st.jitter_heading_rad, st.jitter_heading_rad)
        airspeed = self.tanker.airspeed_mps + rng.uniform(-st.jitter_speed_mps, st.jitter_speed_mps)
        probe = drogue.pos_ned_m + tanker_to_ned(offset, self.tanker.track_rad)
        heading = float(math.remainder(heading, 2.0 * math.pi))
        # A fresh JSBSim per episode (about 10 ms): JSBSim keeps integrator history and actuator
        # states across run_ic, so reusing one instance would make an episode depend on the one
        # before it; a fresh one makes every episode a function of its seed alone. It is trimmed
        # at the probe's height first, which gives the pitch that places the CG behind the probe.
        self.plant.close()
        ic_probe = InitialCondition(
            pos_ned_m=(float(probe[0]), float(probe[1]), float(probe[2])),
            airspeed_mps=float(airspeed),
            heading_rad=heading,
            formation=st.formation,
        )
        self.plant = JSBSimPlant(RECEIVER, self._plant_params(ic_probe), field)
        theta = self.plant.trim.theta_rad
        cg = probe - dcm_body_to_ned(0.0, theta, heading) @ self._probe_body_m
        ic = InitialCondition(
            pos_ned_m=(float(cg[0]), float(cg[1]), float(cg[2])),
            airspeed_mps=float(airspeed),
            heading_rad=heading,
            formation=st.formation,
        )
        self._receiver = self.plant.reset(ic, t0)
        self._drogue_state = drogue
        self._target_state = self._target.reset(drogue)
        self.tracker.reset(self._receiver, self.tanker.track_rad)
        self._fast_tracker.reset(self._receiver, self.tanker.track_rad)
        self._prev_action = np.zeros(3)
        self._prev_velocity = None
        self._decisions = 0
        self.last_command = GuidanceCommand(0.0, 0.0, 0.0)
        return self._obs(), {
            "turbulence_seed": self.turbulence_seed,
            "turbulence_scale": self.turbulence_scale,
        }

    def _tick_outcome(self) -> Outcome:
        if self.reference:
            return self._tick_outcome_reference()
        receiver, drogue = self.receiver_state, self.drogue_state
        if self.plant.status is PlantStatus.DIVERGED:
            return Outcome.NUMERICAL
        psi = float(receiver.euler_rad[2])
        # |wrap(psi - track)| as geometry.relative_state wraps it (read only if all is finite).
        heading = 0.0
        if math.isfinite(psi):
            heading = abs(math.remainder(psi - self.tanker.track_rad, 2.0 * math.pi))
        hose = drogue.hose_points_ned_m
        if hose.ndim != 2:
            hose = _NO_POINTS
        code = env_kernels.tick_outcome(
            receiver.t_s, receiver.airspeed_mps, receiver.alpha_rad, receiver.beta_rad,
            receiver.throttle, receiver.pos_ned_m, receiver.vel_ned_mps, receiver.vel_body_mps,
            receiver.euler_rad, receiver.rates_body_radps, receiver.surfaces_rad,
            receiver.wind_ned_mps, receiver.probe_tip_ned_m, drogue.t_s, drogue.tension_n,
            drogue.pos_ned_m, drogue.vel_ned_mps, hose, heading, self._outcome_consts,
            self._clearances,
        )
        return env_kernels.OUTCOME_CODES[code]

    def _tick_outcome_reference(self) -> Outcome:
        receiver, drogue = self.receiver_state, self.drogue_state
        if (
            self.plant.status is PlantStatus.DIVERGED
            or not receiver.is_finite()
            or not drogue.is_finite()
        ):
            return Outcome.NUMERICAL
        env = envelope_check(
            receiver.pos_ned_m, receiver.t_s, drogue, self.tanker, self.wake, self.params.envelope
        )
        if env.outcome is not Outcome.RUNNING:
            return env.outcome
        state = self.true_state()
        gate = gate_status(state, self.params.gate)
        if gate is not Outcome.RUNNING:
            return gate
        if not in_corridor(state, self.params.corridor):
            return Outcome.CORRIDOR_EXIT
        return Outcome.RUNNING

    def step(
        self, action: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """One decision: ``ticks_per_decision`` tracker/plant/drogue ticks under the action."""
        with one_math_thread():
            return self._step(action)

    def _step(
        self, action: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if self._drogue is None or self._receiver is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64).reshape(3)
        if not np.isfinite(a).all():
            raise ValueError(f"RendezvousEnv.step: action must be finite, got {a.tolist()}")
        a = np.clip(a, -1.0, 1.0)
        cmd = action_to_command(a, self.params)
        self.last_command = cmd
        outcome = Outcome.RUNNING
        saturated_ticks = 0
        previous_state = self.raw_state()
        previous_rel_pos = previous_state[:3]
        if self.reference:
            for _ in range(self.params.ticks_per_decision):
                out = self.tracker.step(cmd, self._receiver)
                saturated_ticks += int(out.saturated)
                self._receiver = self.plant.step(out.command)
                self._drogue_state = self._drogue.advance(self._receiver.t_s, self._receiver)
                outcome = self._tick_outcome()
                if outcome is not Outcome.RUNNING:
                    break
        else:
            tracker, plant, drogue_model = self._fast_tracker, self.plant, self._drogue
            psi_dot, theta_dot, accel = cmd.psi_dot_radps, cmd.theta_dot_radps, cmd.accel_mps2
            receiver = self._receiver
            running = Outcome.RUNNING
            for _ in range(self.params.ticks_per_decision):
                command, saturated = tracker.step(psi_dot, theta_dot, accel, receiver)
                saturated_ticks += saturated
                receiver = plant.step(command)
                self._receiver = receiver
                self._drogue_state = drogue_model.advance(receiver.t_s, receiver)
                outcome = self._tick_outcome()
                if outcome is not running:
                    break
        self._decisions += 1
        if outcome is not Outcome.NUMERICAL:
            self._target_state = self._target.update(self.drogue_state)
        truncated = outcome is Outcome.RUNNING and self._decisions >= self.params.max_decisions
        if outcome is Outcome.NUMERICAL:
            state = np.zeros(STATE_DIM)
            state[:3] = previous_rel_pos
            obs = np.zeros(OBS_DIM, dtype=np.float32)
        else:
            state = self.raw_state()
            obs = policy_input(
                state, a, previous_state[3:6], self._scales, self.params.observation.clip
            )
        terms: RewardTerms = reward_terms(
            state[:3],
            previous_rel_pos,
            float(state[8]),
            a,
            self._prev_action,
            outcome,
            self.params.reward,
        )
        self._prev_action = a
        self._prev_velocity = previous_state[3:6]
        terminated = outcome is not Outcome.RUNNING
        final = Outcome.TIMEOUT if truncated else outcome
        info: dict[str, Any] = {
            "outcome": final.value,
            "is_success": final is Outcome.GATE,
            "distance_m": float(np.linalg.norm(state[:3])),
            "t_s": float(self._receiver.t_s),
            "saturated_ticks": saturated_ticks,
            "reward_terms": (
                dataclasses.asdict(terms) if self.reference else _terms_dict(terms)
            ),
        }
        return obs, float(terms.total), terminated, truncated, info

    def close(self) -> None:
        """Release JSBSim (idempotent)."""
        if not self._closed:
            self._closed = True
            self.plant.close()
