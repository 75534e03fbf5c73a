"""Export a trained SB3 SAC model to the shipped NumPy policy file (+ JSON sidecar).

    python -m refuel_sac_node.export --model DIR/best_model.zip --out PATH.npz [--params-file F]

The metadata records the algorithm, training seed, episodes and timesteps at the exported
checkpoint, the validation figures and the environment version, read from the run folder's
``best_model.json`` / ``progress.json`` / ``summary.json`` when present.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from refuel_sac_node.config import EnvParams, load_sac_params
from refuel_sac_node.policy import SHIPPED_POLICY_PATH, SacPolicy, export_sb3_actor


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
    from stable_baselines3 import SAC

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
    """CLI entry point."""
    ap = argparse.ArgumentParser(
        prog="refuel_sac_node.export", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--out", type=Path, default=SHIPPED_POLICY_PATH)
    ap.add_argument("--params-file", type=Path, default=None)
    ap.add_argument("--note", default="", help="free text stored in the metadata")
    a = ap.parse_args(argv)
    params = load_sac_params(a.params_file) if a.params_file else EnvParams()
    policy = export_model(a.model, a.out, params, {"note": a.note} if a.note else None)
    print(json.dumps(policy.metadata, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
