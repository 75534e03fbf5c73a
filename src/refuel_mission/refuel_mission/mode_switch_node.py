"""mode_switch_node: the only publisher of ``/receiver/actuator_cmd`` (DESIGN §4).

Per lockstep step k it waits for ``/receiver/state`` k, ``/drogue/state`` k and the active
controller's command for k (``/<name>/actuator_cmd``, ``source`` field naming the controller),
runs the ROS-free :class:`~refuel_mission.mode_switch.ModeSwitch`, and publishes the chosen
command (stamped k), ``/refuel/mode`` and, on a breakaway, a ``/refuel/event``. A capture
``/refuel/event`` from the drogue moves it to CONTACT.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from refuel_core.params import param
from refuel_core.records import AircraftState as AircraftRecord
from refuel_core.records import DrogueState as DrogueRecord
from refuel_core.records import Mode
from refuel_graph.executor import run
from refuel_graph.lockstep import StepOutputs
from refuel_graph.runtime import Node, Publisher
from refuel_msgs_py import convert, from_time_msg
from refuel_msgs_py.gen.refuel_msgs import (
    ActuatorCommand,
    AircraftState,
    DockingEvent,
    DrogueState,
    ModeStatus,
)

from refuel_mission.mode_switch import ModeSwitch, ModeSwitchParams, StampedCommand
from refuel_graph import qos

NODE_NAME = "mode_switch_node"

MODE_CODES = {
    Mode.RENDEZVOUS: ModeStatus.MODE_RENDEZVOUS,
    Mode.DOCKING: ModeStatus.MODE_DOCKING,
    Mode.CONTACT: ModeStatus.MODE_CONTACT,
    Mode.BREAKAWAY: ModeStatus.MODE_BREAKAWAY,
}


@dataclass(frozen=True)
class ModeSwitchNodeParams:
    """Parameters of mode_switch_node (YAML ``mode_switch_node: ros__parameters:``)."""

    start_mode: Mode = param(Mode.RENDEZVOUS, "mode at step 0 (docking for docking-phase runs)")
    switch: ModeSwitchParams = param(ModeSwitchParams(), "state machine thresholds")


class ModeSwitchNode:
    """Collects the step's inputs, asks the state machine, publishes the command."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, argv)
        self.params = self.node.declare_parameters(ModeSwitchNodeParams)
        p = self.params
        self.switch = ModeSwitch(p.switch)
        self.switch.mode = p.start_mode
        n = self.node
        self.pub_cmd = n.create_publisher(ActuatorCommand, "/receiver/actuator_cmd", qos.DEFAULT)
        self.pub_mode = n.create_publisher(ModeStatus, "/refuel/mode", qos.DEFAULT)
        self.pub_event = n.create_publisher(DockingEvent, "/refuel/event", qos.DEFAULT)
        self.outputs = StepOutputs()
        self._receiver: dict[int, AircraftRecord] = {}
        self._drogue: dict[int, DrogueRecord] = {}
        self._commands: dict[str, dict[int, StampedCommand]] = {}
        self._tanker_track_rad = 0.0
        n.create_subscription(AircraftState, "/receiver/state", self._on_receiver, qos.DEFAULT)
        n.create_subscription(DrogueState, "/drogue/state", self._on_drogue, qos.DEFAULT)
        n.create_subscription(DockingEvent, "/refuel/event", self._on_event, qos.DEFAULT)
        for name in {p.switch.rendezvous_controller, p.switch.docking_controller}:
            n.create_subscription(
                ActuatorCommand, f"/{name}/actuator_cmd", self._on_command, qos.DEFAULT
            )

    def _on_receiver(self, msg: AircraftState) -> None:
        record = convert.aircraft_state_from_msg(msg)
        if record is not None:
            self._receiver[int(msg.step)] = record
        self._try(int(msg.step))

    def _on_drogue(self, msg: DrogueState) -> None:
        record = convert.drogue_state_from_msg(msg)
        if record is not None:
            self._drogue[int(msg.step)] = record
        self._try(int(msg.step))

    def _on_command(self, msg: ActuatorCommand) -> None:
        command, status = convert.command_from_msg(msg)
        stamped = StampedCommand(from_time_msg(msg.header.stamp), command, status)
        self._commands.setdefault(msg.source, {})[int(msg.step)] = stamped
        self._try(int(msg.step))

    def _on_event(self, msg: DockingEvent) -> None:
        if msg.kind == DockingEvent.KIND_CONTACT and msg.success:
            self.switch.notify_contact()

    def _try(self, step: int) -> None:
        if self.outputs.is_done(step):
            self.outputs.replay(step)
            return
        receiver, drogue = self._receiver.get(step), self._drogue.get(step)
        if receiver is None or drogue is None:
            return
        active = self._active_name()
        commands = {
            name: by_step[step] for name, by_step in self._commands.items() if step in by_step
        }
        if active not in commands and self.switch.mode is not Mode.BREAKAWAY:
            return
        decision = self.switch.update(
            receiver.t_s,
            receiver.probe_tip_ned_m,
            receiver.vel_ned_mps,
            drogue,
            self._tanker_track_rad,
            commands,
        )
        outputs: list[tuple[Publisher, Any]] = []
        if decision.command is not None:
            outputs.append(
                (
                    self.pub_cmd,
                    convert.command_to_msg(
                        decision.command,
                        t_s=receiver.t_s,
                        step=step,
                        source=decision.active_controller,
                    ),
                )
            )
        outputs.append(
            (
                self.pub_mode,
                ModeStatus(
                    header=convert.header(receiver.t_s),
                    step=step,
                    mode=MODE_CODES[decision.mode],
                    active_controller=decision.active_controller,
                    range_m=decision.range_m,
                    reason=decision.reason,
                ),
            )
        )
        if decision.changed and decision.mode is Mode.BREAKAWAY:
            outputs.append(
                (
                    self.pub_event,
                    DockingEvent(
                        header=convert.header(receiver.t_s),
                        step=step,
                        kind=DockingEvent.KIND_BREAKAWAY,
                        success=False,
                        reason=decision.reason,
                    ),
                )
            )
        self.outputs.publish(step, outputs)
        self._forget_before(step)

    def _active_name(self) -> str:
        s = self.params.switch
        return (
            s.rendezvous_controller if self.switch.mode is Mode.RENDEZVOUS else s.docking_controller
        )

    def _forget_before(self, step: int) -> None:
        tables: list[dict[int, Any]] = [self._receiver, self._drogue, *self._commands.values()]
        for table in tables:
            for old in [k for k in table if k <= step]:
                del table[old]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_mission.mode_switch_node --ros-args ...``; returns the exit code."""
    return run(lambda args: ModeSwitchNode(args).node, argv)


if __name__ == "__main__":
    sys.exit(main())
