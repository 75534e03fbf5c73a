"""``refuel launch FILE [--duration-s S] [--ready-timeout-s S] [--print]``."""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex

from refuel_bringup.cli_errors import EXIT_USAGE, CliError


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
        for node in description.nodes:
            print(f"{node.name}: {shlex.join(node.command())}")
        return 0
    with ProcessManager(description) as manager:
        return manager.run(duration_s=args.duration_s)
