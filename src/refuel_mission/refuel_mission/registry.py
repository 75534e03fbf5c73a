"""Docking controllers by name, built from the same YAML their nodes read.

``make_controller("pid")`` gives exactly the controller ``baseline_node`` runs with its
``config/baseline_node.yaml`` (tuned gains included), so in-process campaigns and graph runs fly
the same law.
"""

from __future__ import annotations

from refuel_core.config_files import node_config_file
from refuel_core.params import load_params
from refuel_core.records import Controller
from refuel_core.scenario import ScenarioParams

BASELINE_NAMES = ("pid", "fuzzy_pid", "ndi")
CONTROLLER_NAMES = ("ampc", *BASELINE_NAMES)
#: The rendezvous controller of FULL missions.
RENDEZVOUS_NAME = "sac"


def make_controller(name: str, scenario: ScenarioParams) -> Controller:
    """A fresh docking controller ``name`` (one of :data:`CONTROLLER_NAMES`) for ``scenario``."""
    if name in BASELINE_NAMES:
        from refuel_baseline_node.node import BaselineNodeParams, build_controller

        params = load_params(
            BaselineNodeParams,
            "baseline_node",
            params_file=node_config_file("refuel_baseline_node", "baseline_node"),
            overrides=[f"controller:={name}"],
        )
        return build_controller(params)
    if name == "ampc":
        from refuel_ampc_node.node import build_ampc_controller

        return build_ampc_controller(node_config_file("refuel_ampc_node", "ampc_node"), scenario)
    if name == RENDEZVOUS_NAME:
        from refuel_sac_node.node import SacNodeParams, load_policy
        from refuel_sac_node.policy import SacRendezvousController

        from refuel_sac_node.config import NODE_NAME as SAC_NODE

        sac_params = load_params(
            SacNodeParams,
            SAC_NODE,
            params_file=node_config_file("refuel_sac_node", SAC_NODE),
            overrides=[f"tanker_track_rad:={scenario.tanker_track_rad}"],
        )
        return SacRendezvousController(
            load_policy(sac_params.policy_path), sac_params, scenario.tanker()
        )
    names = ", ".join((*CONTROLLER_NAMES, RENDEZVOUS_NAME))
    raise ValueError(f"unknown controller {name!r}; choose one of {names}")
