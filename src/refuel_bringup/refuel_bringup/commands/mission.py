"""``refuel mission [SCENARIO] [--seed N] [--controller NAME] [-p name:=value ...]``.

Flies one docking run through the node graph (separate processes over DDS, lockstep), records
it into ``bags/``, then evaluates the bag and prints the docking metrics (DESIGN §5); the summary
is also written as ``summary.json`` inside the bag folder.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path

import yaml

from refuel_bringup.cli import EXIT_FAILURE, EXIT_USAGE, CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario", nargs="?", default="default", help="embedded scenario name or YAML path"
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="run seed (start offsets, turbulence)"
    )
    parser.add_argument(
        "--controller", default=None, help="docking controller (ampc, pid, fuzzy_pid, ndi)"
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

    from refuel_evaluation.metrics import compute_metrics, format_metrics, trace_from_bag
    from refuel_bringup.orchestration import LaunchError, ProcessManager
    from refuel_evaluation.plots import plot_run
    from refuel_bringup.scenario import launch_description_from
    from refuel_core.scenarios import load_scenario

    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"seed:={args.seed}")
    if args.controller is not None:
        overrides.append(f"docking_controller:={args.controller}")
    try:
        scenario = load_scenario(args.scenario, tuple(overrides))
    except (ParameterError, ValueError) as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    with tempfile.TemporaryDirectory(prefix="refuel_mission_") as tmp:
        resolved = Path(tmp) / f"{scenario.name}.yaml"
        resolved.write_text(yaml.safe_dump({"scenario": {"ros__parameters": _plain(scenario)}}))
        try:
            description = launch_description_from(resolved, {"scenario": {}})
        except LaunchError as exc:
            raise CliError(str(exc), EXIT_USAGE) from None
        assert description is not None
        recorder = next(n for n in description.nodes if n.name == "recorder_node")
        bag = Path(dict(recorder.parameters)["output"])
        print(
            f"refuel mission: scenario {scenario.name}, seed {scenario.seed}, "
            f"docking controller {scenario.docking_controller}, recording to {bag}",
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
                **summary,
            },
            indent=2,
        )
    )
    print(f"bag: {bag}  (refuel bag info {bag}); plot: {plot}")
    return 0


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
