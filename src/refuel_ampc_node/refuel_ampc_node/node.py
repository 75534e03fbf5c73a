"""ampc_node: the adaptive MPC flying the docking phase on the graph.

Subscribes ``/receiver/state`` and ``/drogue/state`` (lockstep, through the shared
ControllerHost), publishes ``/ampc/actuator_cmd`` and ``/ampc/diagnostics`` (solver status,
solve time, iterations, cost, d_hat, cycle time, planned closure speed, wave-offs). Parameters:
``ampc_node: ros__parameters:`` = :class:`~refuel_ampc_node.params.AmpcParams`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from refuel_core.params import load_params
from refuel_core.records import ControlOutput
from refuel_core.scenario import ScenarioParams
from refuel_graph.controller_host import ControllerHost
from refuel_graph.executor import run
from refuel_graph.runtime import Node, Publisher
from refuel_msgs_py import convert
from refuel_msgs_py.gen.refuel_msgs import SolverStatus

from refuel_ampc_node.controller import AmpcController, AmpcDiagnostics
from refuel_ampc_node.params import AmpcParams, scenario_overrides
from refuel_graph import qos

NODE_NAME = "ampc_node"


def build_ampc_controller(params_file: Path, scenario: ScenarioParams) -> AmpcController:
    """The AMPC as ampc_node builds it from ``params_file`` for ``scenario``'s tanker track."""
    params = load_params(
        AmpcParams, NODE_NAME, params_file=params_file, overrides=scenario_overrides(scenario)
    )
    return AmpcController(params)


class AmpcNode:
    """Hosts the AmpcController and adds its diagnostics to every step."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, argv)
        self.controller = AmpcController(self.node.declare_parameters(AmpcParams))
        self.pub_diag = self.node.create_publisher(
            SolverStatus, "/ampc/diagnostics", qos.RUN_STREAM
        )
        self.host = ControllerHost(
            self.node, self.controller, "ampc", extra_outputs=self._diagnostics
        )

    def _diagnostics(
        self, step: int, t_s: float, output: ControlOutput
    ) -> list[tuple[Publisher, Any]]:
        d = self.controller.last_diagnostics
        if d is None:
            return []
        return [(self.pub_diag, diagnostics_msg(step, t_s, output, d))]


def _finite_or_zero(value: float) -> float:
    """``value``, or 0 when the cycle produced none (a failed solve's cost is NaN): messages
    never carry a non-finite number; the status field says why."""
    return float(value) if math.isfinite(value) else 0.0


def diagnostics_msg(step: int, t_s: float, output: ControlOutput,
                    d: AmpcDiagnostics) -> SolverStatus:
    """The /ampc/diagnostics message of the last MPC cycle ``d`` at lockstep ``step`` and time
    ``t_s`` [s]; ``output``'s status is the one the command carried."""
    return SolverStatus(
        header=convert.header(t_s, frame_id=""),
        step=step,
        status=convert.STATUS_CODES[output.status],
        solver=f"{d.solver}:{d.solve_status}",
        solve_time_ms=_finite_or_zero(d.solve_time_ms),
        iterations=d.iterations,
        cost=_finite_or_zero(d.cost),
        d_hat=[float(v) for v in d.d_hat] if bool(np.all(np.isfinite(d.d_hat))) else [],
        cycle_time_ms=_finite_or_zero(d.cycle_time_ms),
        closure_ref_mps=_finite_or_zero(d.closure_ref_mps),
        wave_offs=d.wave_offs,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_ampc_node.node --ros-args --params-file F``; returns the exit code."""
    return run(lambda args: AmpcNode(args).node, argv)


if __name__ == "__main__":
    sys.exit(main())
