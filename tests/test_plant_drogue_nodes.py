"""sim_node and drogue_node as real processes over DDS: lockstep stepping, published topics and
frames, non-finite commands and receiver states rejected while the graph keeps flying."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from refuel_core.scenarios import embedded_scenario_path
from refuel_graph.executor import Executor
from refuel_graph.runtime import Node
from refuel_graph.testing import pick_domain_id
from refuel_msgs_py import convert, from_time_msg
from refuel_msgs_py.gen.refuel_msgs import ActuatorCommand, AircraftState, DrogueState, ModeStatus

from refuel_graph import qos

SRC = Path(__file__).resolve().parents[1] / "src"
CONTROL_PERIOD_S = 0.02
STEPS = 60
#: Step at which the test sends a NaN command (the plant must reject it and keep flying).
NAN_STEP = 20
#: Reader history of the test's subscriptions [samples].
READER_DEPTH = 1000


@pytest.fixture()
def graph() -> Iterator[tuple[Node, Executor, dict[str, list]]]:
    domain = pick_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    scenario = str(embedded_scenario_path("default"))
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                module,
                "--ros-args",
                "--params-file",
                str(SRC / pkg / "config" / f"{name}.yaml"),
                "-p",
                f"scenario_file:={scenario}",
            ],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        for module, pkg, name in (
            ("refuel_drogue_node.node", "refuel_drogue_node", "drogue_node"),
            ("refuel_sim_node.node", "refuel_sim_node", "sim_node"),
        )
    ]
    seen: dict[str, list] = {
        "state": [],
        "drogue": [],
        "pose": [],
        "clock": [],
        "tanker": [],
        "tf": [],
    }
    node = Node("test_commander", [], domain_id=domain)
    # Deep reader queues: a loaded test machine must not drop samples between two spins.
    deep = qos.DEFAULT.with_depth(READER_DEPTH)
    node.create_subscription(AircraftState, "/receiver/state", seen["state"].append, deep)
    node.create_subscription(DrogueState, "/drogue/state", seen["drogue"].append, deep)
    node.create_subscription(
        "geometry_msgs/msg/PoseStamped", "/drogue_pose", seen["pose"].append, deep
    )
    node.create_subscription("rosgraph_msgs/msg/Clock", "/clock", seen["clock"].append, qos.CLOCK)
    node.create_subscription("nav_msgs/msg/Odometry", "/tanker/odom", seen["tanker"].append, deep)
    node.create_subscription("tf2_msgs/msg/TFMessage", "/tf", seen["tf"].append, deep)
    executor = Executor([node])
    try:
        yield node, executor, seen
    finally:
        executor.close()
        node.close()
        for proc in procs:
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


def test_lockstep_topics_and_rejections(graph: tuple[Node, Executor, dict[str, list]]) -> None:
    node, executor, seen = graph
    pub = node.create_publisher(ActuatorCommand, "/receiver/actuator_cmd", qos.DEFAULT)
    # The sim advances on a step's command and its mode together (the mode switch's two
    # outputs); this test plays the mode switch.
    pub_mode = node.create_publisher(ModeStatus, "/refuel/mode", qos.DEFAULT)
    answered: set[int] = set()

    def command_latest() -> None:
        if not seen["state"]:
            return
        latest = seen["state"][-1]
        step = int(latest.step)
        if step in answered:
            return
        answered.add(step)
        # At NAN_STEP a NaN command comes first: the sim must refuse it without using up the
        # step, and fly the finite command that follows it.
        elevators = [math.nan, latest.elevator_rad] if step == NAN_STEP else [latest.elevator_rad]
        for elevator in elevators:
            pub.publish(
                ActuatorCommand(
                    header=latest.header,
                    step=step,
                    elevator_rad=elevator,
                    aileron_rad=0.0,
                    rudder_rad=0.0,
                    throttle=latest.throttle,
                    source="test",
                )
            )
        pub_mode.publish(
            ModeStatus(header=latest.header, step=step, mode=ModeStatus.MODE_DOCKING)
        )

    def done() -> bool:
        command_latest()
        steps_seen = {int(d.step) for d in seen["drogue"]} & {int(s.step) for s in seen["state"]}
        return STEPS in steps_seen

    assert executor.spin_until(done, timeout_s=90.0), f"only {len(seen['state'])} states arrived"
    # Lockstep: one state per step, stamped step * period, /clock in step with it.
    by_step = {int(s.step): s for s in seen["state"]}
    assert set(range(STEPS + 1)) <= set(by_step)
    for k in (0, 1, STEPS):
        assert from_time_msg(by_step[k].header.stamp) == pytest.approx(
            k * CONTROL_PERIOD_S, abs=1e-9
        )
        assert by_step[k].header.frame_id == "map"
    clock_times = sorted(from_time_msg(c.clock) for c in seen["clock"])
    assert clock_times[-1] >= STEPS * CONTROL_PERIOD_S - 1e-9
    ticks = np.array(clock_times) / CONTROL_PERIOD_S
    assert np.allclose(ticks, np.round(ticks), atol=1e-6)  # /clock only on step boundaries
    # The NaN command was refused: the surfaces stayed finite and the plant kept flying.
    after = [by_step[k] for k in range(NAN_STEP, STEPS + 1)]
    assert all(
        math.isfinite(s.elevator_rad) and abs(s.elevator_rad) <= math.radians(25.0) for s in after
    )
    assert all(math.isfinite(s.airspeed_mps) and abs(s.airspeed_mps - 120.0) < 5.0 for s in after)
    # Start: probe about 10 m behind the drogue (tanker flies north: behind = -north = -y in ENU).
    drogue0 = {int(d.step): d for d in seen["drogue"]}[0]
    rel = np.array(
        [
            by_step[0].probe_tip_map_m.x - drogue0.position_map_m.x,
            by_step[0].probe_tip_map_m.y - drogue0.position_map_m.y,
        ]
    )
    assert -11.5 < rel[1] < -8.5 and abs(rel[0]) < 2.0
    # /drogue_pose in map, matching /drogue/state; altitude below the tanker (hose trails down).
    pose = seen["pose"][-1]
    assert pose.header.frame_id == "map"
    assert pose.pose.position.z < 6000.0
    last_drogue = {int(d.step): d for d in seen["drogue"]}[STEPS]
    assert convert.drogue_state_from_msg(last_drogue) is not None
    assert seen["tanker"] and seen["tanker"][-1].child_frame_id == "tanker"
    frames = {t.child_frame_id for msg in seen["tf"] for t in msg.transforms}
    assert {"receiver", "tanker", "drogue"} <= frames


def test_drogue_node_rejects_non_finite_receiver(
    graph: tuple[Node, Executor, dict[str, list]],
) -> None:
    node, executor, seen = graph
    # Impersonate the receiver with a state whose position is NaN, then a sane one.
    spoof = node.create_publisher(AircraftState, "/receiver/state", qos.DEFAULT)
    assert executor.spin_until(
        lambda: bool(seen["drogue"]) and spoof.matched_count() >= 1, timeout_s=60.0
    )

    def answered(step: int) -> bool:
        return any(int(d.step) == step for d in seen["drogue"])

    bad = AircraftState(step=1000)
    bad.header.frame_id = "map"
    bad.header.stamp.sec = 1
    bad.position_map_m.x = math.nan
    assert executor.spin_until(
        lambda: spoof.publish(bad) is None and answered(1000), timeout_s=60.0
    )
    good = AircraftState(step=1001, airspeed_mps=120.0)
    good.header.frame_id = "map"
    good.header.stamp.sec = 2
    good.orientation_map.w = 1.0
    assert executor.spin_until(
        lambda: spoof.publish(good) is None and answered(1001), timeout_s=60.0
    )
    states = {int(d.step): d for d in seen["drogue"]}
    # The drogue answered the rejected state too (it flew on without it) and stayed finite.
    assert convert.drogue_state_from_msg(states[1000]) is not None
    assert from_time_msg(states[1000].header.stamp) == pytest.approx(1.0)
    assert convert.drogue_state_from_msg(states[1001]) is not None
