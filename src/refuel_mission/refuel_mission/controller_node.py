"""controller_node: any registered controller flying on the graph, in lockstep.

The controller is built by :func:`refuel_mission.registry.make_controller` from the parameter
``controller`` (a built-in name, an entry point of ``refuel.controllers`` or
``package.module:callable``) and ``scenario_file`` (the run's scenario YAML, as sim_node and
drogue_node read it), then hosted by the shared
:class:`~refuel_graph.controller_host.ControllerHost`: it subscribes ``/receiver/state`` and
``/drogue/state`` and publishes ``/<name>/actuator_cmd`` with ``source = name``, where ``name`` is
the controller's own ``name`` attribute (validated as a topic token by the registry). The command
before the first finite one is :data:`refuel_core.records.NEUTRAL_COMMAND`.

Usage::

    python -m refuel_mission.controller_node --ros-args \\
        -p controller:=refuel_example_controller.law:make -p scenario_file:=run.yaml

A controller that cannot be built stops the node with exit code 2 and one line naming it.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass

from refuel_core.params import ParameterError, param
from refuel_core.scenario import load_scenario_file
from refuel_graph.controller_host import ControllerHost
from refuel_graph.executor import run
from refuel_graph.runtime import Node

from refuel_mission.registry import ControllerError, make_controller

#: The node's name, and the YAML section it reads.
NODE_NAME = "controller_node"


@dataclass(frozen=True)
class ControllerNodeParams:
    """Parameters of controller_node (YAML ``controller_node: ros__parameters:``)."""

    controller: str = param(
        "", "controller to host: a registry name or package.module:callable; required"
    )
    scenario_file: str = param("", "scenario YAML (section 'scenario'); required")

    def __post_init__(self) -> None:
        if not self.controller.strip():
            raise ValueError("controller is required")
        if not self.scenario_file:
            raise ValueError("scenario_file is required")


class ControllerNode:
    """Builds the controller from the registry and hosts it; holds no maths."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, argv)
        self.params = self.node.declare_parameters(ControllerNodeParams)
        scenario = load_scenario_file(self.params.scenario_file)
        try:
            self.controller = make_controller(self.params.controller, scenario)
        except ControllerError as exc:
            raise ParameterError("controller", str(exc)) from exc
        self.host = ControllerHost(self.node, self.controller, self.controller.name)
        self.node.get_logger().info(
            "hosting controller %s as /%s/actuator_cmd", self.params.controller,
            self.controller.name,
        )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_mission.controller_node --ros-args ...``; returns the exit code."""
    return run(lambda args: ControllerNode(args).node, argv)


if __name__ == "__main__":
    sys.exit(main())
