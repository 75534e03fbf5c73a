"""drogue_node: the hose-drogue on the graph; publishes ``/drogue_pose`` for any ROS 2 stack.

Until the first receiver state arrives it announces its initial (equilibrium) state as step 0
on a wall-clock timer, which places the receiver (see sim_node). Then, for every
``/receiver/state`` of step k, it advances the hose to that state's time, applies the bow wave
and contact, and publishes ``/drogue_pose``, ``/drogue/state`` and ``/tf`` for step k, plus a
``/refuel/event`` DockingEvent when the probe crosses the capture plane. When the scenario's
``sensing`` is not the truth it also publishes ``/drogue/measured`` (the drogue the controllers
see, :mod:`refuel_core.sensing`); the launch remaps the controllers' ``/drogue/state`` onto it.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from refuel_core.frames import ned_to_enu, quat_from_dcm, rotation_from_forward
from refuel_core.params import param
from refuel_core.records import AircraftState as AircraftRecord
from refuel_core.rejections import RejectCause
from refuel_core.scenario import load_scenario_file
from refuel_core.sensing import RelativeNavigation
from refuel_graph.executor import run
from refuel_graph.lockstep import InputGate, RejectionReporter, StepOutputs
from refuel_graph.runtime import Node, Publisher
from refuel_msgs_py import convert, from_time_msg
from refuel_msgs_py.gen.geometry_msgs import Vector3
from refuel_msgs_py.gen.refuel_msgs import AircraftState, DockingEvent
from refuel_msgs_py.gen.tf2_msgs import TFMessage

from refuel_drogue_node.capture import CaptureEvent, ReleaseEvent
from refuel_drogue_node.drogue_sim import build_hose_drogue
from refuel_drogue_node.hose_params import HoseDrogueParams
from refuel_graph import qos

NODE_NAME = "drogue_node"
#: Largest step forward in time a receiver state may ask of the hose [s]: fifty 20 ms control
#: periods; the plant advances one period per step (a real-time sim that fell behind catches up
#: well within it).
MAX_TIME_JUMP_S = 1.0
#: The receiver's state, the one lockstep input of the hose.
RECEIVER_TOPIC = "/receiver/state"
#: The measured drogue's topic (published when the scenario's sensing is not the truth).
MEASURED_TOPIC = "/drogue/measured"


@dataclass(frozen=True)
class DrogueNodeParams:
    """Parameters of drogue_node (YAML ``drogue_node: ros__parameters:``)."""

    scenario_file: str = param("", "scenario YAML (section 'scenario'); required")
    announce_period_s: float = param(
        0.1, "wall-clock period of the step-0 announcement [s]", low=0.01
    )
    hose: HoseDrogueParams = param(HoseDrogueParams(), "hose-drogue model")

    def __post_init__(self) -> None:
        if not self.scenario_file:
            raise ValueError("scenario_file is required")


class DrogueNode:
    """Converts messages and owns QoS and timers; the physics is in HoseDrogue."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, argv)
        self.params = self.node.declare_parameters(DrogueNodeParams)
        scenario = load_scenario_file(self.params.scenario_file)
        self.hose = build_hose_drogue(scenario, self.params.hose)
        self.navigation = RelativeNavigation(
            scenario.sensing, scenario.control_period_s, scenario.seed
        )
        n = self.node
        self.pub_pose = n.create_publisher(
            "geometry_msgs/msg/PoseStamped", "/drogue_pose", qos.RUN_STREAM
        )
        self.pub_state = n.create_publisher(
            "refuel_msgs/msg/DrogueState", "/drogue/state", qos.RUN_STREAM
        )
        # The drogue as the controllers see it, only when it differs from the truth (the
        # launch remaps the controllers' /drogue/state onto it).
        self.pub_measured = (
            None
            if self.navigation.is_truth
            else n.create_publisher("refuel_msgs/msg/DrogueState", MEASURED_TOPIC, qos.RUN_STREAM)
        )
        self.pub_event = n.create_publisher(
            "refuel_msgs/msg/DockingEvent", "/refuel/event", qos.RUN_STREAM
        )
        self.pub_tf = n.create_publisher(TFMessage, "/tf", qos.RUN_STREAM)
        self.outputs = StepOutputs(n.run_id)
        self.gate = InputGate(n)
        self.reporter = RejectionReporter(n, self.gate.counts)
        n.create_subscription(AircraftState, RECEIVER_TOPIC, self._on_receiver, qos.DEFAULT)
        self._announce = n.create_timer(self.params.announce_period_s, self._on_announce)
        self._initial = self._messages(0, None)

    def _on_announce(self) -> None:
        for publisher, msg in self._initial:
            if hasattr(msg, "run_id"):
                msg.run_id = self.node.run_id
            publisher.publish(msg)

    def _on_receiver(self, msg: AircraftState) -> None:
        if not self.gate.admit(RECEIVER_TOPIC, msg):
            return
        step = int(msg.step)
        if self.outputs.is_done(step):
            self.outputs.replay(step)
            return
        t_s = from_time_msg(msg.header.stamp)
        if not math.isfinite(t_s) or t_s - self.hose.t_s > MAX_TIME_JUMP_S:
            # A stamp far ahead would make the hose integrate for ever (found by fuzzing): no
            # plant of this run jumps like that, so the state is refused and counted.
            self.gate.reject(RECEIVER_TOPIC, RejectCause.IMPLAUSIBLE)
            return
        self._announce.cancel()
        receiver = convert.aircraft_state_from_msg(msg)
        if receiver is None:
            self.hose.rejected_inputs += 1  # counted like the core's own rejections
            self.gate.reject(RECEIVER_TOPIC, RejectCause.NON_FINITE)
            self.node.get_logger().warning("non-finite receiver state at step %d rejected", step)
        self.reporter.sim_time_s = t_s
        result = self.hose.tick(t_s, receiver)
        messages = self._messages(step, receiver)
        # Events go out once: a replayed step re-sends the states, never the event.
        events: list[tuple[Publisher, Any]] = []
        if result.capture is not None:
            events.append((self.pub_event, docking_event_msg(result.capture, step)))
        if result.release is not None:
            events.append((self.pub_event, release_event_msg(result.release, step)))
        self.outputs.publish(step, messages, once=events)

    def _messages(self, step: int, receiver: AircraftRecord | None) -> list[tuple[Publisher, Any]]:
        state = self.hose.state()
        # The drogue faces forward, against its aft-pointing axis.
        orientation = quat_from_dcm(rotation_from_forward(-ned_to_enu(self.hose.drogue_axis_ned())))
        out: list[tuple[Publisher, Any]] = [
            (self.pub_pose, convert.drogue_pose_msg(state, orientation)),
            (self.pub_state, convert.drogue_state_to_msg(state, step, self.hose.engaged)),
            (
                self.pub_tf,
                TFMessage(
                    transforms=[
                        convert.transform_msg(state.t_s, "drogue", state.pos_ned_m, orientation)
                    ]
                ),
            ),
        ]
        if self.pub_measured is not None:
            measured = self.navigation.measure(state, step, receiver)
            # No measurement this step (its receiver state was rejected): a state marked not
            # valid keeps the lockstep going, and the controllers count it as a rejected input.
            msg = (
                convert.no_drogue_state_msg(state.t_s, step, self.hose.engaged)
                if measured is None or not measured.is_finite()
                else convert.drogue_state_to_msg(measured, step, self.hose.engaged)
            )
            out.append((self.pub_measured, msg))
        return out


def docking_event_msg(capture: CaptureEvent, step: int) -> DockingEvent:
    """A DockingEvent (CONTACT on capture, MISS otherwise) from the core's capture record."""
    m = capture.miss_tanker_m
    return DockingEvent(
        header=convert.header(capture.t_s),
        step=step,
        kind=DockingEvent.KIND_CONTACT if capture.captured else DockingEvent.KIND_MISS,
        success=capture.captured,
        miss_distance_m=capture.miss_distance_m,
        closure_speed_mps=capture.closure_speed_tanker_x_mps,
        miss_tanker_m=Vector3(x=float(m[0]), y=float(m[1]), z=float(m[2])),
        reason=capture.outcome.value,
    )


def release_event_msg(release: ReleaseEvent, step: int) -> DockingEvent:
    """A BREAKAWAY DockingEvent for an engaged probe letting go of the drogue."""
    return DockingEvent(
        header=convert.header(release.t_s),
        step=step,
        kind=DockingEvent.KIND_BREAKAWAY,
        success=False,
        reason=f"{release.reason.value} {release.detail}".strip(),
    )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_drogue_node.node --ros-args --params-file F``; returns the exit code."""
    return run(lambda args: DrogueNode(args).node, argv)


if __name__ == "__main__":
    sys.exit(main())
