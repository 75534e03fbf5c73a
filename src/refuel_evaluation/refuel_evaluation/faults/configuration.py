"""Suite 10: every node's parameters, loaded with mutated values, must be refused by name.

For each node's parameter dataclass: the shipped YAML must load; then, for every field (nested
groups by their dotted names), NaN where a float is expected, a value of the wrong type, a value
just past each bound, an unknown key and a few targeted cases (horizon and period <= 0, negative
weights) must raise :class:`~refuel_core.params.ParameterError` naming that field. A handful of
cases also go through a node's real command line: exit status 2 and the field in its message.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
import time
import typing
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from refuel_ampc_node.node import NODE_NAME as AMPC_NODE
from refuel_ampc_node.params import AmpcParams
from refuel_core.config_files import node_config_file
from refuel_core.params import ParameterError, load_params
from refuel_core.scenarios import embedded_scenario_path
from refuel_drogue_node.node import NODE_NAME as DROGUE_NODE
from refuel_drogue_node.node import DrogueNodeParams
from refuel_graph.testing import pick_domain_id
from refuel_mission.controller_node import NODE_NAME as CONTROLLER_NODE
from refuel_mission.controller_node import ControllerNodeParams
from refuel_mission.mode_switch_node import NODE_NAME as MODE_SWITCH_NODE
from refuel_mission.mode_switch_node import ModeSwitchNodeParams
from refuel_recording.node import NODE_NAME as RECORDER_NODE
from refuel_recording.node import RecorderParams
from refuel_sac_node.node import SacNodeParams
from refuel_sim_node.node import NODE_NAME as SIM_NODE
from refuel_sim_node.node import SimNodeParams

from refuel_baseline_node.config import NODE_NAME as BASELINE_NODE
from refuel_baseline_node.config import BaselineNodeParams
from refuel_evaluation.faults.common import Profile, SuiteResult
from refuel_sac_node.config import NODE_NAME as SAC_NODE

#: Exit status of a node refusing its parameters (docs/exit-statuses.md).
EXIT_USAGE = 2
#: Longest a node's refusal on its command line may take [s].
CLI_TIMEOUT_S = 60.0
#: Scenario a launch hands the nodes that read one.
DEFAULT_SCENARIO = "default"
#: A key no parameter class has.
UNKNOWN_KEY = "no_such_parameter"
#: A string no numeric, boolean or choice parameter accepts.
WRONG_TYPE = "not-a-value"


@dataclass(frozen=True)
class NodeConfig:
    """A node's parameter class, its YAML section name and its shipped YAML (None: none)."""

    label: str
    cls: type
    node_name: str
    package: str | None


NODES = (
    NodeConfig("sim_node", SimNodeParams, SIM_NODE, "refuel_sim_node"),
    NodeConfig("drogue_node", DrogueNodeParams, DROGUE_NODE, "refuel_drogue_node"),
    NodeConfig("ampc_node", AmpcParams, AMPC_NODE, "refuel_ampc_node"),
    NodeConfig("baseline_node", BaselineNodeParams, BASELINE_NODE, "refuel_baseline_node"),
    NodeConfig("sac_node", SacNodeParams, SAC_NODE, "refuel_sac_node"),
    NodeConfig("mode_switch_node", ModeSwitchNodeParams, MODE_SWITCH_NODE, None),
    NodeConfig("recorder_node", RecorderParams, RECORDER_NODE, "refuel_recording"),
    NodeConfig("controller_node", ControllerNodeParams, CONTROLLER_NODE, None),
)

#: Targeted cases (node, dotted field, value) the issue names.
TARGETED: tuple[tuple[str, str, Any], ...] = (
    ("ampc_node", "np_steps", 0),
    ("ampc_node", "nc_steps", 0),
    ("ampc_node", "dt_s", 0.0),
    ("ampc_node", "dt_s", -0.1),
    ("ampc_node", "q_position", [-1.0, 64.0, 64.0]),
    ("ampc_node", "q_velocity", [8.0, math.nan, 16.0]),
    ("ampc_node", "r_increment", [50.0, -15.0, 50.0, 1.0]),
    ("ampc_node", "r_increment", [50.0, 15.0, 50.0]),
    ("sim_node", "fdm_substeps", 0),
    ("mode_switch_node", "switch.failed_ticks_limit", 0),
    ("mode_switch_node", "switch.stale_after_s", -0.01),
)

#: Cases through a node's real command line: (module, override, field named).
CLI_CASES = (
    ("refuel_sim_node.node", "fdm_substeps:=0", "fdm_substeps"),
    ("refuel_ampc_node.node", "np_steps:=0", "np_steps"),
    ("refuel_ampc_node.node", "dt_s:=.nan", "dt_s"),
    ("refuel_mission.mode_switch_node", "switch.failed_ticks_limit:=0",
     "switch.failed_ticks_limit"),
)


def _leaves(cls: type, prefix: str = "") -> Iterator[tuple[str, Any, dataclasses.Field[Any]]]:
    """(dotted name, type hint, field) of every non-group field of dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint) and isinstance(hint, type):
            yield from _leaves(hint, f"{prefix}{f.name}.")
        else:
            yield f"{prefix}{f.name}", hint, f


def _is_float(hint: Any) -> bool:
    args = typing.get_args(hint)
    return hint is float or (bool(args) and all(a in (float, Ellipsis) for a in args))


def _mutations(hint: Any, f: dataclasses.Field[Any]) -> Iterator[tuple[str, Any]]:
    """(kind, value) mutations of one field that must be refused."""
    allow_non_finite = bool(f.metadata.get("allow_non_finite", False))
    if _is_float(hint) and not allow_non_finite:
        yield "nan", math.nan if hint is float else [math.nan]
    if hint is not str and hint != (str | None):
        yield "wrong_type", WRONG_TYPE
    low, high = f.metadata.get("low"), f.metadata.get("high")
    scalar = hint in (int, float)
    if low is not None and scalar:
        yield "below_low", low - 1
    if high is not None and scalar:
        yield "above_high", high + 1


def _names(exc: ParameterError, field: str) -> bool:
    return exc.name == field or exc.name.startswith((field + "[", field + "."))


def _refused(node: NodeConfig, field: str, value: Any) -> str | None:
    """None when loading ``field = value`` raises a ParameterError naming ``field``, else why
    not."""
    try:
        load_params(node.cls, node.node_name, values={field: value})
    except ParameterError as exc:
        return None if _names(exc, field) else f"refused naming {exc.name!r}"
    except Exception as exc:  # noqa: BLE001 - anything else is the failure being looked for
        return f"raised {type(exc).__name__}: {exc}"
    return "accepted"


def _cli_case(module: str, override: str, field: str, env: dict[str, str]) -> str | None:
    proc = subprocess.run(
        [sys.executable, "-m", module, "--ros-args", "-p", override],
        capture_output=True, text=True, timeout=CLI_TIMEOUT_S, env=env, check=False,
    )
    if proc.returncode != EXIT_USAGE:
        return f"exit {proc.returncode}"
    if field not in proc.stderr:
        return f"message does not name {field!r}: {proc.stderr.strip()[-200:]}"
    return None


def run_suite(profile: Profile, seed_base: int, cli: bool = True) -> SuiteResult:
    """Suite 10 (deterministic); ``cli`` False skips the node command lines."""
    del profile, seed_base
    start = time.perf_counter()
    result = SuiteResult("configuration")
    cases = 0
    per_node: dict[str, dict[str, Any]] = {}
    for node in NODES:
        refused = 0
        if node.package is not None:
            path: Path = node_config_file(node.package, node.node_name)
            # What a launch adds to the shipped file: the scenario, where the node has one.
            launch = ({"scenario_file": str(embedded_scenario_path(DEFAULT_SCENARIO))}
                      if "scenario_file" in {f.name for f in dataclasses.fields(node.cls)}
                      else None)
            try:
                load_params(node.cls, node.node_name, params_file=path, require_section=True,
                            values=launch)
            except (ParameterError, ValueError) as exc:
                result.failures.append(f"{node.label}: shipped {path.name} refused: {exc}")
        mutations = [(name, kind, value) for name, hint, f in _leaves(node.cls)
                     for kind, value in _mutations(hint, f)]
        mutations.append((UNKNOWN_KEY, "unknown_key", 1))
        mutations.extend((name, "targeted", value) for label, name, value in TARGETED
                         if label == node.label)
        required = [name for name, _, f in _leaves(node.cls)
                    if f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING]
        for name, kind, value in mutations:
            cases += 1
            why = _refused(node, name, value)
            if why is None:
                refused += 1
            else:
                result.failures.append(f"{node.label}: {name} = {value!r} ({kind}) {why}")
        per_node[node.label] = {"cases": len(mutations), "refused_by_name": refused,
                                "required_fields": required,
                                "shipped_yaml": node.package is not None}
    cli_results: dict[str, str] = {}
    if cli:
        env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
        for module, override, field in CLI_CASES:
            cases += 1
            why = _cli_case(module, override, field, env)
            cli_results[f"{module} {override}"] = why or "exit 2, names the field"
            if why is not None:
                result.failures.append(f"{module} -p {override}: {why}")
    result.trials = cases
    result.figures = {"nodes": per_node, "cli": cli_results}
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
