"""Collect SAC/DDPG runs (``ALGO_seedS`` folders written by ``train.py``) into one comparison.

    python -m experiments.sac.compare DIR

Writes ``DIR/comparison.png`` (return and success-rate curves of every run) and
``DIR/comparison.json`` (per run: episodes, wall time, episodes to convergence = first episode
from which the 50-episode success rate stays >= 0.9, final 100-episode success rate, and from
``validation.csv`` when present: the deterministic policy's validation success before online
training (episode 0, runs from demonstrations), its best and the episode of the best).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from refuel_sac_training.train import episodes_to_convergence, plot_learning_curves, read_csv

#: Episodes at the end of a run over which its final success rate is taken.
FINAL_WINDOW = 100


def _validation_summary(path: Path) -> dict[str, Any]:
    """Validation success at episode 0 (None when absent), the best and its first episode."""
    if not path.exists():
        return {}
    rows = read_csv(path)
    if not rows:
        return {}
    rates = [float(r["success_rate"]) for r in rows]
    best = int(np.argmax(rates))
    start = [float(r["success_rate"]) for r in rows if int(r["episode"]) == 0]
    return {
        "validation_success_at_start": start[0] if start else None,
        "best_validation_success": rates[best],
        "best_validation_episode": int(rows[best]["episode"]),
    }


def compare(root: Path) -> dict[str, Any]:
    """Summarise every run folder under ``root`` that has an ``episodes.csv``."""
    runs = {
        p.name: p / "episodes.csv" for p in sorted(root.iterdir()) if (p / "episodes.csv").exists()
    }
    table: dict[str, Any] = {}
    for name, csv_path in runs.items():
        rows = read_csv(csv_path)
        success = [float(r["success"]) for r in rows]
        table[name] = {
            "episodes": len(rows),
            "wall_s": float(rows[-1]["wall_s"]) if rows else 0.0,
            "episodes_to_convergence": episodes_to_convergence(rows),
            "final_success_rate": float(np.mean(success[-FINAL_WINDOW:])) if success else 0.0,
        }
        table[name].update(_validation_summary(csv_path.parent / "validation.csv"))
    plot_learning_curves(runs, root / "comparison.png")
    (root / "comparison.json").write_text(json.dumps(table, indent=2), encoding="utf-8")
    return table


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        print("usage: python -m experiments.sac.compare DIR", file=sys.stderr)
        return 2
    print(json.dumps(compare(Path(args[0])), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
