"""``refuel montecarlo [SCENARIO] --controllers sac-ampc,fuzzy_pid,ndi,pid --runs 100
[--seed-base 0] [--workers 2] [--ray ADDRESS] [--out DIR] [--json]``: seeded campaigns, one table.

Each controller flies the way the paper compares it (:func:`refuel_evaluation.campaign.
paper_comparison`): ``sac-ampc`` is the whole chain, the SAC rendezvous from the observation
area (50 m behind and 10 m below the drogue) then the AMPC docking (phase ``full``); every other
controller (``ampc``, ``pid``, ``fuzzy_pid``, ``ndi``, plug-ins) flies the docking phase from the
10 m handover point (phase ``docking``), the phase over which the paper compares its docking
controllers (paper §5.3: "Verification and Comparison of High-Precision Trajectory Tracking in the
Docking Phase"). The other comparison is a name away: ``sac-pid``, ``sac-fuzzy_pid``, ``sac-ndi``
(and ``sac-<any docking controller>``, ``sac-pid_fair`` say) fly the whole mission with that
controller docking behind the SAC rendezvous, as ``sac-ampc`` does with the AMPC. Both fly
SCENARIO's world (wind, tanker, drogue, sensing; default ``default``, the
paper's): a controller whose phase is SCENARIO's flies SCENARIO itself, the other takes the
approach (start, spread, time limit) of the embedded scenario of its phase (``full`` or
``default``), so ``default`` and ``full`` pair up. Every metric is taken over the docking phase
(DESIGN §5); the scenario each controller flew is in the output (``scenario``, ``phase``).

Run ``i`` of every controller uses seed ``seed_base + i`` (start offset and turbulence follow
the seed). ``--seeds`` and ``--first-seed`` are the older names of ``--runs`` and
``--seed-base``.

Every run flies the graph's cores in one process (refuel_mission.inprocess); runs go to a
process pool with a progress bar on stderr, or to a Ray cluster with ``--ray``. Writes
``runs.csv``, ``summary.md``, ``summary.json`` and ``miss_vs_closure.png`` into ``--out``.
``--json`` prints ``summary.json``'s object on stdout (the table and the file list go to
stderr): one entry per controller name with ``scenario``, ``phase``, ``runs``, ``seeds``
(first, last), ``success_rate`` and ``success_ci95`` (Wilson 95 % interval) by our rule (DESIGN
§5: 0.3 m at 0.5-1.5 m/s plane-normal closure, no breakaway), ``success_rate_paper_rule`` and
``success_ci95_paper_rule`` by the paper's (lock-on within 0.3 m at the crossing), and the mean
metrics under the names of ``refuel mission --json`` (:meth:`refuel_evaluation.campaign.
CampaignSummary.as_json`).

``--controllers`` takes registry names (built-ins, installed ``refuel.controllers`` entry points),
``package.module:callable`` specs and ``sac-<docking controller>`` (``sac-ampc``, ``sac-pid``).
Each is checked here before any run (a plug-in is built once; one that cannot be built is a
usage error, exit status 2, naming it); the workers then build their own controller from the
same string, so nothing but the string crosses process boundaries.

A campaign stopped by SIGINT (Ctrl-C) or SIGTERM stops its workers, writes nothing (no table
that looks complete) and exits 130 / 143 (docs/exit-statuses.md).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import multiprocessing
import signal
import sys
import threading
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from refuel_core.scenario import ScenarioParams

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
        "scenario",
        nargs="?",
        default="default",
        help="embedded scenario name or YAML path: the world every controller flies (default: "
        "default, the paper's); sac-ampc (and sac-pid, sac-fuzzy_pid, sac-ndi, ...) flies it "
        "as the whole mission (SAC rendezvous from the observation area, then that docking "
        "controller), every other controller the docking phase from the 10 m handover point",
    )
    parser.add_argument(
        "--controllers",
        default="pid",
        metavar="A,B,PKG.MOD:MAKE",
        help="comma-separated controllers: sac-ampc (the whole chain), sac-pid, sac-fuzzy_pid, "
        "sac-ndi (a baseline behind the SAC rendezvous; sac-NAME for any docking controller), "
        "ampc, pid, fuzzy_pid, ndi, installed refuel.controllers entry points, "
        "package.module:callable (docking phase)",
    )
    parser.add_argument(
        "--runs", "--seeds", dest="runs", type=int, default=100,
        help="number of runs per controller (--seeds: the older name)",
    )
    parser.add_argument(
        "--seed-base", "--first-seed", dest="seed_base", type=int, default=0,
        help="run i of every controller uses seed SEED_BASE + i (evaluation seeds start at 0; "
        "--first-seed: the older name)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print summary.json's object (one entry per controller) on stdout; the table goes "
        "to stderr",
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
        docking_name,
        markdown_table,
        paper_comparison,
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
    if args.runs < 1 or args.workers < 1 or args.seed_base < 0:
        raise CliError("--runs and --workers must be >= 1, --seed-base >= 0", EXIT_USAGE)
    overrides = tuple(args.overrides)
    flown: dict[str, ScenarioParams] = {}
    try:
        scenario = load_scenario(args.scenario, overrides)
        for name in names:
            flown[name] = paper_comparison(scenario, name, overrides)
    except (ParameterError, ValueError) as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    for name in names:
        try:
            docking_source(docking_name(name), flown[name])
        except ControllerError as exc:
            raise CliError(str(exc), EXIT_USAGE) from None
    seeds = list(range(args.seed_base, args.seed_base + args.runs))
    try:
        with _interruptible():
            results = {
                name: run_campaign(flown[name], name, seeds, args.workers, args.ray)
                for name in names
            }
    except _CampaignInterruptedError as exc:
        print(
            f"refuel montecarlo: interrupted by {exc}: campaign incomplete, nothing written "
            f"to {args.out}",
            file=sys.stderr,
        )
        return exit_status_of_signal(exc.signum)
    summaries = {name: summarise(rs, flown[name]) for name, rs in results.items()}
    table = markdown_table(list(summaries.values()))
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_runs_csv([r for rs in results.values() for r in rs], out / "runs.csv")
    flights = "; ".join(
        f"{name}: `{s.name}` ({s.phase.value} phase)" for name, s in flown.items()
    )
    header = (
        f"World of scenario `{scenario.name}`; {flights}. Seeds {seeds[0]}..{seeds[-1]} "
        f"({len(seeds)} runs each); metrics over the docking phase; success = capture within "
        "0.3 m at 0.5-1.5 m/s plane-normal closure, no breakaway (DESIGN §5); paper rule = "
        "lock-on within 0.3 m at the crossing, any closure.\n\n"
    )
    (out / "summary.md").write_text(header + table + "\n")
    document = {name: s.as_json() for name, s in summaries.items()}
    (out / "summary.json").write_text(json.dumps(document, indent=2))
    plot_campaign(results, out / "miss_vs_closure.png")
    text = sys.stderr if args.json else sys.stdout
    print(header + table, file=text)
    print(
        f"\nwritten: {out / 'runs.csv'}, {out / 'summary.md'}, {out / 'summary.json'}, "
        f"{out / 'miss_vs_closure.png'}",
        file=text,
        flush=True,
    )
    if args.json:
        print(json.dumps(document), flush=True)
    return 0
