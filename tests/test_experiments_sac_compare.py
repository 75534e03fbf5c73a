"""The SAC-vs-DDPG comparison table from run folders: convergence episode, final rate and the
validation summary, on synthetic logs whose answers are known."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from refuel_sac_training.train import EPISODE_FIELDS, VALIDATION_FIELDS

from experiments.sac.compare import compare


def _write(path: Path, fields: tuple[str, ...], rows: list[dict[str, object]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fields))
        w.writeheader()
        for r in rows:
            w.writerow({f: r.get(f, 0) for f in fields})


def _episodes(successes: list[int]) -> list[dict[str, object]]:
    return [
        {"episode": k + 1, "success": s, "return": 10.0 * s, "wall_s": 0.5 * (k + 1)}
        for k, s in enumerate(successes)
    ]


def test_comparison_table_from_run_folders(tmp_path: Path) -> None:
    # Fails for 100 episodes, then succeeds: the 50-episode mean reaches 0.9 when 45 of the
    # last 50 succeed, at episode 145, and stays there.
    _write(
        tmp_path / "sac_seed0" / "episodes.csv", EPISODE_FIELDS, _episodes([0] * 100 + [1] * 100)
    )
    _write(
        tmp_path / "sac_seed0" / "validation.csv",
        VALIDATION_FIELDS,
        [
            {"episode": 0, "success_rate": 0.5},
            {"episode": 100, "success_rate": 0.25},
            {"episode": 200, "success_rate": 0.95},
        ],
    )
    # Alternating successes: never 0.9, no validation file.
    _write(tmp_path / "ddpg_seed0" / "episodes.csv", EPISODE_FIELDS, _episodes([0, 1] * 100))
    table = compare(tmp_path)
    sac, ddpg = table["sac_seed0"], table["ddpg_seed0"]
    assert sac["episodes"] == 200 and sac["episodes_to_convergence"] == 145
    assert sac["final_success_rate"] == pytest.approx(1.0)
    assert sac["validation_success_at_start"] == 0.5
    assert sac["best_validation_success"] == 0.95 and sac["best_validation_episode"] == 200
    assert ddpg["episodes_to_convergence"] is None
    assert ddpg["final_success_rate"] == pytest.approx(0.5)
    assert "best_validation_success" not in ddpg
    assert (tmp_path / "comparison.png").stat().st_size > 0
    assert json.loads((tmp_path / "comparison.json").read_text())["sac_seed0"] == sac
