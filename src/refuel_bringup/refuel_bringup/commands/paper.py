"""``refuel paper [--runs N] [--ablation-runs N] [--seed-base N] [--workers N] [--out DIR]
[--json]``: the paper's evaluation in one command.

Flies Tables 2 and 3 (``sac-ampc`` as the whole mission, the baselines and the AMPC over the
docking phase from 10 m), the baselines behind the SAC rendezvous (``sac-pid``,
``sac-fuzzy_pid``, ``sac-ndi``: whole missions, the other comparison), the fair baselines (on
the AMPC's drogue estimate), the AMPC ablations and the crosswind case of paper §5.3.2, reads
the kept SAC-versus-DDPG training runs, and writes ``report.md`` (our figures beside the
paper's, a note per row on where and why they differ), its PNG plots, ``report.json`` and
``runs.csv`` into ``--out``. The logic is :mod:`refuel_evaluation.paper`; progress (a bar over
every run) goes to stderr, ``--json`` prints ``report.json``'s object on stdout.

Run ``i`` of every controller flies seed ``SEED_BASE + i``; the default base
(``refuel_evaluation.paper.REPORT_SEED_BASE``) was never used to design or tune anything.
Stopped by SIGINT/SIGTERM the command stops its workers, writes nothing and exits 130/143.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from refuel_bringup.cli_errors import EXIT_USAGE, CliError, exit_status_of_signal


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from refuel_evaluation.paper import (
        DEFAULT_ABLATION_RUNS,
        DEFAULT_RUNS,
        DEFAULT_WORKERS,
        REPORT_SEED_BASE,
        TRAINING_LOGS_DIR,
    )

    parser.add_argument("--runs", type=int, default=DEFAULT_RUNS,
                        help=f"runs per controller of Tables 2 and 3 (default {DEFAULT_RUNS}, "
                        "the paper's)")
    parser.add_argument("--ablation-runs", type=int, default=None,
                        help="runs per baseline behind the SAC, per fair baseline and per ablation "
                        "(default: --runs, at "
                        f"most {DEFAULT_ABLATION_RUNS}, to keep a 100-run report within 30 "
                        "min on two cores)")
    parser.add_argument("--seed-base", type=int, default=REPORT_SEED_BASE,
                        help=f"run i uses seed SEED_BASE + i (default {REPORT_SEED_BASE}, "
                        "never used for design)")
    parser.add_argument("--workers", type=int, default=DEFAULT_WORKERS,
                        help="parallel processes")
    parser.add_argument("--out", type=Path, default=Path("runs/paper"), help="output folder")
    parser.add_argument("--training-logs", type=Path, default=TRAINING_LOGS_DIR,
                        help="folder of the SAC-vs-DDPG runs (ALGO_seedS/episodes.csv; "
                        "default: the kept ones, from the repository root)")
    parser.add_argument("--time-limit", type=float, default=None, metavar="S",
                        help="cap every run at S seconds (quick checks only; the report says "
                        "so)")
    parser.add_argument("--no-crosswind", action="store_true", help="leave out the crosswind case")
    parser.add_argument("--json", action="store_true",
                        help="print report.json's object on stdout")


def run(args: argparse.Namespace) -> int:
    from refuel_evaluation.paper import (
        DEFAULT_ABLATION_RUNS,
        DEFAULT_RUNS,
        PaperReportConfig,
        projected_s,
        report_json,
        run_paper_report,
        write_report,
    )

    from refuel_bringup.commands.montecarlo import _CampaignInterruptedError, _interruptible

    try:
        config = PaperReportConfig(
            runs=args.runs, ablation_runs=args.ablation_runs, seed_base=args.seed_base,
            workers=args.workers, time_limit_s=args.time_limit,
            crosswind=not args.no_crosswind, training_logs=args.training_logs,
        )
    except ValueError as exc:
        raise CliError(str(exc), EXIT_USAGE) from None
    try:
        with _interruptible():
            report = run_paper_report(
                config, log=lambda line: print(line, file=sys.stderr, flush=True))
    except _CampaignInterruptedError as exc:
        print(f"refuel paper: interrupted by {exc}: nothing written to {args.out}",
              file=sys.stderr)
        return exit_status_of_signal(exc.signum)
    written = write_report(report, args.out)
    print(f"refuel paper: {report.wall_s / 60:.1f} min; written: "
          + ", ".join(str(p) for p in written), file=sys.stderr, flush=True)
    projected = projected_s(report, DEFAULT_RUNS, DEFAULT_ABLATION_RUNS, config.workers)
    print(f"refuel paper: at these per-run costs a default report ({DEFAULT_RUNS} runs, "
          f"{DEFAULT_ABLATION_RUNS} per baseline behind the SAC, fair baseline and ablation) "
          "takes about "
          f"{projected / 60:.0f} min on {config.workers} worker(s)", file=sys.stderr, flush=True)
    if args.json:
        print(json.dumps(report_json(report)), flush=True)
    else:
        print(f"report: {written[0]}")
    return 0
