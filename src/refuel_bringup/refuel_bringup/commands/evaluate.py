"""``refuel evaluate BAG [BAG ...] [--partial] [--plot] [--json]``: docking metrics from bags.

Reads each bag (as `refuel mission` or `refuel launch` recorded it), computes the DESIGN §5
metrics over the docking phase and prints them; ``--plot`` writes ``run.png``,
``approach.png`` and ``timeline.png`` into each bag folder. ``--json`` prints one line per
bag: the object ``refuel mission --json`` prints and writes as ``summary.json``
(:func:`refuel_evaluation.metrics.run_summary`: ``success``, ``success_paper_rule``,
``miss_distance_m``, both closure speeds, ``rmse_m`` and ``rmse_full_phase_m``, ...),
computed from the bag's messages alone, with its refused inputs (``rejected_inputs``) and the
bag's integrity (``partial``, ``integrity``, ``integrity_reason``, ``repair``). How the run
ended is not in its messages: ``interrupted`` is what the folder's ``summary.json`` says when
`refuel mission` wrote one, null otherwise.

Only a *complete* bag holds a whole run. A partial one (``incomplete``: its recorder never
closed it; ``repaired``: ``refuel bag repair`` rebuilt it from what was left) would be scored as
if the run had ended where the bag does, so it is refused unless ``--partial`` is given; then its
output says ``partial: true`` and the integrity mark (an incomplete bag without MCAP summary is
read through a repair into a temporary folder, the bag itself is left as it is).

Exit statuses: 0 every bag scored; 1 some bag could not be read or evaluated
(:data:`EXIT_FAILURE`, also when others were refused); 2 usage error; 3 some bag was refused as
partial and none failed (:data:`EXIT_PARTIAL_REFUSED`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from refuel_bringup.cli_errors import EXIT_FAILURE, CliError

if TYPE_CHECKING:
    from refuel_core.scenario import ScenarioParams
    from refuel_recording.bag_reader import BagIntegrity

#: Exit status when a bag was refused because it is partial (and no bag failed outright).
EXIT_PARTIAL_REFUSED = 3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", nargs="+", help="bag folders")
    parser.add_argument(
        "--plot",
        action="store_true",
        help="write run.png into each bag folder (its line goes to stderr with --json)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="one JSON object per bag on stdout: the object refuel mission --json prints",
    )
    parser.add_argument(
        "--partial",
        action="store_true",
        help="also score incomplete or repaired bags (the output says partial: true)",
    )
    parser.add_argument(
        "--track-rad", type=float, default=None,
        help="tanker track of the run [rad] (default: read from the bag's /tanker/odom)",
    )


class _RefusedError(Exception):
    """A partial bag evaluated without ``--partial``."""


@contextlib.contextmanager
def _readable(bag: Path, integrity: BagIntegrity) -> Iterator[Path]:
    """``bag`` itself, or (no MCAP summary) a repaired copy of it in a temporary folder."""
    if integrity.readable:
        yield bag
        return
    from refuel_recording.repair import repair_bag

    with tempfile.TemporaryDirectory(prefix="refuel-evaluate-") as tmp:
        copy = Path(tmp) / (bag.name or "bag")
        repair_bag(bag, output=copy)
        yield copy


def _integrity_line(integrity: BagIntegrity) -> str:
    report = integrity.repair_report
    lost = report.get("messages_lost")
    extra = f", {lost} messages lost" if lost is not None else ""
    return f"partial: true (integrity: {integrity.state.value}: {integrity.reason}{extra})"


def _interrupted_of(bag: Path) -> bool | None:
    """Whether the run of ``bag`` was interrupted, as its folder's summary.json says (None:
    no readable summary.json)."""
    try:
        value = json.loads((bag / "summary.json").read_text()).get("interrupted")
    except (OSError, ValueError, AttributeError):
        return None
    return value if isinstance(value, bool) else None


def _scenario_of(bag: Path) -> ScenarioParams | None:
    """The scenario ``summary.json`` names with its seed, when it is an embedded one (for the
    vortex cores of the approach plot); None otherwise."""
    from refuel_core.params import ParameterError
    from refuel_core.scenarios import embedded_scenarios, load_scenario

    try:
        summary = json.loads((bag / "summary.json").read_text())
        name, seed = summary.get("scenario"), summary.get("seed")
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(name, str) or name not in embedded_scenarios():
        return None
    overrides = (f"seed:={seed}",) if isinstance(seed, int) else ()
    try:
        return load_scenario(name, overrides)
    except (ParameterError, ValueError):
        return None


def _evaluate_one(bag: Path, args: argparse.Namespace) -> None:
    from refuel_evaluation.metrics import (
        closure_normal_from_bag,
        compute_metrics,
        format_metrics,
        json_safe,
        rejections_from_bag,
        run_summary,
        trace_from_bag,
    )
    from refuel_evaluation.plots import plot_mission_bag, plot_run
    from refuel_recording.bag_reader import bag_integrity

    integrity = bag_integrity(bag)
    if integrity.partial and not args.partial:
        raise _RefusedError(
            f"bag {bag} is partial ({integrity.state.value}: {integrity.reason}); its metrics "
            "would describe only part of the run; pass --partial to score it anyway"
        )
    closure_normal = math.nan
    rejections: dict[str, dict[str, int]] = {}
    with _readable(bag, integrity) as source:
        trace = trace_from_bag(source, args.track_rad)
        metrics = compute_metrics(trace)
        if args.json:
            closure_normal = closure_normal_from_bag(source) if metrics.crossed else math.nan
            rejections = rejections_from_bag(source)
    if args.json:
        summary = run_summary(metrics, closure_normal, str(bag), _interrupted_of(bag))
        mark: dict[str, Any] = {
            "partial": integrity.partial,
            "integrity": integrity.state.value,
            "integrity_reason": integrity.reason,
            "repair": integrity.repair_report,
        }
        print(json.dumps(json_safe({**summary, "rejected_inputs": rejections, **mark})))
    else:
        print(f"== {bag}")
        if integrity.partial:
            print(_integrity_line(integrity))
        print(format_metrics(metrics))
    if args.plot:
        plot = plot_run(trace, metrics, bag / "run.png", bag.name)
        approach, timeline = plot_mission_bag(bag, bag.name, _scenario_of(bag))
        print(f"plots: {plot}, {approach.name}, {timeline.name}",
              file=sys.stderr if args.json else sys.stdout)


def run(args: argparse.Namespace) -> int:
    from refuel_recording.bag_reader import BagError

    failures = 0
    refused = 0
    for name in args.bags:
        bag = Path(name)
        try:
            _evaluate_one(bag, args)
        except _RefusedError as exc:
            print(f"refuel evaluate: refused: {exc}", file=sys.stderr)
            refused += 1
        except (BagError, ValueError) as exc:
            print(f"refuel evaluate: {exc}", file=sys.stderr)
            failures += 1
        except OSError as exc:
            print(f"refuel evaluate: bag {bag}: {exc.strerror or exc}", file=sys.stderr)
            failures += 1
        except Exception as exc:  # an unexpected bag content must not end in a traceback
            print(
                f"refuel evaluate: bag {bag}: cannot be evaluated ({type(exc).__name__}: {exc})",
                file=sys.stderr,
            )
            failures += 1
    total = len(args.bags)
    if failures:
        also = f" ({refused} refused as partial)" if refused else ""
        raise CliError(f"{failures} of {total} bags could not be evaluated{also}", EXIT_FAILURE)
    if refused:
        raise CliError(
            f"{refused} of {total} bags refused as partial (use --partial to score them)",
            EXIT_PARTIAL_REFUSED,
        )
    return 0
