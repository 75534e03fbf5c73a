"""``refuel mission [SCENARIO] [--seed N] [--controller NAME] [-p name:=value ...] [--json]``.

The main job: with no arguments it flies the embedded ``full`` scenario, the whole mission of
the paper (§5): the SAC rendezvous from the observation area (50 m behind and 10 m below the
drogue), the mode switch's handover at 10 m, the AMPC docking and the contact, in the paper's
world (tanker wake, Dryden turbulence sigma_w = 3.0 m/s, bow wave off). ``refuel mission
default`` flies the docking phase alone from the 10 m handover point in the same world.

``--controller`` takes any name of :func:`refuel_mission.registry.available_controllers` (the
built-ins and the installed ``refuel.controllers`` entry points) or ``package.module:callable``;
a plug-in flies in the generic ``controller_node`` and publishes ``/<its name>/actuator_cmd``.
A controller that cannot be built is a usage error (exit status 2) naming it.

Flies one run through the node graph (separate processes over DDS, lockstep), records it into
``--out`` (default ``bags/<scenario>_seed<seed>_<UTC>``; an existing non-empty folder is a usage
error), then evaluates the bag and prints the docking metrics (DESIGN §5), taken over the
docking phase; the summary is also written as ``summary.json`` inside the bag folder: the object
of :func:`refuel_evaluation.metrics.run_summary` (``success`` by our rule and
``success_paper_rule`` by the paper's, the closure speed success is judged on,
``closure_normal_mps``, along the capture plane's normal, beside ``closure_tanker_x_mps``, the
windowed and the full-phase RMSE, ...) plus the run's identity (``scenario``, ``seed``,
``controller``, ``controller_name``), ``outcome`` and ``rejected_inputs``. Non-finite numbers
are null.

``--json`` prints that same object as one line on stdout; everything meant for a person (the
start line, the metrics text, the nodes' prefixed output) goes to stderr instead.

A run stopped by SIGINT/SIGTERM is no docking result: the summary says ``"interrupted": true``
and the time reached, and the command exits 130/143. A stall (no new lockstep step within
``--stall-timeout-s``) exits 4 naming the nodes that have not answered, a node that died 3
(docs/exit-statuses.md); the bag is closed either way and its summary (printed too with
``--json``) says what happened.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from refuel_bringup.cli_errors import (
    EXIT_DOMAIN_BUSY,
    EXIT_FAILURE,
    EXIT_NODE_DIED,
    EXIT_STALLED,
    EXIT_USAGE,
    CliError,
)

if TYPE_CHECKING:
    from refuel_bringup.orchestration.launch_file import LaunchDescription
    from refuel_bringup.orchestration.process_manager import ProcessManager

#: The mode switch's node and its parameter naming the docking controller's command source.
MODE_SWITCH_NODE = "mode_switch_node"
SWITCH_DOCKING_PARAMETER = "switch.docking_controller"
#: The recorder's node and its parameter naming the bag folder.
RECORDER_NODE = "recorder_node"
RECORDER_OUTPUT_PARAMETER = "output"
#: The scenario ``refuel mission`` flies without arguments: the whole mission.
DEFAULT_SCENARIO = "full"
#: ``outcome`` of summary.json for each exit status of the launch (0: the run flew to its end).
_OUTCOMES = {
    0: "completed",
    EXIT_STALLED: "stalled",
    EXIT_NODE_DIED: "node_died",
    EXIT_DOMAIN_BUSY: "domain_busy",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help="embedded scenario name or YAML path (default: full, the whole mission: SAC "
        "rendezvous from the observation area, handover at 10 m, AMPC docking; default: the "
        "docking phase alone from the 10 m handover point)",
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="run seed (start offsets, turbulence)"
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the summary (summary.json's object) as one JSON line on stdout; the text "
        "for a person and the nodes' output go to stderr",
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
    add_graph_arguments(parser)


def add_graph_arguments(parser: argparse.ArgumentParser) -> None:
    """``--out`` and ``--stall-timeout-s`` (``refuel mission`` and ``refuel launch``)."""
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="bag folder to record into (must not exist or be empty; default "
        "bags/<scenario>_seed<seed>_<UTC>)",
    )
    parser.add_argument(
        "--realtime",
        action="store_true",
        help="pace the sim to the wall clock instead of lockstep (a command that is late is not "
        "waited for; the mode switch judges staleness in wall time): for a ROS 2 stack or "
        "hardware in the loop",
    )
    parser.add_argument(
        "--stall-timeout-s",
        type=float,
        default=None,
        metavar="S",
        help="end the run as stalled after this long without a new lockstep step [s] "
        "(default: the launch description's, 20 s)",
    )


def prepare_out(out: Path) -> Path:
    """``out`` made ready for the recorder (which creates the folder): a usage error when it
    exists as a file or a non-empty folder; an empty folder is removed."""
    if out.is_dir():
        if any(out.iterdir()):
            raise CliError(f"--out {out}: folder exists and is not empty", EXIT_USAGE)
        out.rmdir()
    elif out.exists():
        raise CliError(f"--out {out}: exists and is not a folder", EXIT_USAGE)
    return out


def with_graph_options(
    description: LaunchDescription,
    out: Path | None,
    stall_timeout_s: float | None,
    realtime: bool = False,
) -> LaunchDescription:
    """``description`` recording into ``out`` (every recorder node; a usage error when none
    records), with ``stall_timeout_s`` [s] (> 0) and, with ``realtime``, paced to the wall
    clock (:func:`refuel_bringup.scenario.realtime_launch`); None/False leave each unchanged."""
    if realtime:
        from refuel_bringup.orchestration import LaunchError
        from refuel_bringup.scenario import realtime_launch

        try:
            description = realtime_launch(description)
        except LaunchError as exc:
            raise CliError(str(exc), EXIT_USAGE) from None
    if stall_timeout_s is not None:
        if not (math.isfinite(stall_timeout_s) and stall_timeout_s > 0):
            raise CliError("--stall-timeout-s must be > 0", EXIT_USAGE)
        description = replace(description, stall_timeout_s=stall_timeout_s)
    if out is None:
        return description
    recorders = [n for n in description.nodes if n.name == RECORDER_NODE or n.stops_last]
    if not recorders:
        raise CliError("--out: this launch has no recorder node", EXIT_USAGE)
    if len(recorders) > 1:
        raise CliError("--out: this launch has several recorder nodes", EXIT_USAGE)
    prepare_out(out)
    nodes = tuple(
        replace(
            node,
            parameters=(
                *((k, v) for k, v in node.parameters if k != RECORDER_OUTPUT_PARAMETER),
                (RECORDER_OUTPUT_PARAMETER, str(out)),
            ),
        )
        if node in recorders
        else node
        for node in description.nodes
    )
    return replace(description, nodes=nodes)


def run(args: argparse.Namespace) -> int:
    from refuel_core.params import ParameterError, dump_yaml
    from refuel_core.scenarios import load_scenario
    from refuel_evaluation.metrics import (
        compute_metrics,
        format_metrics,
        rejections_from_bag,
        run_summary,
        trace_from_bag,
    )
    from refuel_evaluation.plots import plot_mission_bag, plot_run
    from refuel_mission.registry import ControllerError, docking_source

    from refuel_bringup.orchestration import LaunchError, ProcessManager
    from refuel_bringup.scenario import launch_description_from

    text: TextIO = sys.stderr if args.json else sys.stdout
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
        resolved.write_text(dump_yaml({"scenario": {"ros__parameters": _plain(scenario)}}))
        try:
            description = launch_description_from(resolved, {"scenario": {}})
        except LaunchError as exc:
            raise CliError(str(exc), EXIT_USAGE) from None
        assert description is not None
        description = _switch_listens_to(description, source)
        description = with_graph_options(
            description, args.out, args.stall_timeout_s, args.realtime
        )
        recorder = next(n for n in description.nodes if n.name == RECORDER_NODE)
        bag = Path(dict(recorder.parameters)[RECORDER_OUTPUT_PARAMETER])
        print(
            f"refuel mission: scenario {scenario.name} ({scenario.phase.value} phase), "
            f"seed {scenario.seed}, docking controller {scenario.docking_controller} "
            f"(/{source}/actuator_cmd), recording to {bag}",
            file=text,
            flush=True,
        )
        with ProcessManager(description, stdout=text) as manager:
            status = manager.run()
    identity = {
        "scenario": scenario.name,
        "phase": scenario.phase.value,
        "seed": scenario.seed,
        "controller": scenario.docking_controller,
        "controller_name": source,
    }
    if status != 0:
        return _not_flown_to_the_end(bag, status, manager, identity, args.json, text)
    trace = trace_from_bag(bag, scenario.tanker_track_rad)
    metrics = compute_metrics(trace)
    closure_normal = closure_normal_from_bag(bag) if metrics.crossed else math.nan
    print(_with_both_closures(format_metrics(metrics), metrics.crossed, closure_normal), file=text)
    title = f"{scenario.name} seed {scenario.seed} {scenario.docking_controller}"
    plot = plot_run(trace, metrics, bag / "run.png", title)
    approach, timeline = plot_mission_bag(bag, title, scenario)
    rejections = rejections_from_bag(bag)
    print(_format_rejections(rejections), file=text)
    summary = {
        **identity,
        "outcome": "completed",
        **run_summary(metrics, closure_normal, str(bag), interrupted=False),
        "rejected_inputs": rejections,
    }
    _write_summary(bag, summary)
    print(f"bag: {bag}  (refuel bag info {bag}); plots: {plot}, {approach.name}, "
          f"{timeline.name}", file=text, flush=True)
    if args.json:
        print(json.dumps(_json_safe(summary)), flush=True)
    return 0


def _format_rejections(rejections: dict[str, dict[str, int]]) -> str:
    """One line: the inputs every node refused (their /diagnostics reports), by cause."""
    total = sum(counts.get("total", 0) for counts in rejections.values())
    if not total:
        return "rejected inputs:     none"
    parts = []
    for node, counts in sorted(rejections.items()):
        causes = ", ".join(f"{cause} {n}" for cause, n in counts.items()
                           if cause != "total" and n)
        if causes:
            parts.append(f"{node}: {causes}")
    return f"rejected inputs:     {total} ({'; '.join(parts)})"


def _write_summary(bag: Path, summary: dict[str, Any]) -> None:
    """``summary.json`` in the bag folder (non-finite numbers as null)."""
    (bag / "summary.json").write_text(json.dumps(_json_safe(summary), indent=2))


def _not_flown_to_the_end(
    bag: Path,
    status: int,
    manager: ProcessManager,
    identity: dict[str, Any],
    as_json: bool = False,
    text: TextIO = sys.stdout,
) -> int:
    """An interrupted (returns ``status``, 130/143) or failed run (raises CliError with
    ``status``): a summary that says so, never a docking result (with ``as_json``, also printed
    as one JSON line on stdout; the text goes to ``text``)."""
    reached = _time_reached_s(bag)
    interrupted = manager.interrupt_signal is not None
    summary: dict[str, Any] = {
        **identity,
        "interrupted": interrupted,
        "t_reached_s": reached,
        "bag": str(bag) if bag.is_dir() else None,
    }
    if interrupted:
        assert manager.interrupt_signal is not None
        name = signal.Signals(manager.interrupt_signal).name
        summary.update(outcome="interrupted", signal=name)
    else:
        summary.update(outcome=_OUTCOMES.get(status, "failed"), failures=list(manager.failures))
    if bag.is_dir():
        _write_summary(bag, summary)
    if as_json:
        print(json.dumps(_json_safe(summary)), flush=True)
    when = "before the run started" if reached is None else f"at t = {reached:.2f} s"
    if interrupted:
        print(f"interrupted {when} ({summary['signal']}): no docking result", file=text,
              flush=True)
        if bag.is_dir():
            print(f"bag (up to the stop): {bag}  (refuel bag info {bag})", file=text,
                  flush=True)
        return status
    where = f"; bag (up to the failure): {bag}" if bag.is_dir() else ""
    raise CliError(
        f"the node graph failed {when} (exit status {status}): "
        f"{'; '.join(manager.failures) or 'see the log above'}{where}",
        status if status in (EXIT_STALLED, EXIT_NODE_DIED, EXIT_DOMAIN_BUSY) else EXIT_FAILURE,
    )


def _time_reached_s(bag: Path) -> float | None:
    """Sim time of the last state recorded in ``bag`` [s]; None when it holds none."""
    from refuel_evaluation.metrics import trace_from_bag
    from refuel_recording.bag_reader import BagError

    if not bag.is_dir():
        return None
    try:
        return float(trace_from_bag(bag).t_s[-1])
    except (BagError, ValueError, OSError):
        return None


def _with_both_closures(text: str, crossed: bool, closure_normal_mps: float) -> str:
    """format_metrics' text with its terminal-miss line naming both closure speeds."""
    if not crossed:
        return text
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("terminal miss:"):
            lines[i] = line.replace(" at closure ", " at closure along tanker X ")
            lines.insert(
                i + 1,
                f"closure (judged):     {closure_normal_mps:.2f} m/s along the capture plane's "
                "normal (the drogue axis)",
            )
            break
    return "\n".join(lines)


def closure_normal_from_bag(bag: Path) -> float:
    """Closure speed [m/s] of the first crossing recorded in ``bag`` along the capture plane's
    normal: :func:`refuel_evaluation.metrics.closure_normal_from_bag` (NaN when the bag lacks
    what it needs)."""
    from refuel_evaluation.metrics import closure_normal_from_bag as from_bag

    return from_bag(bag)


def _json_safe(value: Any) -> Any:
    """:func:`refuel_evaluation.metrics.json_safe` (non-finite numbers as None)."""
    from refuel_evaluation.metrics import json_safe

    return json_safe(value)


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
