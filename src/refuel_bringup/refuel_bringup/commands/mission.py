"""``refuel mission [SCENARIO] [--seed N] [--controller NAME] [-p name:=value ...]``.

``--controller`` takes any name of :func:`refuel_mission.registry.available_controllers` (the
built-ins and the installed ``refuel.controllers`` entry points) or ``package.module:callable``;
a plug-in flies in the generic ``controller_node`` and publishes ``/<its name>/actuator_cmd``.
A controller that cannot be built is a usage error (exit status 2) naming it.

Flies one docking run through the node graph (separate processes over DDS, lockstep), records
it into ``bags/``, then evaluates the bag and prints the docking metrics (DESIGN §5); the summary
is also written as ``summary.json`` inside the bag folder.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from refuel_bringup.cli_errors import EXIT_FAILURE, EXIT_USAGE, CliError

if TYPE_CHECKING:
    from refuel_bringup.orchestration.launch_file import LaunchDescription

#: The mode switch's node and its parameter naming the docking controller's command source.
MODE_SWITCH_NODE = "mode_switch_node"
SWITCH_DOCKING_PARAMETER = "switch.docking_controller"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario", nargs="?", default="default", help="embedded scenario name or YAML path"
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="run seed (start offsets, turbulence)"
    )
    parser.add_argument(
        "--controller",
        default=None,
        metavar="NAME_OR_MODULE:CALLABLE",
        help="docking controller: ampc, pid, fuzzy_pid, ndi, an installed refuel.controllers "
        "entry point, or package.module:callable",
    )
    parser.add_argument(
        "-p",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="scenario parameter override, e.g. -p time_limit_s:=30",
    )


def run(args: argparse.Namespace) -> int:
    from refuel_core.params import ParameterError
    from refuel_core.scenarios import load_scenario
    from refuel_evaluation.metrics import compute_metrics, format_metrics, trace_from_bag
    from refuel_evaluation.plots import plot_run
    from refuel_mission.registry import ControllerError, docking_source

    from refuel_bringup.orchestration import LaunchError, ProcessManager
    from refuel_bringup.scenario import launch_description_from

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed:={args.seed}")
    if args.controller is not None:
        overrides.append(f"docking_controller:={args.controller}")
    try:
        scenario = load_scenario(args.scenario, tuple(overrides))
    except (ParameterError, ValueError) as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    try:
        source = docking_source(scenario.docking_controller, scenario)
    except ControllerError as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    with tempfile.TemporaryDirectory(prefix="refuel_mission_") as tmp:
        resolved = Path(tmp) / f"{scenario.name}.yaml"
        resolved.write_text(yaml.safe_dump({"scenario": {"ros__parameters": _plain(scenario)}}))
        try:
            description = launch_description_from(resolved, {"scenario": {}})
        except LaunchError as exc:
            raise CliError(str(exc), EXIT_USAGE) from None
        assert description is not None
        description = _switch_listens_to(description, source)
        recorder = next(n for n in description.nodes if n.name == "recorder_node")
        bag = Path(dict(recorder.parameters)["output"])
        print(
            f"refuel mission: scenario {scenario.name}, seed {scenario.seed}, "
            f"docking controller {scenario.docking_controller} (/{source}/actuator_cmd), "
            f"recording to {bag}",
            flush=True,
        )
        with ProcessManager(description) as manager:
            status = manager.run()
    if status != 0:
        raise CliError(
            f"the node graph failed (exit status {status}); see the log above", EXIT_FAILURE
        )
    trace = trace_from_bag(bag, scenario.tanker_track_rad)
    metrics = compute_metrics(trace)
    print(format_metrics(metrics))
    plot = plot_run(
        trace,
        metrics,
        bag / "run.png",
        f"{scenario.name} seed {scenario.seed} {scenario.docking_controller}",
    )
    summary = {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in metrics.as_dict().items()
    }
    (bag / "summary.json").write_text(
        json.dumps(
            {
                "scenario": scenario.name,
                "seed": scenario.seed,
                "controller": scenario.docking_controller,
                "controller_name": source,
                **summary,
            },
            indent=2,
        )
    )
    print(f"bag: {bag}  (refuel bag info {bag}); plot: {plot}")
    return 0


def _switch_listens_to(description: LaunchDescription, source: str) -> LaunchDescription:
    """``description`` with mode_switch_node waiting for the docking commands of ``source`` (a
    plug-in's ``name``, which differs from a ``module:callable`` spec); unchanged when the
    launch already says so."""
    nodes = tuple(
        replace(
            node,
            parameters=tuple(
                (key, source if key == SWITCH_DOCKING_PARAMETER else value)
                for key, value in node.parameters
            ),
        )
        if node.name == MODE_SWITCH_NODE
        else node
        for node in description.nodes
    )
    return replace(description, nodes=nodes)


def _plain(obj: object) -> object:
    """A dataclass tree as YAML-safe plain values (Enums by value, tuples as lists)."""
    import dataclasses
    import enum

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, tuple | list):
        return [_plain(v) for v in obj]
    return obj
