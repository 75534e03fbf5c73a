"""A scenario YAML as a launch description: the mission node graph (``refuel launch SCENARIO``).

The graph of one run: drogue_node, sim_node, the docking controller's node (the AMPC or a
baseline), for a FULL mission the SAC rendezvous node, mode_switch_node and the recorder
writing every topic into ``bags/``. Each node
reads its own YAML from its package's ``config/`` and the scenario file itself.
"""

from __future__ import annotations

import secrets
from collections.abc import Mapping
from dataclasses import replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from refuel_core.config_files import config_file
from refuel_core.params import ParameterError
from refuel_core.scenario import SCENARIO_SECTION, MissionPhase, ScenarioParams, load_scenario_file
from refuel_drogue_node.node import MEASURED_TOPIC
from refuel_mission.plan import (
    plan_mission,
    realtime_mode_switch_parameters,
    realtime_sim_parameters,
)
from refuel_mission.registry import (
    AMPC_NAME,
    BASELINE_NAMES,
    DROGUE_ESTIMATE_PARAMETER,
    RENDEZVOUS_NAME,
    ControllerError,
    docking_source,
    node_parameters,
    resolve_factory,
    variant_of,
)

from refuel_bringup.orchestration.launch_file import LaunchDescription, LaunchError, NodeSpec

#: Node of the controllers that are neither the AMPC nor a baseline (plug-ins).
GENERIC_CONTROLLER_NODE = "controller_node"
#: Node names of the plant and the mode switch in a mission launch.
SIM_NODE_NAME = "sim_node"
MODE_SWITCH_NODE_NAME = "mode_switch_node"
#: Random bits of a run identity (refuel_graph.runtime.MAX_RUN_ID: a signed 64-bit int).
RUN_ID_BITS = 63
#: The truth the controllers subscribe to (remapped onto drogue_node's MEASURED_TOPIC).
DROGUE_STATE_TOPIC = "/drogue/state"


def drogue_remaps(scenario: ScenarioParams) -> tuple[tuple[str, str], ...]:
    """A controller node's remapping: its ``/drogue/state`` is the measured drogue when the
    scenario's sensing is not the truth (drogue_node publishes it; refuel_core.sensing)."""
    if scenario.sensing.is_truth:
        return ()
    return ((DROGUE_STATE_TOPIC, MEASURED_TOPIC),)


def controller_node(scenario: ScenarioParams, scenario_file: Path) -> NodeSpec:
    """The node that flies the docking phase: the built-ins and their variants their own nodes
    (baseline_node, ampc_node; a variant with its parameters), a baseline on the AMPC's drogue
    estimate and any other registry name or ``package.module:callable`` the generic
    :mod:`refuel_mission.controller_node` (checked here to import, not built)."""
    name = scenario.docking_controller
    variant = variant_of(name)
    base = variant.base if variant is not None else name
    fair = variant is not None and any(
        key == DROGUE_ESTIMATE_PARAMETER and value != "raw" for key, value in variant.parameters
    )
    # A variant flies in its base's node with its parameters; a baseline on the AMPC's drogue
    # estimate needs the registry (the estimate is the AMPC package's), so the generic node.
    if base in BASELINE_NAMES and not fair:
        return NodeSpec(
            name="baseline_node",
            module="refuel_baseline_node.node",
            params_file=config_file("refuel_baseline_node", "baseline_node.yaml"),
            parameters=node_parameters(name, scenario),
            remaps=drogue_remaps(scenario),
            required=True,
        )
    if base == AMPC_NAME:
        return NodeSpec(
            name="ampc_node",
            module="refuel_ampc_node.node",
            params_file=config_file("refuel_ampc_node", "ampc_node.yaml"),
            parameters=node_parameters(name, scenario),
            remaps=drogue_remaps(scenario),
            required=True,
        )
    try:
        resolve_factory(name)
    except ControllerError as exc:
        raise LaunchError(f"scenario {scenario_file}: docking_controller: {exc}") from None
    return NodeSpec(
        name=GENERIC_CONTROLLER_NODE,
        module="refuel_mission.controller_node",
        parameters=(("controller", name), ("scenario_file", str(scenario_file))),
        remaps=drogue_remaps(scenario),
        required=True,
    )


def rendezvous_nodes(scenario: ScenarioParams) -> tuple[NodeSpec, ...]:
    """The SAC node for a FULL mission (rendezvous from the observation area), else nothing."""
    if scenario.phase is not MissionPhase.FULL:
        return ()
    return (
        NodeSpec(
            name="sac_node",
            module="refuel_sac_node.node",
            params_file=config_file("refuel_sac_node", "sac_node.yaml"),
            parameters=node_parameters(RENDEZVOUS_NAME, scenario),
            remaps=drogue_remaps(scenario),
            required=True,
        ),
    )


def bag_path(scenario: ScenarioParams) -> Path:
    """``bags/<scenario>_seed<seed>_<UTC time>`` under the current directory."""
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    return Path("bags") / f"{scenario.name}_seed{scenario.seed}_{stamp}"


def new_run_id() -> int:
    """A fresh run identity: 63 random bits, never 0 (0 marks messages outside any launch)."""
    return secrets.randbits(RUN_ID_BITS) or 1


def mission_launch(
    scenario: ScenarioParams,
    scenario_file: Path,
    run_id: int | None = None,
    realtime: bool = False,
) -> LaunchDescription:
    """The launch description of one run: every node's parameters from the mission plan, and
    one run identity (``run_id``; a fresh one when None) that every node stamps on its
    messages and checks on its inputs. ``realtime``: the sim paces itself on the wall clock
    and the mode switch judges staleness in wall time (lockstep otherwise)."""
    plan = plan_mission(scenario, docking_source(scenario.docking_controller, scenario))
    identity = (("run_id", new_run_id() if run_id is None else run_id),)
    nodes = (
        NodeSpec(
            name="drogue_node",
            module="refuel_drogue_node.node",
            params_file=config_file("refuel_drogue_node", "drogue_node.yaml"),
            parameters=plan.drogue_parameters(scenario_file),
            required=True,
        ),
        NodeSpec(
            name=SIM_NODE_NAME,
            module="refuel_sim_node.node",
            params_file=config_file("refuel_sim_node", "sim_node.yaml"),
            parameters=plan.sim_parameters(scenario_file, realtime),
            required=True,
        ),
        controller_node(scenario, scenario_file),
        *rendezvous_nodes(scenario),
        NodeSpec(
            name=MODE_SWITCH_NODE_NAME,
            module="refuel_mission.mode_switch_node",
            parameters=plan.mode_switch_parameters(realtime),
            required=True,
        ),
        NodeSpec(
            name="recorder_node",
            module="refuel_recording.node",
            params_file=config_file("refuel_recording", "recorder_node.yaml"),
            parameters=(("record_all", True), ("output", str(bag_path(scenario)))),
        ),
    )
    stamped = tuple(replace(node, parameters=(*node.parameters, *identity)) for node in nodes)
    return LaunchDescription(nodes=stamped, name=f"mission_{scenario.name}", source=scenario_file)


def realtime_launch(description: LaunchDescription) -> LaunchDescription:
    """``description`` in real time: the sim paces itself on the wall clock instead of
    lockstep, and the mode switch judges the controllers' and the drogue's staleness in wall
    time (:data:`refuel_mission.plan.REALTIME_STALE_AFTER_S`), as a ROS 2 stack or hardware in
    the loop needs. LaunchError when the launch has no sim_node or mode_switch_node."""
    changes = {
        SIM_NODE_NAME: dict(realtime_sim_parameters()),
        MODE_SWITCH_NODE_NAME: dict(realtime_mode_switch_parameters()),
    }
    names = {node.name for node in description.nodes}
    missing = sorted(set(changes) - names)
    if missing:
        raise LaunchError(f"--realtime needs {', '.join(missing)} in the launch")
    nodes = tuple(
        replace(
            node,
            parameters=(
                *((k, v) for k, v in node.parameters if k not in changes[node.name]),
                *changes[node.name].items(),
            ),
        )
        if node.name in changes
        else node
        for node in description.nodes
    )
    return replace(description, nodes=nodes)


def launch_description_from(path: Path, doc: Any) -> LaunchDescription | None:
    """Resolver hook of :mod:`refuel_bringup.orchestration.launch_file`."""
    if not isinstance(doc, Mapping) or SCENARIO_SECTION not in doc:
        return None
    try:
        scenario = load_scenario_file(path)
    except ParameterError as exc:
        raise LaunchError(f"scenario {path}: {exc}") from None
    return mission_launch(scenario, path)
