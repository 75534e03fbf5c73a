"""The ROS-independent half of the ROS 2 launch files (``launch/mission.launch.py``).

``ros2 launch`` runs a launch file in the ROS interpreter, which cannot import refuel's
dependencies (cyclonedds, numpy 2, ...). The launch file therefore runs this module with the
refuel interpreter (``python -m refuel_bringup.ros2_launch SCENARIO ...``, the ``python:=``
launch argument, else ``$REFUEL_PYTHON``), which prints the processes to start as one JSON
object (:func:`main`), and only turns them into ``ExecuteProcess`` actions: every node runs
with the refuel interpreter, exactly as ``refuel mission`` starts it.

:func:`mission_description` resolves a scenario the way ``refuel mission`` does (the embedded
scenario or a YAML path, ``seed``/``docking_controller`` overrides, the resolved scenario
written to a YAML file the nodes read, the mode switch listening to the docking controller's
commands, real time and ``out`` applied by :func:`refuel_bringup.commands.mission.
with_graph_options`), and :func:`process_commands` lists what to start, the start gate
(:mod:`refuel_bringup.start_gate`) last: under ``ros2 launch`` there is no refuel process
manager to say go to the sim, which holds step 0 until ``/refuel/start`` names its run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

from refuel_core.params import ParameterError, dump_yaml
from refuel_core.scenarios import load_scenario
from refuel_core.threads import SINGLE_THREAD_ENV
from refuel_mission.registry import ControllerError, docking_source

from refuel_bringup.cli_errors import CliError
from refuel_bringup.commands.mission import (
    RECORDER_NODE,
    _plain,
    _switch_listens_to,
    with_graph_options,
)
from refuel_bringup.orchestration.launch_file import LaunchDescription, LaunchError
from refuel_bringup.orchestration.process_manager import launch_run_id
from refuel_bringup.scenario import launch_description_from

#: Module of the start gate process (waits for the graph, then says go to the sim).
START_GATE_MODULE = "refuel_bringup.start_gate"
#: Process name of the start gate in the launch.
START_GATE_NAME = "start_gate"
#: Environment every process gets, as the process manager gives it: unbuffered output, so that
#: the lines of the nodes interleave in time order.
UNBUFFERED_ENV = (("PYTHONUNBUFFERED", "1"),)
#: Exit status of :func:`main` for an argument that cannot be used.
USAGE_STATUS = 2
#: Launch argument values read as true (launch's own ``IfCondition`` accepts these).
TRUE_WORDS = frozenset({"true", "1", "yes", "on"})
#: Launch argument values read as false.
FALSE_WORDS = frozenset({"false", "0", "no", "off"})


class Ros2LaunchError(ValueError):
    """A launch argument that cannot be used (the message names it)."""


@dataclass(frozen=True)
class ProcessCommand:
    """One process of a ROS 2 launch: its name, argv, extra environment, and whether its exit
    ends the launch."""

    name: str
    cmd: tuple[str, ...]
    env: tuple[tuple[str, str], ...] = ()
    required: bool = False


def launch_flag(name: str, text: str) -> bool:
    """A boolean launch argument (``true``/``false``, ``1``/``0``, ...; case-insensitive)."""
    word = text.strip().lower()
    if word in TRUE_WORDS:
        return True
    if word in FALSE_WORDS:
        return False
    raise Ros2LaunchError(f"{name}:={text}: expected true or false")


def scenario_overrides(seed: str = "", controller: str = "") -> tuple[str, ...]:
    """The scenario overrides of ``seed:=`` and ``controller:=`` (empty: the scenario's own),
    as ``refuel mission --seed --controller`` makes them."""
    overrides = []
    if seed:
        try:
            int(seed)
        except ValueError:
            raise Ros2LaunchError(f"seed:={seed}: expected an integer") from None
        overrides.append(f"seed:={seed}")
    if controller:
        overrides.append(f"docking_controller:={controller}")
    return tuple(overrides)


def mission_description(
    scenario_name: str,
    folder: Path,
    overrides: Sequence[str] = (),
    realtime: bool = False,
    record: bool = True,
    out: Path | None = None,
) -> LaunchDescription:
    """The launch description ``refuel mission SCENARIO`` flies, its resolved scenario written
    into ``folder`` (which must outlive the run: the nodes read it when they start). Without
    ``record`` the recorder is left out. Ros2LaunchError names what cannot be used."""
    try:
        scenario = load_scenario(scenario_name, tuple(overrides))
        source = docking_source(scenario.docking_controller, scenario)
    except (ParameterError, ControllerError, ValueError) as exc:
        raise Ros2LaunchError(str(exc)) from None
    resolved = folder / f"{scenario.name}.yaml"
    resolved.write_text(dump_yaml({"scenario": {"ros__parameters": _plain(scenario)}}))
    try:
        description = launch_description_from(resolved, {"scenario": {}})
    except LaunchError as exc:
        raise Ros2LaunchError(str(exc)) from None
    assert description is not None
    description = _switch_listens_to(description, source)
    description = with_graph_options(description, out if record else None, None, realtime)
    if not record:
        nodes = tuple(n for n in description.nodes if n.name != RECORDER_NODE)
        description = replace(description, nodes=nodes)
    return description


def recorder_name(description: LaunchDescription) -> str | None:
    """Fully qualified name of the launch's recorder node (None when it records nothing)."""
    for node in description.nodes:
        if node.name == RECORDER_NODE or node.stops_last:
            return f"/{node.name}"
    return None


def start_gate_command(description: LaunchDescription, python: str) -> tuple[str, ...] | None:
    """argv of the start gate for ``description`` (None when its nodes carry no run identity,
    so that no sim waits for a go)."""
    run_id = launch_run_id(description)
    if run_id is None:
        return None
    cmd = [python, "-m", START_GATE_MODULE, "--run-id", str(run_id)]
    cmd += ["--timeout-s", repr(description.ready_timeout_s)]
    for node in description.nodes:
        if node.ros_node:
            cmd += ["--node", f"/{node.name}"]
    recorder = recorder_name(description)
    if recorder is not None:
        cmd += ["--recorder", recorder]
    for topic in description.wait_for_topics or ():
        cmd += ["--topic", topic]
    return tuple(cmd)


def base_environment(description: LaunchDescription) -> tuple[tuple[str, str], ...]:
    """The variables the process manager adds to every process of ``description``: one math
    thread per process where the environment sets none (refuel_core.threads), the launch's
    ``env``, unbuffered output."""
    threads = tuple((k, v) for k, v in SINGLE_THREAD_ENV.items() if k not in os.environ)
    return (*threads, *description.env, *UNBUFFERED_ENV)


def process_commands(description: LaunchDescription, python: str) -> list[ProcessCommand]:
    """What ``ros2 launch`` starts: every node of ``description`` as ``refuel mission`` starts it
    (``NodeSpec.command(python)``, the process manager's environment and the node's ``env``),
    then the start gate."""
    base = base_environment(description)
    commands = [
        ProcessCommand(
            name=spec.name,
            cmd=tuple(spec.command(python)),
            env=(*base, *spec.env),
            required=spec.required,
        )
        for spec in description.nodes
    ]
    gate = start_gate_command(description, python)
    if gate is not None:
        commands.append(ProcessCommand(name=START_GATE_NAME, cmd=gate, env=base))
    return commands


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m refuel_bringup.ros2_launch",
        description="print the processes of a mission graph for ros2 launch, as JSON",
    )
    parser.add_argument("scenario", help="embedded scenario name or scenario YAML path")
    parser.add_argument("--seed", default="", help="run seed (empty: the scenario's)")
    parser.add_argument("--controller", default="", help="docking controller (empty: scenario's)")
    parser.add_argument("--realtime", default="false", help="true: pace the sim to the wall clock")
    parser.add_argument("--record", default="true", help="false: no recorder")
    parser.add_argument("--out", default="", help="bag folder (empty: the default)")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Print ``{"folder": ..., "processes": [{name, cmd, env, required}, ...]}`` on stdout (the
    nodes run with this interpreter; ``folder`` holds the resolved scenario); a usage problem
    goes to stderr with exit status 2."""
    args = _parser().parse_args(argv)
    try:
        overrides = scenario_overrides(args.seed, args.controller)
        realtime = launch_flag("realtime", args.realtime)
        record = launch_flag("record", args.record)
        folder = Path(tempfile.mkdtemp(prefix="refuel_mission_"))
        description = mission_description(
            args.scenario, folder, overrides, realtime, record, Path(args.out) if args.out else None
        )
    except (Ros2LaunchError, LaunchError, CliError) as exc:
        print(f"refuel_bringup.ros2_launch: {exc}", file=sys.stderr)
        return USAGE_STATUS
    processes = [asdict(p) for p in process_commands(description, sys.executable)]
    print(json.dumps({"folder": str(folder), "processes": processes}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
