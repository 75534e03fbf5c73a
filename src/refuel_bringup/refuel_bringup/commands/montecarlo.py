"""``refuel montecarlo [SCENARIO] --controllers ampc,pid --seeds 100 [--first-seed 0] [--workers 2]
[--ray ADDRESS] [--out DIR]``: seeded docking campaigns, one table.

Every run flies the graph's cores in one process (refuel_mission.inprocess); runs go to a
process pool with a progress bar, or to a Ray cluster with ``--ray``. Writes ``runs.csv``,
``summary.md`` and ``miss_vs_closure.png`` into ``--out``.

``--controllers`` takes registry names (built-ins, installed ``refuel.controllers`` entry points)
and ``package.module:callable`` specs. Each is checked here before any run (a plug-in is built
once; one that cannot be built is a usage error, exit status 2, naming it); the workers then build
their own controller from the same string, so nothing but the string crosses process boundaries.

A campaign stopped by SIGINT (Ctrl-C) or SIGTERM stops its workers, writes nothing (no table
that looks complete) and exits 130 / 143 (docs/exit-statuses.md).
"""

from __future__ import annotations

import argparse
import contextlib
import multiprocessing
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from types import FrameType

from refuel_bringup.cli_errors import EXIT_USAGE, CliError, exit_status_of_signal


class _CampaignInterruptedError(BaseException):
    """A SIGINT/SIGTERM arrived while the campaign ran (``signum`` is which)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _interruptible() -> Iterator[None]:
    """SIGINT/SIGTERM kill the pool's workers (a pool otherwise finishes its pending runs
    before it lets go) and raise :class:`_CampaignInterruptedError` in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, _frame: FrameType | None) -> None:
        for child in multiprocessing.active_children():
            child.kill()
        raise _CampaignInterruptedError(signum)

    previous = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "scenario", nargs="?", default="default", help="embedded scenario name or YAML path"
    )
    parser.add_argument(
        "--controllers",
        default="pid",
        metavar="A,B,PKG.MOD:MAKE",
        help="comma-separated docking controllers: ampc, pid, fuzzy_pid, ndi, installed "
        "refuel.controllers entry points, package.module:callable",
    )
    parser.add_argument("--seeds", type=int, default=100, help="number of runs per controller")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="first seed (evaluation seeds start at 0)"
    )
    parser.add_argument("--workers", type=int, default=2, help="parallel processes on this machine")
    parser.add_argument(
        "--ray",
        default=None,
        metavar="ADDRESS",
        help="run on a Ray cluster (ray.init(address=...))",
    )
    parser.add_argument("--out", type=Path, default=Path("runs/montecarlo"), help="output folder")
    parser.add_argument(
        "-p",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="scenario parameter override",
    )


def run(args: argparse.Namespace) -> int:
    from refuel_core.params import ParameterError
    from refuel_core.scenarios import load_scenario
    from refuel_evaluation.campaign import (
        markdown_table,
        plot_campaign,
        run_campaign,
        summarise,
        write_runs_csv,
    )
    from refuel_mission.registry import ControllerError, docking_source

    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    if not names:
        raise CliError("--controllers names no controller", EXIT_USAGE)
    if len(set(names)) != len(names):
        raise CliError(f"--controllers names a controller twice: {', '.join(names)}", EXIT_USAGE)
    if args.seeds < 1 or args.workers < 1 or args.first_seed < 0:
        raise CliError("--seeds and --workers must be >= 1, --first-seed >= 0", EXIT_USAGE)
    try:
        scenario = load_scenario(args.scenario, tuple(args.overrides))
    except (ParameterError, ValueError) as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    for name in names:
        try:
            docking_source(name, scenario)
        except ControllerError as exc:
            raise CliError(str(exc), EXIT_USAGE) from None
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    try:
        with _interruptible():
            results = {
                name: run_campaign(scenario, name, seeds, args.workers, args.ray)
                for name in names
            }
    except _CampaignInterruptedError as exc:
        print(
            f"refuel montecarlo: interrupted by {exc}: campaign incomplete, nothing written "
            f"to {args.out}",
            file=sys.stderr,
        )
        return exit_status_of_signal(exc.signum)
    summaries = [summarise(r) for r in results.values()]
    table = markdown_table(summaries)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_runs_csv([r for rs in results.values() for r in rs], out / "runs.csv")
    header = (
        f"Scenario `{scenario.name}`, seeds {seeds[0]}..{seeds[-1]} ({len(seeds)} runs each); "
        "success = capture within 0.3 m at 0.5-1.5 m/s closure, no breakaway (DESIGN §5).\n\n"
    )
    (out / "summary.md").write_text(header + table + "\n")
    plot_campaign(results, out / "miss_vs_closure.png")
    print(header + table)
    print(f"\nwritten: {out / 'runs.csv'}, {out / 'summary.md'}, {out / 'miss_vs_closure.png'}")
    return 0
