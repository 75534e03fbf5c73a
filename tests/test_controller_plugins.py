"""Plug-in controllers: the registry's errors, a module:callable flying the real node graph
(generic controller_node over DDS, lockstep), and an entry point in a Monte Carlo campaign whose
pool workers build it from its name."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from refuel_bringup.scenario import GENERIC_CONTROLLER_NODE, controller_node
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_example_controller.law import ProportionalDockingController
from refuel_graph.testing import pick_domain_id
from refuel_mission.registry import (
    BUILTIN_NAMES,
    ControllerError,
    available_controllers,
    controller_source,
    docking_source,
    make_controller,
    resolve_factory,
)

#: The example package's entry point and the same factory as a spec.
ENTRY_POINT = "example_p"
SPEC = "refuel_example_controller.law:make"
#: A short graph run [s] and control period [s] (the default scenario's).
TIME_LIMIT_S = 2.0
CONTROL_PERIOD_S = 0.02
#: Exit status of a usage error (refuel_bringup.cli_errors.EXIT_USAGE).
EXIT_USAGE = 2


class _Named(ProportionalDockingController):
    """The example law under another name (set per factory below)."""


def _named(name: str) -> Callable[[ScenarioParams], _Named]:
    def factory(scenario: ScenarioParams) -> _Named:
        controller = _Named(scenario.tanker_track_rad, scenario.control_period_s)
        controller.name = name
        return controller

    return factory


#: Factories whose controllers have names a plug-in may not take (module:callable targets).
_named_receiver = _named("receiver")
_named_2fast = _named("2fast")


def _cli(args: list[str], cwd: Path, timeout_s: float) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
    return subprocess.run(
        [sys.executable, "-m", "refuel_bringup.cli", *args],
        cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout_s,
    )


def test_registry_lists_and_refuses_clearly() -> None:
    scenario = load_scenario("default")
    names = available_controllers()
    assert names[: len(BUILTIN_NAMES)] == BUILTIN_NAMES and ENTRY_POINT in names
    with pytest.raises(ControllerError, match="unknown controller 'nope'.*example_p"):
        make_controller("nope", scenario)
    with pytest.raises(ControllerError, match="no_such_package.mod:make.*cannot import"):
        resolve_factory("no_such_package.mod:make")
    with pytest.raises(ControllerError, match="'math:pi'.*not callable"):
        resolve_factory("math:pi")
    with pytest.raises(ControllerError, match="'builtins:str'.*returned a str, not a Controller"):
        make_controller("builtins:str", scenario)
    for bad_name, problem in (("receiver", "is reserved"), ("2fast", "is not a topic token")):
        with pytest.raises(ControllerError, match=f"name '{bad_name}' {problem}"):
            make_controller(f"{__name__}:{_named.__name__}_{bad_name}", scenario)
    with pytest.raises(ControllerError, match="rendezvous controller"):
        docking_source("sac", scenario)
    assert controller_source("pid", scenario) == "pid"
    assert controller_source(SPEC, scenario) == ENTRY_POINT


def test_plug_ins_launch_the_generic_node(tmp_path: Path) -> None:
    scenario = load_scenario("default", (f"docking_controller:={SPEC}",))
    spec = controller_node(scenario, tmp_path / "run.yaml")
    assert spec.name == GENERIC_CONTROLLER_NODE
    assert spec.module == "refuel_mission.controller_node"
    assert ("controller", SPEC) in spec.parameters
    builtin = controller_node(load_scenario("default", ("docking_controller:=pid",)), tmp_path)
    assert builtin.name == "baseline_node"


def test_mission_flies_a_module_callable_in_the_graph(tmp_path: Path) -> None:
    proc = _cli(
        ["mission", "default", "--seed", "1", "--controller", SPEC,
         "-p", f"time_limit_s:={TIME_LIMIT_S}"],
        tmp_path, timeout_s=180,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert f"/{ENTRY_POINT}/actuator_cmd" in proc.stdout
    assert "docking success:" in proc.stdout
    bags = sorted((tmp_path / "bags").glob("default_seed1_*"))
    assert len(bags) == 1
    summary = json.loads((bags[0] / "summary.json").read_text())
    assert summary["controller"] == SPEC and summary["controller_name"] == ENTRY_POINT
    assert summary["duration_s"] == pytest.approx(TIME_LIMIT_S)
    # Undecided at the time limit: the switch ends the run there.
    assert summary["breakaway_cause"] == "time_limit"


def test_mission_refuses_a_bad_controller(tmp_path: Path) -> None:
    proc = _cli(["mission", "--controller", "math:pi"], tmp_path, timeout_s=120)
    assert proc.returncode == EXIT_USAGE
    assert "math:pi" in proc.stderr and "not callable" in proc.stderr


def test_montecarlo_campaign_with_an_entry_point(tmp_path: Path) -> None:
    out = tmp_path / "mc"
    proc = _cli(
        ["montecarlo", "default", "--controllers", ENTRY_POINT, "--seeds", "2", "--workers", "2",
         "-p", f"time_limit_s:={TIME_LIMIT_S}", "--out", str(out)],
        tmp_path, timeout_s=240,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    with (out / "runs.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["controller"], r["seed"]) for r in rows] == [(ENTRY_POINT, "0"), (ENTRY_POINT, "1")]
    assert f"| {ENTRY_POINT} |" in (out / "summary.md").read_text()
    assert (out / "miss_vs_closure.png").stat().st_size > 0
    bad = _cli(["montecarlo", "--controllers", "pid,nope", "--seeds", "1"], tmp_path, 120)
    assert bad.returncode == EXIT_USAGE and "unknown controller 'nope'" in bad.stderr
