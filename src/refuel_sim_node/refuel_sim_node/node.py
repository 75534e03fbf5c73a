"""sim_node: the receiver plant on the graph; the only clock (DESIGN §4).

Lockstep (default): waits for the drogue's initial state (``/drogue/state`` step 0), places the
receiver, publishes step 0, then advances one control period each time both the
``/receiver/actuator_cmd`` and the ``/refuel/mode`` of the current step have arrived, in either
order (the mode decides when the run ends: ``end_hold_s`` after CONTACT or BREAKAWAY). Real
time: a wall-clock timer steps the plant with the latest command. Publishes ``/clock``,
``/receiver/state``, ``/receiver/odom``, ``/tanker/odom`` and ``/tf``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from refuel_core.frames import quat_flu_to_enu
from refuel_core.params import param
from refuel_core.records import ActuatorCommand as CommandRecord
from refuel_core.records import AircraftState
from refuel_core.rejections import command_problem
from refuel_core.scenario import load_scenario_file
from refuel_graph.executor import run
from refuel_graph.lockstep import InputGate, RejectionReporter
from refuel_graph.runtime import Node
from refuel_msgs_py import convert, from_time_msg, to_time_msg
from refuel_msgs_py.gen.refuel_msgs import ActuatorCommand, DrogueState, ModeStatus
from refuel_msgs_py.gen.rosgraph_msgs import Clock
from refuel_msgs_py.gen.std_msgs import UInt64
from refuel_msgs_py.gen.tf2_msgs import TFMessage

from refuel_graph import qos
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.receiver_sim import ReceiverSimulation

NODE_NAME = "sim_node"
#: The sim's inputs: the drogue's initial state, the mode switch's command and mode.
DROGUE_TOPIC = "/drogue/state"
COMMAND_TOPIC = "/receiver/actuator_cmd"
MODE_TOPIC = "/refuel/mode"
#: The launcher's go (std_msgs/UInt64 holding the run identity, transient-local).
START_TOPIC = "/refuel/start"


@dataclass(frozen=True)
class SimNodeParams:
    """Parameters of sim_node (YAML ``sim_node: ros__parameters:``)."""

    scenario_file: str = param("", "scenario YAML (section 'scenario'); required")
    lockstep: bool = param(True, "advance when the command for the current step arrives")
    fdm_substeps: int = param(3, "JSBSim steps per control period", low=1, high=50)
    publish_tf: bool = param(True, "publish map -> receiver and map -> tanker on /tf")
    end_hold_s: float = param(
        2.0, "simulated time flown after the mode switch reports CONTACT or BREAKAWAY [s]", low=0.0
    )
    wait_for_start: bool = param(
        False,
        "hold step 0 until the launcher's /refuel/start names this run (the graph is ready, the "
        "recorder subscribed to every topic: no message of the run goes unrecorded)",
    )
    resend_after_s: float = param(
        0.5,
        "lockstep: re-publish the current step after this wall-clock wait for a command [s]",
        low=0.01,
    )

    def __post_init__(self) -> None:
        if not self.scenario_file:
            raise ValueError("scenario_file is required")


class SimNode:
    """Converts messages and owns QoS and timers; the physics is in ReceiverSimulation."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, argv)
        self.params = self.node.declare_parameters(SimNodeParams)
        scenario = load_scenario_file(self.params.scenario_file)
        self.sim = ReceiverSimulation(scenario, PlantParams(fdm_substeps=self.params.fdm_substeps))
        self.node.add_shutdown_callback(self.sim.close)
        self.stopped = False
        n = self.node
        self.pub_clock = n.create_publisher(Clock, "/clock", qos.CLOCK_PUBLISHER)
        self.pub_state = n.create_publisher(
            "refuel_msgs/msg/AircraftState", "/receiver/state", qos.RUN_STREAM
        )
        odometry = "nav_msgs/msg/Odometry"
        self.pub_odom = n.create_publisher(odometry, "/receiver/odom", qos.RUN_STREAM)
        self.pub_tanker = n.create_publisher(odometry, "/tanker/odom", qos.RUN_STREAM)
        self.pub_tf = n.create_publisher(TFMessage, "/tf", qos.RUN_STREAM)
        self.gate = InputGate(n)
        self.reporter = RejectionReporter(n, self.gate.counts)
        n.create_subscription(DrogueState, DROGUE_TOPIC, self._on_drogue, qos.DEFAULT)
        n.create_subscription(ActuatorCommand, COMMAND_TOPIC, self._on_command, qos.DEFAULT)
        n.create_subscription(ModeStatus, MODE_TOPIC, self._on_mode, qos.DEFAULT)
        self._started = not self.params.wait_for_start
        if self.params.wait_for_start:
            n.create_subscription(UInt64, START_TOPIC, self._on_start, qos.TRANSIENT_LOCAL)
        self._end_s = scenario.time_limit_s
        self._latest_command = self.sim.trim_command()
        # Lockstep: what has arrived for the current step (command, and whether its mode did).
        self._step_command: CommandRecord | None = None
        self._step_mode_seen = False
        self._last_state: AircraftState | None = None
        self._advanced = False
        if self.params.lockstep:
            n.create_timer(self.params.resend_after_s, self._on_resend_tick)
        else:
            n.create_timer(scenario.control_period_s, self._on_wall_tick)

    def _on_start(self, msg: UInt64) -> None:
        if int(msg.data) == self.node.run_id:
            self._started = True

    def _on_drogue(self, msg: DrogueState) -> None:
        if not self.gate.admit(DROGUE_TOPIC, msg) or self.sim.placed or msg.step != 0:
            return
        if not self._started:
            return  # the drogue announces step 0 again until the launcher says go
        drogue = convert.drogue_state_from_msg(msg)
        if drogue is None:
            self.node.get_logger().error("initial drogue state is not finite; waiting for another")
            return
        self._publish(self.sim.place(drogue.pos_ned_m, drogue.t_s))

    def _on_command(self, msg: ActuatorCommand) -> None:
        """Only this run's mode switch flies the receiver: a command of another run, or one no
        actuator could mean (non-finite, implausible), is refused and counted and does not use
        up the step (the plant keeps waiting for its own command)."""
        if not self.gate.admit(COMMAND_TOPIC, msg) or not self.sim.placed:
            return
        command, _status = convert.command_from_msg(msg)
        problem = command_problem(command)
        if problem is not None:
            self.gate.reject(COMMAND_TOPIC, problem)
            return
        if not self.params.lockstep:
            self._latest_command = command
            return
        if msg.step != self.sim.step_index:
            return  # a command for another step (late duplicate): lockstep ignores it
        self._step_command = command
        self._try_advance()

    def _on_mode(self, msg: ModeStatus) -> None:
        if not self.gate.admit(MODE_TOPIC, msg):
            return
        if self.params.lockstep and (not self.sim.placed or msg.step != self.sim.step_index):
            return
        if msg.mode in (ModeStatus.MODE_CONTACT, ModeStatus.MODE_BREAKAWAY):
            end = from_time_msg(msg.header.stamp) + self.params.end_hold_s
            self._end_s = min(self._end_s, end)
        self._step_mode_seen = True
        self._try_advance()

    def _try_advance(self) -> None:
        command = self._step_command
        if command is None or not self._step_mode_seen:
            return
        self._step_command = None
        self._step_mode_seen = False
        self._advance(command)

    def _on_wall_tick(self) -> None:
        if self.sim.placed:
            self._advance(self._latest_command)

    def _on_resend_tick(self) -> None:
        # Lockstep liveness: a step whose command never came (a peer joined late) is re-sent.
        if self._last_state is not None and not self._advanced and not self.stopped:
            self._publish(self._last_state)
        self._advanced = False

    def _advance(self, command: CommandRecord) -> None:
        if self.stopped:
            return
        if self.sim.t_s >= self._end_s:
            self.node.get_logger().info("run ends at t = %.2f s; stopping", self.sim.t_s)
            self.stopped = True
            self.node.close()
            return
        self._advanced = True
        self._publish(self.sim.step(command))

    def _publish(self, state: AircraftState) -> None:
        if not state.is_finite():
            # A plant that diverged has nothing true to say: no message carries NaN; the
            # launcher sees the node die and ends the run.
            self.stopped = True
            self.node.fail(f"the plant state is not finite at t = {state.t_s:.2f} s")
            return
        self._last_state = state
        step = self.sim.step_index
        t = state.t_s
        self.pub_clock.publish(Clock(clock=to_time_msg(t)))
        state_msg = convert.aircraft_state_to_msg(state, step)
        state_msg.run_id = self.node.run_id
        self.reporter.sim_time_s = t
        self.pub_state.publish(state_msg)
        self.pub_odom.publish(
            convert.odometry_msg(
                t,
                "receiver",
                state.pos_ned_m,
                state.vel_ned_mps,
                state.euler_rad,
                state.rates_body_radps,
            )
        )
        tanker_pos, tanker_vel = self.sim.tanker_pose(t)
        tanker_euler = np.array([0.0, 0.0, self.sim.tanker.track_rad])
        self.pub_tanker.publish(
            convert.odometry_msg(t, "tanker", tanker_pos, tanker_vel, tanker_euler, np.zeros(3))
        )
        if self.params.publish_tf:
            self.pub_tf.publish(
                TFMessage(
                    transforms=[
                        convert.transform_msg(
                            t, "receiver", state.pos_ned_m, quat_flu_to_enu(*state.euler_rad)
                        ),
                        convert.transform_msg(
                            t, "tanker", tanker_pos, quat_flu_to_enu(*tanker_euler)
                        ),
                    ]
                )
            )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_sim_node.node --ros-args --params-file F``; returns the exit code."""
    return run(lambda args: SimNode(args).node, argv)


if __name__ == "__main__":
    sys.exit(main())
