"""``refuel node list [--all]``: nodes announced on ``ros_discovery_info`` (``ros2 node list``)."""

from __future__ import annotations

import argparse
import math

from refuel_bringup.cli_errors import EXIT_USAGE, CliError
from refuel_bringup.commands.graph_tools import cli_node, settled_graph

#: Default discovery window [s].
DEFAULT_SPIN_TIME_S = 2.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="node_command", metavar="ACTION", required=True)
    lst = sub.add_parser("list", help="fully qualified names of the nodes in the graph")
    lst.add_argument("-a", "--all", action="store_true", help="include hidden nodes (_name)")
    lst.add_argument("-c", "--count-nodes", action="store_true", help="print only the count")
    lst.add_argument("--spin-time-s", type=float, default=DEFAULT_SPIN_TIME_S,
                     help="longest discovery window [s]")


def _hidden(fq_name: str) -> bool:
    return fq_name.rsplit("/", 1)[-1].startswith("_")


def run(args: argparse.Namespace) -> int:
    if args.node_command != "list":
        raise CliError(f"unknown node action {args.node_command!r}", EXIT_USAGE)
    if not (math.isfinite(args.spin_time_s) and args.spin_time_s > 0):
        raise CliError("--spin-time-s must be > 0", EXIT_USAGE)
    with cli_node("node") as node:
        names = settled_graph(node, args.spin_time_s).node_names()
    shown = [n for n in names if args.all or not _hidden(n)]
    if args.count_nodes:
        print(len(shown))
    else:
        for name in shown:
            print(name)
    return 0
