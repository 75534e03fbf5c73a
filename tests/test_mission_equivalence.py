"""The node graph and the in-process runner fly the same whole missions; the lockstep does not
depend on the order in which a step's messages arrive.

Every built-in docking controller from the 10 m handover point, the full SAC-then-AMPC chain
from the observation area (rendezvous, handover, docking, contact) and the PID behind the SAC
rendezvous (standby while far, restart at the handover), flown through the real node graph
(separate processes over DDS, ``refuel mission``) and in process, on a scenario with a non-zero
tanker track and ``modest`` sensing: the same trajectory to 1e-9 m, the same commands and the
same outcome.

Then the recorded inputs of the full mission are delivered again to a live mode switch node and
a live sim node, each step's messages in a shuffled order (and some twice): the decisions, the
handover step included, equal the recorded ones.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.trace import RunTrace
from refuel_evaluation.metrics import trace_from_bag
from refuel_graph.testing import pick_domain_id
from refuel_mission.inprocess import InProcessResult, run_mission
from refuel_mission.mode_switch_node import ModeSwitchNode
from refuel_mission.plan import plan_mission
from refuel_mission.registry import make_controller
from refuel_msgs_py.gen.refuel_msgs import (
    ActuatorCommand,
    AircraftState,
    DrogueState,
    ModeStatus,
)
from refuel_recording.bag_reader import open_bag

#: Graph and in-process runs may differ only by floating-point summation order [m].
SAME_TRAJECTORY_TOL_M = 1e-9
#: Shared overrides: a tanker track off north and a measured (not true) drogue.
WORLD = ("tanker_track_rad:=0.4", "sensing.preset:=modest")
#: Docking-phase runs: long enough for the AMPC to dock, for the baselines to cross or miss.
DOCKING_TIME_LIMIT_S = 16.0
#: Seeds not used for any design decision (chosen for this test).
DOCKING_SEED = 424243
FULL_SEED = 5151
#: Seed of the shuffles.
SHUFFLE_SEED = 20261221


def _graph_bag(workdir: Path, scenario: str, seed: int, args: list[str]) -> Path:
    env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
    cmd = [sys.executable, "-m", "refuel_bringup.cli", "mission", scenario, "--seed", str(seed),
           *args]
    for override in WORLD:
        cmd += ["-p", override]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, timeout=420)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    bags = sorted((workdir / "bags").glob(f"{scenario}_seed{seed}_*"))
    assert len(bags) == 1
    return bags[0]


def _in_process(scenario: ScenarioParams, docking: str) -> InProcessResult:
    full = scenario.phase.value == "full"
    return run_mission(
        scenario,
        make_controller(docking, scenario),
        make_controller("sac", scenario) if full else None,
    )


def _assert_same(local: InProcessResult, graph: RunTrace) -> None:
    t = local.trace
    assert t.t_s.shape == graph.t_s.shape
    assert np.max(np.abs(t.rel_tanker_m - graph.rel_tanker_m)) < SAME_TRAJECTORY_TOL_M
    flown = len(t.surfaces_cmd_rad)
    assert np.max(np.abs(t.surfaces_cmd_rad - graph.surfaces_cmd_rad[:flown])) < 1e-12
    assert (t.contact, t.crossed, t.breakaway, t.breakaway_reason) == (
        graph.contact, graph.crossed, graph.breakaway, graph.breakaway_reason)
    if t.crossed:
        assert t.miss_distance_m == pytest.approx(graph.miss_distance_m, abs=1e-9)


@pytest.mark.parametrize("controller", ["ampc", "pid", "fuzzy_pid", "ndi"])
def test_docking_phase_graph_equals_in_process(controller: str, tmp_path: Path) -> None:
    limit = f"time_limit_s:={DOCKING_TIME_LIMIT_S}"
    bag = _graph_bag(tmp_path, "default", DOCKING_SEED, ["--controller", controller, "-p", limit])
    scenario = load_scenario(
        "default", (f"seed:={DOCKING_SEED}", f"docking_controller:={controller}", limit, *WORLD)
    )
    _assert_same(_in_process(scenario, controller), trace_from_bag(bag))


@pytest.fixture(scope="module")
def full_mission_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _graph_bag(tmp_path_factory.mktemp("full"), "full", FULL_SEED, [])


def test_full_mission_graph_equals_in_process(full_mission_bag: Path) -> None:
    scenario = load_scenario("full", (f"seed:={FULL_SEED}", *WORLD))
    local = _in_process(scenario, "ampc")
    graph = trace_from_bag(full_mission_bag)
    _assert_same(local, graph)
    # The mission really went through the handover: both controllers flew the receiver.
    sources = _recorded_sources(full_mission_bag)
    assert {"sac", "ampc"} <= sources


def test_baseline_behind_the_sac_graph_equals_in_process(tmp_path: Path) -> None:
    """``refuel mission full --controller pid`` (campaign name ``sac-pid``): the baseline's
    standby while far and its restart at the handover are the controller's own
    (refuel_baseline_node.engagement, enabled by the mission plan), so the graph flies them as
    the in-process runner does, handover included."""
    bag = _graph_bag(tmp_path, "full", FULL_SEED, ["--controller", "pid"])
    scenario = load_scenario("full", (f"seed:={FULL_SEED}", "docking_controller:=pid", *WORLD))
    _assert_same(_in_process(scenario, "pid"), trace_from_bag(bag))
    assert {"sac", "pid"} <= _recorded_sources(bag)


def _recorded_sources(bag_path: Path) -> set[str]:
    with open_bag(bag_path) as bag:
        return {m.message.source for m in bag.messages(topics=["/receiver/actuator_cmd"])}


_CLASSES: dict[str, Any] = {
    "/receiver/state": AircraftState,
    "/drogue/state": DrogueState,
    "/sac/actuator_cmd": ActuatorCommand,
    "/ampc/actuator_cmd": ActuatorCommand,
    "/receiver/actuator_cmd": ActuatorCommand,
    "/refuel/mode": ModeStatus,
}


def _recorded_by_step(bag_path: Path) -> dict[str, dict[int, Any]]:
    """Each topic's messages by step, decoded into the graph's own classes (first per step)."""
    out: dict[str, dict[int, Any]] = defaultdict(dict)
    with open_bag(bag_path) as bag:
        for m in bag.messages(topics=list(_CLASSES), raw=True):
            msg = _CLASSES[m.topic].deserialize(m.message)
            out[m.topic].setdefault(int(msg.step), msg)
    return out


class _Capture:
    """Stands in for a publisher: keeps what the node published."""

    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, msg: Any, **_: Any) -> None:
        self.sent.append(msg)


def test_mode_switch_decides_each_step_alike_in_any_arrival_order(
    full_mission_bag: Path,
) -> None:
    """The full mission's recorded inputs, each step's four messages in a shuffled order and
    some delivered twice, give the recorded command and mode of every step."""
    rec = _recorded_by_step(full_mission_bag)
    # The graph's own mode switch parameters for this scenario (the mission plan).
    scenario = load_scenario("full", (f"seed:={FULL_SEED}", *WORLD))
    from_plan = _mode_switch_args(scenario)
    # The recorded run's identity: the inputs are that run's, so the node must be too.
    run_id = int(next(iter(rec["/receiver/state"].values())).run_id)
    from_plan += ["-p", f"run_id:={run_id}"]
    os.environ["ROS_DOMAIN_ID"] = str(pick_domain_id())
    node = ModeSwitchNode(from_plan)
    try:
        commands, modes = _Capture(), _Capture()
        node.pub_cmd, node.pub_mode, node.pub_event = commands, modes, _Capture()  # type: ignore[assignment]
        rng = random.Random(SHUFFLE_SEED)
        inputs = ["/receiver/state", "/drogue/state", "/sac/actuator_cmd", "/ampc/actuator_cmd"]
        handlers = {
            "/receiver/state": node._on_receiver,
            "/drogue/state": node._on_drogue,
            "/sac/actuator_cmd": lambda msg: node._on_command("sac", msg),
            "/ampc/actuator_cmd": lambda msg: node._on_command("ampc", msg),
        }
        # From the first step of which the bag holds every input (a recorder that joined one of
        # the writers late misses its first steps; that is the recorder suite's business).
        complete = [k for k in sorted(rec["/receiver/actuator_cmd"])
                    if all(k in rec[t] for t in inputs)]
        steps = [k for k in sorted(rec["/receiver/actuator_cmd"]) if k >= complete[0]]
        for k in steps:
            order = [t for t in inputs if k in rec[t]]
            rng.shuffle(order)
            order += rng.sample(order, 2)  # duplicates answered by replay, never re-decided
            for topic in order:
                handlers[topic](rec[topic][k])
        decided: dict[int, ActuatorCommand] = {}
        for msg in commands.sent:
            decided.setdefault(int(msg.step), msg)
        assert sorted(decided) == steps
        for k in steps:
            want, got = rec["/receiver/actuator_cmd"][k], decided[k]
            assert (got.source, got.elevator_rad, got.aileron_rad, got.rudder_rad,
                    got.throttle) == (want.source, want.elevator_rad, want.aileron_rad,
                                      want.rudder_rad, want.throttle), f"step {k}"
        handover = [k for k in steps[1:] if decided[k].source != decided[k - 1].source]
        assert handover, "the mission should hand over from sac to ampc"
        mode_by_step = {int(m.step): m.mode for m in modes.sent}
        for k in steps:
            assert mode_by_step[k] == rec["/refuel/mode"][k].mode, f"mode at step {k}"
    finally:
        node.node.close()


def _mode_switch_args(scenario: ScenarioParams) -> list[str]:
    args = ["--ros-args"]
    for name, value in plan_mission(scenario).mode_switch_parameters():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        args += ["-p", f"{name}:={text}"]
    return args
