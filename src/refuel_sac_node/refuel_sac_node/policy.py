"""The shipped SAC policy: a small NumPy MLP (no SB3, no torch at inference) and the controller.

File format (written by :meth:`SacPolicy.save`; SB3 models are exported by
``refuel_sac_training.export``): ``NAME.npz`` holds the actor's layers
``w0, b0, w1, b1, ..., mu_w, mu_b`` (weights as (out, in), float64; the first layer reads the
15-wide observation of :func:`~refuel_sac_node.geometry.policy_input`: the normalised state, the
previous normalised action and the previous relative velocity) and ``obs_scales`` (9,);
``NAME.json`` beside it holds the metadata: algorithm, training seed, episodes, timesteps,
environment version, hidden activation, observation clip, action scales, validation figures.

Inference: a = tanh(mu(h)) with h the ReLU hidden layers: the deterministic (mean) action of
SB3's squashed-Gaussian SAC actor, in [-1, 1]^3, then scaled to [psi_dot, theta_dot, a].
"""

from __future__ import annotations

import enum
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.params import ParameterError
from refuel_core.records import (
    ActuatorCommand,
    AircraftState,
    ControllerStatus,
    ControlOutput,
    DrogueState,
)
from refuel_core.tanker import TankerTrack

from refuel_sac_node.config import EnvParams
from refuel_sac_node.geometry import ACTION_DIM, OBS_DIM, STATE_DIM, policy_input, relative_state
from refuel_sac_node.guidance_tracker import GuidanceCommand, GuidanceTracker
from refuel_sac_node.target_filter import DrogueTargetFilter

FloatArray = npt.NDArray[np.float64]

#: The package's shipped policy (committed): ``policy_data/sac_rendezvous.npz`` + ``.json``.
SHIPPED_POLICY_PATH = Path(__file__).resolve().parent / "policy_data" / "sac_rendezvous.npz"


class PolicyStatus(enum.Enum):
    """Outcome of one inference."""

    OK = "ok"
    INVALID_INPUT = "invalid_input"
    INVALID_OUTPUT = "invalid_output"


@dataclass(frozen=True)
class PolicyResult:
    """Action (3,) in [-1, 1] (zeros unless OK) and the status."""

    action: FloatArray
    status: PolicyStatus


@dataclass(frozen=True)
class SacPolicy:
    """Deterministic SAC actor as plain arrays: ``layers`` [(W (out, in), b (out,))] with ReLU,
    then ``mu`` (W, b) and tanh; the input is the observation (15,) of
    :func:`~refuel_sac_node.geometry.policy_input`. ``obs_scales`` (9,), ``obs_clip`` as in the
    environment."""

    layers: tuple[tuple[FloatArray, FloatArray], ...]
    mu: tuple[FloatArray, FloatArray]
    obs_scales: FloatArray
    obs_clip: float
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        width = OBS_DIM
        for k, (w, b) in enumerate((*self.layers, self.mu)):
            if w.ndim != 2 or b.shape != (w.shape[0],) or w.shape[1] != width:
                raise ValueError(
                    f"SacPolicy: layer {k} has shape {w.shape}/{b.shape}, expected (*, {width})"
                )
            if not (np.isfinite(w).all() and np.isfinite(b).all()):
                raise ValueError(f"SacPolicy: layer {k} holds non-finite weights")
            width = w.shape[0]
        if width != ACTION_DIM:
            raise ValueError(f"SacPolicy: output width {width}, expected {ACTION_DIM}")
        if self.obs_scales.shape != (STATE_DIM,) or not (
            np.isfinite(self.obs_scales).all() and (self.obs_scales > 0).all()
        ):
            raise ValueError("SacPolicy: obs_scales must be 9 positive finite numbers")
        if not (math.isfinite(self.obs_clip) and self.obs_clip > 0.0):
            raise ValueError("SacPolicy: obs_clip must be positive")

    # ------------------------------------------------------------------ inference
    def forward(self, obs: npt.ArrayLike) -> FloatArray:
        """tanh(mu(ReLU layers(obs))) for an observation (15,) or a batch (N, 15)."""
        h = np.asarray(obs, dtype=np.float64)
        for w, b in self.layers:
            h = np.maximum(h @ w.T + b, 0.0)
        w, b = self.mu
        return np.tanh(h @ w.T + b)

    def act(self, obs: npt.ArrayLike) -> PolicyResult:
        """Deterministic action for one observation (15,); non-finite input or output
        gives a status and a zero action, never NaN."""
        x = np.asarray(obs, dtype=np.float64)
        if x.shape != (OBS_DIM,) or not np.isfinite(x).all():
            return PolicyResult(np.zeros(ACTION_DIM), PolicyStatus.INVALID_INPUT)
        a = self.forward(x)
        if not np.isfinite(a).all():
            return PolicyResult(np.zeros(ACTION_DIM), PolicyStatus.INVALID_OUTPUT)
        return PolicyResult(a, PolicyStatus.OK)

    def observe(
        self,
        receiver: AircraftState,
        drogue: DrogueState,
        track_rad: float,
        previous_action: npt.ArrayLike = (0.0, 0.0, 0.0),
        previous_velocity_mps: npt.ArrayLike | None = None,
    ) -> npt.NDArray[np.float32]:
        """The observation (15,) with this policy's own scales (as it was trained);
        ``previous_action`` (3,) is the last normalised action in [-1, 1],
        ``previous_velocity_mps`` (3,) the relative velocity of the last decision (None: the
        current one)."""
        return self.observe_state(
            relative_state(receiver, drogue, track_rad), previous_action, previous_velocity_mps
        )

    def observe_state(
        self,
        state: FloatArray,
        previous_action: npt.ArrayLike,
        previous_velocity_mps: npt.ArrayLike | None,
    ) -> npt.NDArray[np.float32]:
        """The observation (15,) of a raw state (9,) (:func:`policy_input`, this policy's
        scales)."""
        return policy_input(
            state,
            previous_action,
            previous_velocity_mps,
            tuple(self.obs_scales),
            self.obs_clip,
        )

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> Path:
        """Write ``path`` (.npz) and its ``.json`` sidecar; returns the .npz path."""
        p = Path(path).with_suffix(".npz")
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, FloatArray] = {"obs_scales": self.obs_scales}
        for k, (w, b) in enumerate(self.layers):
            arrays[f"w{k}"] = w
            arrays[f"b{k}"] = b
        arrays["mu_w"], arrays["mu_b"] = self.mu
        np.savez(p, **arrays)  # type: ignore[arg-type]
        meta = dict(self.metadata)
        meta.update(
            {
                "hidden_layers": len(self.layers),
                "activation": "relu",
                "squash": "tanh",
                "obs_clip": self.obs_clip,
            }
        )
        p.with_suffix(".json").write_text(
            json.dumps(meta, indent=2, sort_keys=True), encoding="utf-8"
        )
        return p

    @classmethod
    def load(cls, path: str | Path = SHIPPED_POLICY_PATH) -> SacPolicy:
        """Read a policy written by :meth:`save`; raises ``ValueError`` for a malformed file."""
        p = Path(path).with_suffix(".npz")
        meta_path = p.with_suffix(".json")
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
            with np.load(p, allow_pickle=False) as data:
                n = int(meta["hidden_layers"])
                layers = tuple(
                    (np.asarray(data[f"w{k}"], np.float64), np.asarray(data[f"b{k}"], np.float64))
                    for k in range(n)
                )
                mu = (np.asarray(data["mu_w"], np.float64), np.asarray(data["mu_b"], np.float64))
                scales = np.asarray(data["obs_scales"], np.float64)
        except (OSError, KeyError, json.JSONDecodeError) as exc:
            raise ValueError(f"cannot load SAC policy {p}: {exc}") from exc
        if meta.get("activation") != "relu" or meta.get("squash") != "tanh":
            raise ValueError(
                f"{p}: unsupported activation {meta.get('activation')}/{meta.get('squash')}"
            )
        return cls(layers, mu, scales, float(meta["obs_clip"]), meta)


class SacRendezvousController:
    """The SAC rendezvous as a :class:`refuel_core.records.Controller` (``name = "sac"``).

    ``step`` runs at the tracker rate (``params.tracker_rate_hz``, one call per control period);
    every ``params.ticks_per_decision``-th call (the first included) it asks the policy for a
    new guidance command, which the tracker follows until the next decision. The policy
    observes the drogue through :class:`~refuel_sac_node.target_filter.DrogueTargetFilter`,
    updated at each decision with ``params.target_filter_time_constant_s``; a policy whose
    metadata records another time constant (the one it was trained with) is refused at
    construction with a ``ParameterError`` naming the field.
    Non-finite inputs or a failed inference give INVALID_INPUT/INVALID_OUTPUT with the last
    good command held (never a NaN), counted in ``rejected_inputs`` / ``rejected_outputs``.
    """

    name = "sac"

    def __init__(
        self, policy: SacPolicy, params: EnvParams | None = None, tanker: TankerTrack | None = None
    ) -> None:
        self.policy = policy
        self.params = params if params is not None else EnvParams()
        self.tanker = tanker if tanker is not None else TankerTrack()
        self.tracker = GuidanceTracker(self.params.tracker, self.params.tracker_dt_s)
        scales = policy.metadata.get("action_scales")
        self._action_scales = np.asarray(
            scales if scales is not None else self.params.action.as_tuple(), np.float64
        )
        self._tick = 0
        self._last_good = ActuatorCommand(0.0, 0.0, 0.0, 0.0)
        self.guidance = GuidanceCommand(0.0, 0.0, 0.0)
        self._previous_action = np.zeros(ACTION_DIM)
        self._previous_velocity: FloatArray | None = None
        trained_tau = policy.metadata.get("target_filter_time_constant_s")
        tau = self.params.target_filter_time_constant_s
        if trained_tau is not None and float(trained_tau) != tau:
            raise ParameterError(
                "target_filter_time_constant_s",
                f"{tau} s, but the policy was trained with {float(trained_tau)} s",
            )
        self.target = DrogueTargetFilter(tau)
        self.rejected_inputs = 0
        self.rejected_outputs = 0

    @property
    def last_guidance(self) -> GuidanceCommand:
        """The command [psi_dot, theta_dot, a] in force (for /guidance/cmd)."""
        return self.guidance

    def reset(self, receiver: AircraftState, drogue: DrogueState) -> None:
        """Bumpless start from the receiver's surfaces/throttle; the next step decides."""
        self._tick = 0
        self.guidance = GuidanceCommand(0.0, 0.0, 0.0)
        self._previous_action = np.zeros(ACTION_DIM)
        self._previous_velocity = None
        if drogue.is_finite():
            self.target.reset(drogue)
        else:
            # No stale estimate from an earlier run: the first finite record starts it.
            self.target.clear()
        if receiver.is_finite():
            self.tracker.reset(receiver, self.tanker.track_rad)
            elevator, aileron, rudder = (float(x) for x in receiver.surfaces_rad)
            self._last_good = ActuatorCommand(elevator, aileron, rudder, float(receiver.throttle))

    def step(self, receiver: AircraftState, drogue: DrogueState) -> ControlOutput:
        """One control period (see the class docstring)."""
        if not (receiver.is_finite() and drogue.is_finite()):
            self.rejected_inputs += 1
            return ControlOutput(
                self._last_good,
                ControllerStatus.INVALID_INPUT,
                detail="non-finite receiver or drogue state",
            )
        if self._tick % self.params.ticks_per_decision == 0:
            state = relative_state(receiver, self.target.update(drogue), self.tanker.track_rad)
            obs = self.policy.observe_state(state, self._previous_action, self._previous_velocity)
            result = self.policy.act(obs)
            if result.status is not PolicyStatus.OK:
                self.rejected_outputs += 1
                status = (
                    ControllerStatus.INVALID_INPUT
                    if result.status is PolicyStatus.INVALID_INPUT
                    else ControllerStatus.INVALID_OUTPUT
                )
                self._tick += 1
                return ControlOutput(
                    self._last_good, status, detail=f"policy {result.status.value}"
                )
            self._previous_action = result.action
            self._previous_velocity = state[3:6]
            a = result.action * self._action_scales
            self.guidance = GuidanceCommand(float(a[0]), float(a[1]), float(a[2]))
        self._tick += 1
        out = self.tracker.step(self.guidance, receiver)
        if not out.command.is_finite():
            self.rejected_outputs += 1
            return ControlOutput(
                self._last_good, ControllerStatus.INVALID_OUTPUT, detail="non-finite tracker output"
            )
        self._last_good = out.command
        return ControlOutput(out.command, ControllerStatus.OK, saturated=out.saturated)
