"""``refuel paper``'s command line (the flights are src/refuel_evaluation/test/test_paper_report.py)
and how the mission graph launches the registry's controller variants."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from refuel_bringup.cli import build_parser, command_names, main
from refuel_bringup.cli_errors import EXIT_USAGE
from refuel_bringup.scenario import GENERIC_CONTROLLER_NODE, controller_node
from refuel_core.scenarios import load_scenario
from refuel_evaluation.paper import DEFAULT_RUNS, REPORT_SEED_BASE


def test_paper_is_a_command_with_the_papers_defaults() -> None:
    assert "paper" in command_names()
    args = build_parser("paper").parse_args(["paper"])
    assert (args.runs, args.seed_base, args.workers) == (DEFAULT_RUNS, REPORT_SEED_BASE, 2)
    assert args.ablation_runs is None and not args.json


@pytest.mark.parametrize("argv", [["--runs", "0"], ["--seed-base", "-3"], ["--workers", "0"],
                                  ["--ablation-runs", "0"]])
def test_bad_sizes_are_usage_errors_before_any_flight(argv: list[str], tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["paper", *argv, "--out", str(tmp_path / "out")]) == EXIT_USAGE
    assert not (tmp_path / "out").exists()
    assert "must be" in capsys.readouterr().err


def test_variants_fly_in_their_bases_node_with_their_parameters() -> None:
    scenario_file = Path("scenario.yaml")
    world = load_scenario("paper")
    ampc = controller_node(replace(world, docking_controller="ampc_no_observer"), scenario_file)
    assert ampc.module == "refuel_ampc_node.node"
    assert ("observer_enabled", False) in ampc.parameters
    windup = controller_node(replace(world, docking_controller="pid_no_anti_windup"),
                             scenario_file)
    assert windup.module == "refuel_baseline_node.node"
    assert ("pid.anti_windup", "off") in windup.parameters
    # The AMPC's drogue estimate is the AMPC package's: the registry builds it (controller_node).
    fair = controller_node(replace(world, docking_controller="pid_fair"), scenario_file)
    assert fair.name == GENERIC_CONTROLLER_NODE
    assert ("controller", "pid_fair") in fair.parameters
