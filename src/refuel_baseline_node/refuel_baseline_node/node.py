"""baseline_node: PID, fuzzy PID or NDI flying the docking phase on the graph.

Publishes ``/<controller>/actuator_cmd`` (e.g. ``/pid/actuator_cmd``; remap to
``/baseline/actuator_cmd`` with ``-r`` if preferred) through the shared ControllerHost, so the
mode switch can hand the docking phase to any of them. Parameters and the controller choice are
in :mod:`refuel_baseline_node.config`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from refuel_graph.controller_host import ControllerHost
from refuel_graph.executor import run
from refuel_graph.runtime import Node

from refuel_baseline_node.config import NODE_NAME, BaselineNodeParams, build_controller


#: Command before the controller's first finite one: neutral surfaces, mid throttle.
def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_baseline_node.node --ros-args ...``; returns the exit code."""

    def factory(args: list[str]) -> Node:
        node = Node(NODE_NAME, args)
        params = node.declare_parameters(BaselineNodeParams)
        ControllerHost(node, build_controller(params), params.controller.value)
        return node

    return run(factory, argv)


if __name__ == "__main__":
    sys.exit(main())
