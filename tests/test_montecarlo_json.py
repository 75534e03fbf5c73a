"""``refuel montecarlo --json``: every controller in one object, each flown the way the paper
compares it (sac-ampc the whole chain, the baselines the docking phase from 10 m, one world),
with both success rules and their Wilson intervals; run i of each uses seed seed_base + i."""

from __future__ import annotations

import csv
import dataclasses
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from refuel_bringup.cli import build_parser
from refuel_core.scenarios import load_scenario
from refuel_core.statistics import wilson_interval
from refuel_evaluation.campaign import FULL_CHAIN_NAME, paper_comparison

CONTROLLERS = ("sac-ampc", "fuzzy_pid", "ndi", "pid")
RUNS = 2
SEED_BASE = 7
#: Short runs: the campaign's bookkeeping is under test here, not the docking [s].
TIME_LIMIT_S = 3.0
REQUIRED_KEYS = {
    "scenario", "phase", "runs", "success_rate", "success_ci95", "success_rate_paper_rule",
    "success_ci95_paper_rule", "miss_distance_m", "closure_normal_mps", "closure_tanker_x_mps",
    "rmse_m", "rmse_full_phase_m", "max_overshoot_m", "pitch_std_deg", "energy_rad2_s",
    "saturation_rate", "time_to_dock_s",
}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    out = tmp_path_factory.mktemp("montecarlo_json") / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "refuel_bringup.cli", "montecarlo", "--controllers",
         ",".join(CONTROLLERS), "--runs", str(RUNS), "--seed-base", str(SEED_BASE), "--json",
         "--out", str(out), "--workers", "2", "-p", f"time_limit_s:={TIME_LIMIT_S}"],
        capture_output=True, text=True, timeout=240,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    assert len(lines) == 1, proc.stdout[-3000:]
    # The table and the progress bars went to stderr.
    assert "| pid |" in proc.stderr and "run/s" in proc.stderr
    return json.loads(lines[0]), out


def test_one_object_keyed_by_controller(campaign: tuple[dict[str, Any], Path]) -> None:
    document, out = campaign
    assert list(document) == list(CONTROLLERS)
    assert json.loads((out / "summary.json").read_text()) == document
    for name, entry in document.items():
        assert REQUIRED_KEYS <= set(entry), name
        assert entry["runs"] == RUNS and entry["seeds"] == [SEED_BASE, SEED_BASE + RUNS - 1]
        assert set(entry["rmse_m"]) == set(entry["rmse_full_phase_m"]) == {"x", "y", "z"}
        assert set(entry["max_overshoot_m"]) == {"y", "z"}
        for rule in ("", "_paper_rule"):
            k = entry[f"successes{rule}"]
            assert entry[f"success_rate{rule}"] == pytest.approx(k / RUNS)
            assert entry[f"success_ci95{rule}"] == pytest.approx(list(wilson_interval(k, RUNS)))
        assert entry["success_rate_paper_rule"] >= entry["success_rate"]
    # The paper's comparison: its system as the whole chain, the baselines over the docking phase.
    assert (document["sac-ampc"]["scenario"], document["sac-ampc"]["phase"]) == ("full", "full")
    for name in ("fuzzy_pid", "ndi", "pid"):
        assert (document[name]["scenario"], document[name]["phase"]) == ("default", "docking")


def test_runs_use_seed_base_plus_i(campaign: tuple[dict[str, Any], Path]) -> None:
    _, out = campaign
    with (out / "runs.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    for name in CONTROLLERS:
        mine = [r for r in rows if r["controller"] == name]
        assert [int(r["seed"]) for r in mine] == [SEED_BASE + i for i in range(RUNS)]
        for r in mine:
            assert not (r["success"] == "True" and r["success_paper_rule"] != "True")


def test_sac_ampc_and_the_baselines_fly_one_world() -> None:
    """From either scenario of the pair, ``sac-ampc`` flies ``full`` and a baseline ``default``:
    the same world, each with its own approach."""
    full, default = load_scenario("full"), load_scenario("default")
    for world in (full, default):
        assert paper_comparison(world, FULL_CHAIN_NAME) == full
        assert paper_comparison(world, "pid") == default
    crosswind = load_scenario("paper_crosswind")
    chain = paper_comparison(crosswind, FULL_CHAIN_NAME)
    assert chain.phase is full.phase and chain.wind == crosswind.wind
    assert chain.start_spread_tanker_m == full.start_spread_tanker_m
    assert dataclasses.replace(chain, name=crosswind.name) != crosswind


def test_older_option_names_are_aliases() -> None:
    parser = build_parser("montecarlo")
    old = parser.parse_args(["montecarlo", "--seeds", "5", "--first-seed", "3"])
    new = parser.parse_args(["montecarlo", "--runs", "5", "--seed-base", "3"])
    assert (old.runs, old.seed_base) == (new.runs, new.seed_base) == (5, 3)
