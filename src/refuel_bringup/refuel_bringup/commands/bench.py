"""``refuel bench [--json] [--quick] [--only MODULE ...]``: JSON to stdout, progress to stderr;
the machine's load at the start and the end comes with the figures."""

from __future__ import annotations

import argparse
import json
import sys

from refuel_bringup.bench import (
    BENCHMARK_MODULES,
    BenchStatus,
    collect,
    format_table,
    machine_load,
    merged_metrics,
)
from refuel_bringup.cli_errors import EXIT_FAILURE, EXIT_USAGE, CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print {metric: value} JSON on stdout")
    parser.add_argument("--quick", action="store_true", help="short runs (seconds, for CI)")
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="MODULE",
        help=f"run only these modules (known: {', '.join(BENCHMARK_MODULES)})",
    )


def run(args: argparse.Namespace) -> int:
    modules = list(BENCHMARK_MODULES)
    if args.only:
        unknown = [m for m in args.only if m not in BENCHMARK_MODULES]
        if unknown:
            raise CliError(f"unknown benchmark modules {unknown}", EXIT_USAGE)
        modules = [m for m in modules if m in args.only]
    load = machine_load("start")
    outcomes = collect(args.quick, modules, progress=sys.stderr)
    load.update(machine_load("end"))
    if args.json:
        print(json.dumps({**merged_metrics(outcomes), **load}, indent=2, sort_keys=True))
    else:
        print(format_table(outcomes))
        print("machine:")
        print("\n".join(f"  {name}  {value:.3g}" for name, value in sorted(load.items())))
    failed = [o for o in outcomes if o.status is BenchStatus.FAILED]
    for o in failed:
        print(f"refuel bench: error: {o.module}: {o.error}", file=sys.stderr)
    return EXIT_FAILURE if failed else 0
