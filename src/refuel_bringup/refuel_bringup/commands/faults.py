"""``refuel faults [--profile quick|full] [--only SUITE ...] [--seed-base N] [--json]``.

Runs issue 18's fault-injection suites in process (:mod:`refuel_evaluation.faults`) and prints
one report: JSON on stdout with ``--json``, else one line per suite; progress goes to stderr.
Exit 0 when every implemented suite that ran passed, 1 otherwise, 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import json
import sys

from refuel_evaluation.faults.common import Profile
from refuel_evaluation.faults.runner import DEFAULT_SEED_BASE, run_faults, suite_names

from refuel_bringup.cli_errors import EXIT_FAILURE, EXIT_USAGE, CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--profile", choices=[p.value for p in Profile], default="quick",
                        help="quick: minutes, for CI; full: the issue's campaign sizes")
    parser.add_argument("--only", nargs="+", metavar="SUITE",
                        help=f"run only these suites (known: {', '.join(suite_names())})")
    parser.add_argument("--seed-base", type=int, default=DEFAULT_SEED_BASE,
                        help="first seed of every suite's trials")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args: argparse.Namespace) -> int:
    try:
        report = run_faults(
            Profile(args.profile), args.only, args.seed_base,
            progress=lambda name: print(f"refuel faults: {name} ...", file=sys.stderr,
                                        flush=True),
        )
    except ValueError as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    if args.json:
        print(json.dumps(report, indent=2, allow_nan=False))
    else:
        for name, suite in report["suites"].items():
            state = {True: "passed", False: "FAILED", None: "not implemented"}[suite["passed"]]
            print(f"{name:30s} {state}")
        print(f"wall time {report['wall_time_s']:.1f} s, profile {report['profile']}")
    return 0 if report["passed"] else EXIT_FAILURE
