"""Export a trained SB3 SAC model to a NumPy policy file (+ JSON sidecar) for inference.

    python -m refuel_sac_training.export --model DIR/best_model.zip --out PATH.npz
        [--params-file F] [--note TEXT] [--install]

The file is written to ``--out``; ``--install`` also writes it over the policy that
``refuel_sac_node`` ships (``refuel_sac_node.policy.SHIPPED_POLICY_PATH``), which is otherwise
never touched. The metadata records the algorithm, training seed, episodes and timesteps at the
exported checkpoint, the validation figures and the environment version, read from the run
folder's ``best_model.json`` / ``summary.json`` when present.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import torch
from refuel_sac_node.policy import SHIPPED_POLICY_PATH, SacPolicy
from stable_baselines3 import SAC

from refuel_sac_node.config import ENV_VERSION, EnvParams, load_sac_params

FloatArray = npt.NDArray[np.float64]


def _as_array(tensor: torch.Tensor) -> FloatArray:
    """A detached float64 NumPy copy of ``tensor``."""
    return np.asarray(tensor.detach().cpu().double().numpy().copy(), np.float64)


def export_sb3_actor(model: Any, params: EnvParams, metadata: dict[str, Any]) -> SacPolicy:
    """Copy an SB3 SAC model's actor (``latent_pi`` Linear/ReLU stack and ``mu``) into a
    :class:`~refuel_sac_node.policy.SacPolicy` with the environment's observation scales."""
    actor = model.policy.actor
    layers: list[tuple[FloatArray, FloatArray]] = []
    for module in actor.latent_pi:
        if isinstance(module, torch.nn.Linear):
            layers.append((_as_array(module.weight), _as_array(module.bias)))
        elif not isinstance(module, torch.nn.ReLU):
            raise ValueError(f"unsupported actor layer {module!r} (expected Linear/ReLU)")
    mu = (_as_array(actor.mu.weight), _as_array(actor.mu.bias))
    meta = {
        "env_version": ENV_VERSION,
        "action_scales": list(params.action.as_tuple()),
        "decision_rate_hz": params.decision_rate_hz,
        "tracker_rate_hz": params.tracker_rate_hz,
        "target_filter_time_constant_s": params.target_filter_time_constant_s,
    }
    meta.update(metadata)
    return SacPolicy(
        tuple(layers),
        mu,
        np.asarray(params.observation.as_tuple(), np.float64),
        params.observation.clip,
        meta,
    )


def run_metadata(run_dir: Path) -> dict[str, Any]:
    """What the run folder says about the model (empty fields when files are missing)."""
    meta: dict[str, Any] = {}
    for name in ("summary.json", "best_model.json"):
        path = run_dir / name
        if path.exists():
            meta[name.removesuffix(".json")] = json.loads(path.read_text(encoding="utf-8"))
    return meta


def export_model(
    model_path: Path, out: Path, params: EnvParams, extra: dict[str, Any] | None = None
) -> SacPolicy:
    """Load the SB3 SAC model at ``model_path``, export its actor to ``out`` and return it."""
    model = SAC.load(str(model_path), device="cpu")
    meta: dict[str, Any] = {"algorithm": "sac", "source_model": model_path.name}
    meta.update(run_metadata(model_path.parent))
    best = meta.get("best_model", {})
    if isinstance(best, dict):
        meta["training_seed"] = best.get("seed")
        meta["episodes"] = best.get("episode")
    meta.update(extra or {})
    policy = export_sb3_actor(model, params, meta)
    policy.save(out)
    return policy


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status."""
    ap = argparse.ArgumentParser(
        prog="python -m refuel_sac_training.export", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--model", type=Path, required=True, help="SB3 SAC model (.zip)")
    ap.add_argument("--out", type=Path, required=True, help="policy file to write (.npz)")
    ap.add_argument("--params-file", type=Path, default=None)
    ap.add_argument("--note", default="", help="free text stored in the metadata")
    ap.add_argument(
        "--install",
        action="store_true",
        help=f"also replace the shipped policy ({SHIPPED_POLICY_PATH.name} of refuel_sac_node)",
    )
    a = ap.parse_args(argv)
    if a.out.with_suffix(".npz").resolve() == SHIPPED_POLICY_PATH.resolve() and not a.install:
        ap.error("--out is the shipped policy: pass --install to replace it on purpose")
    params = load_sac_params(a.params_file) if a.params_file else EnvParams()
    policy = export_model(a.model, a.out, params, {"note": a.note} if a.note else None)
    if a.install:
        policy.save(SHIPPED_POLICY_PATH)
        print(f"installed as the shipped policy {SHIPPED_POLICY_PATH}")
    print(json.dumps(policy.metadata, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
