"""``refuel evaluate BAG [BAG ...] [--plot] [--json]``: docking metrics from recorded bags.

Reads each bag (as `refuel mission` or `refuel launch` recorded it), computes the DESIGN §5
metrics and prints them; ``--plot`` writes ``run.png`` into each bag folder.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from refuel_bringup.cli_errors import EXIT_FAILURE, CliError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", nargs="+", help="bag folders")
    parser.add_argument("--plot", action="store_true", help="write run.png into each bag folder")
    parser.add_argument("--json", action="store_true", help="one JSON object per bag on stdout")
    parser.add_argument(
        "--track-rad", type=float, default=None,
        help="tanker track of the run [rad] (default: read from the bag's /tanker/odom)",
    )


def run(args: argparse.Namespace) -> int:
    from refuel_evaluation.metrics import compute_metrics, format_metrics, trace_from_bag
    from refuel_evaluation.plots import plot_run
    from refuel_recording.bag_reader import BagError

    failures = 0
    for name in args.bags:
        bag = Path(name)
        try:
            trace = trace_from_bag(bag, args.track_rad)
        except (BagError, ValueError) as exc:
            print(f"refuel evaluate: {exc}")
            failures += 1
            continue
        metrics = compute_metrics(trace)
        if args.json:
            clean = {
                k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in metrics.as_dict().items()
            }
            print(json.dumps({"bag": str(bag), **clean}))
        else:
            print(f"== {bag}")
            print(format_metrics(metrics))
        if args.plot:
            print(f"plot: {plot_run(trace, metrics, bag / 'run.png', bag.name)}")
    if failures:
        raise CliError(f"{failures} of {len(args.bags)} bags could not be evaluated", EXIT_FAILURE)
    return 0
