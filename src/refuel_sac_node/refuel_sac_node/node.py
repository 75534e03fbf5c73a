"""sac_node: SAC rendezvous inference on the graph.

Subscribes ``/receiver/state`` and ``/drogue/state`` (lockstep, through the shared
ControllerHost), runs the shipped policy at its decision rate and the guidance tracker every
step, and publishes ``/guidance/cmd`` (the policy's [psi_dot, theta_dot, a]) and
``/sac/actuator_cmd``. Non-finite inputs or policy outputs are rejected and reported in the
command's status, never published as numbers. Parameters: ``sac_node: ros__parameters:`` =
:class:`~refuel_sac_node.config.EnvParams` plus ``policy_path``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from refuel_core.params import ParameterError, param
from refuel_core.records import ControlOutput
from refuel_core.tanker import TankerTrack
from refuel_graph.controller_host import ControllerHost
from refuel_graph.executor import run
from refuel_graph.runtime import Node, Publisher
from refuel_msgs_py import convert
from refuel_msgs_py.gen.refuel_msgs import GuidanceCommand

from refuel_graph import qos
from refuel_sac_node.config import NODE_NAME, EnvParams
from refuel_sac_node.policy import SHIPPED_POLICY_PATH, SacPolicy, SacRendezvousController


@dataclass(frozen=True)
class SacNodeParams(EnvParams):
    """EnvParams (the environment the policy was trained in) plus where the policy is."""

    policy_path: str = param("", "policy .npz (empty: the shipped policy)")
    tanker_track_rad: float = param(0.0, "tanker ground track, clockwise from north [rad]")


def load_policy(path: str) -> SacPolicy:
    """The policy at ``path`` (empty: shipped); ParameterError naming ``policy_path`` if absent."""
    file = Path(path) if path else SHIPPED_POLICY_PATH
    if not file.is_file():
        raise ParameterError(
            "policy_path", f"no policy file at {file} (train one: refuel train sac)"
        )
    try:
        return SacPolicy.load(file)
    except (OSError, ValueError, KeyError) as exc:
        raise ParameterError("policy_path", f"cannot load {file}: {exc}") from exc


class SacNode:
    """Hosts the SacRendezvousController and adds /guidance/cmd to every step."""

    def __init__(self, argv: Sequence[str]) -> None:
        self.node = Node(NODE_NAME, argv)
        params = self.node.declare_parameters(SacNodeParams)
        tanker = TankerTrack(track_rad=params.tanker_track_rad)
        self.controller = SacRendezvousController(load_policy(params.policy_path), params, tanker)
        self.pub_guidance = self.node.create_publisher(
            GuidanceCommand, "/guidance/cmd", qos.RUN_STREAM
        )
        self.host = ControllerHost(
            self.node, self.controller, "sac", extra_outputs=self._guidance
        )

    def _guidance(
        self, step: int, t_s: float, output: ControlOutput
    ) -> list[tuple[Publisher, Any]]:
        g = self.controller.last_guidance
        msg = GuidanceCommand(
            header=convert.header(t_s, frame_id=""),
            step=step,
            psi_dot_radps=g.psi_dot_radps,
            theta_dot_radps=g.theta_dot_radps,
            accel_mps2=g.accel_mps2,
        )
        return [(self.pub_guidance, msg)]


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m refuel_sac_node.node --ros-args --params-file F``; returns the exit code."""
    return run(lambda args: SacNode(args).node, argv)


if __name__ == "__main__":
    sys.exit(main())
