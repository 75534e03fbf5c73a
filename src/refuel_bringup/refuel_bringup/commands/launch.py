"""``refuel launch FILE [--duration-s S] [--ready-timeout-s S] [--out DIR] [--stall-timeout-s S]
[--print]``.

``--out`` is the bag folder of the launch's recorder (an existing non-empty folder is a usage
error). The exit status is the process manager's (docs/exit-statuses.md): 0, 1, 3 a node died,
4 a lockstep stall, 130/143 interrupted by SIGINT/SIGTERM.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex

from refuel_bringup.cli_errors import EXIT_USAGE, CliError
from refuel_bringup.commands.mission import add_graph_arguments, with_graph_options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="launch YAML (a 'launch:' map) or scenario YAML")
    parser.add_argument(
        "--duration-s", type=float, default=None, help="stop everything after this long [s]"
    )
    parser.add_argument(
        "--ready-timeout-s",
        type=float,
        default=None,
        help="override the launch file's ready_timeout_s [s]",
    )
    parser.add_argument(
        "--print", action="store_true", help="print the node command lines and exit"
    )
    add_graph_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from refuel_bringup.orchestration import LaunchError, ProcessManager, load
    from refuel_bringup.scenario import launch_description_from

    for label, value in (("--duration-s", args.duration_s), ("--ready-timeout-s",
                                                             args.ready_timeout_s)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise CliError(f"{label} must be > 0", EXIT_USAGE)
    try:
        description = load(args.file, resolvers=(launch_description_from,))
        if args.ready_timeout_s is not None:
            description = dataclasses.replace(description, ready_timeout_s=args.ready_timeout_s)
    except LaunchError as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    if args.print:
        description = with_graph_options(description, None, args.stall_timeout_s, args.realtime)
        for node in description.nodes:
            print(f"{node.name}: {shlex.join(node.command())}")
        return 0
    description = with_graph_options(
        description, args.out, args.stall_timeout_s, args.realtime
    )
    with ProcessManager(description) as manager:
        return manager.run(duration_s=args.duration_s)
