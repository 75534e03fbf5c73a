"""Monte Carlo comparison of the docking controllers on the same seeds, in one table.

``python -m refuel_baseline_node.compare --seeds 50 --scenario paper --out DIR``

Every controller (PID, fuzzy PID, NDI and, when its package is installed, the AMPC) flies the
docking phase of the same scenario on the same seeds 0..N-1 (the evaluation seeds; tuning uses
1000+) through the shared mission runner and metrics (:mod:`refuel_baseline_node.campaign` over
:func:`refuel_mission.inprocess.run_docking`; definitions in :mod:`refuel_evaluation.metrics`),
two worker processes by default. Gains come from the package YAML (``config/baseline_node.yaml``,
where the tuned values live) overlaid by any ``--params-file``; the AMPC's from its own package
YAML or ``--ampc-params-file``.

The table is :func:`refuel_evaluation.campaign.markdown_table` (one row per controller): success
rate with its 95 % Wilson score interval, mean terminal miss and closure speed over the runs
that crossed the capture plane, mean windowed RMSE X/Y/Z, mean transient overshoot Y/Z, pitch
standard deviation, control energy J_u [rad^2 s], saturation rate and time to dock. Written as
``summary.md``, ``summary.csv`` and per run ``runs.csv``.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from refuel_evaluation.campaign import (
    CampaignSummary,
    RunResult,
    markdown_table,
    summarise,
    write_runs_csv,
)
from refuel_core.scenarios import load_scenario
from refuel_core.params import load_params

from refuel_baseline_node.campaign import (
    ControllerSpec,
    ControllerUnavailableError,
    default_params,
    run_campaign,
)
from refuel_baseline_node.config import NODE_NAME, BaselineNodeParams, default_params_file

#: Evaluation seeds are 0..N-1 (tuning seeds start at 1000).
MAX_EVALUATION_SEEDS = 1000


def controller_specs(names: Sequence[str], params_files: Sequence[Path],
                     ampc_params_file: Path | None) -> tuple[list[ControllerSpec], list[str]]:
    """Specs for ``names`` (baselines from the package YAML overlaid by ``params_files``, the
    AMPC from its own); also the names skipped because they are not available, with why."""
    files: list[str | Path] = [default_params_file(), *params_files]
    baseline = load_params(BaselineNodeParams, NODE_NAME, params_file=files)
    specs, skipped = [], []
    for name in names:
        if name == "ampc":
            try:
                if ampc_params_file is not None:
                    from refuel_ampc_node.params import load_ampc_params

                    params = load_ampc_params(ampc_params_file)
                else:
                    params = default_params("ampc")
            except (ControllerUnavailableError, ImportError) as exc:
                skipped.append(f"ampc: {exc}")
                continue
        else:
            params = getattr(baseline, name)
        specs.append(ControllerSpec(name, params))
    return specs, skipped


def summary_row(summary: CampaignSummary) -> dict[str, Any]:
    """A flat CSV row of one controller's summary (the CI split into two columns)."""
    row = asdict(summary)
    low, high = row.pop("success_ci95")
    row["success_ci95_low"], row["success_ci95_high"] = low, high
    return row


def _write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    with path.open("w", newline="", encoding="utf-8") as f:
        if rows:
            writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            writer.writeheader()
            writer.writerows(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (see module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m refuel_baseline_node.compare",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50, help="evaluation seeds 0..N-1")
    parser.add_argument("--scenario", default="paper", help="embedded name or YAML path")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--controllers", default="pid,fuzzy_pid,ndi,ampc")
    parser.add_argument("--params-file", type=Path, action="append", default=[],
                        help="baseline_node YAML(s), later ones override (default: package)")
    parser.add_argument("--ampc-params-file", type=Path, default=None)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--set", action="append", default=[], metavar="NAME:=VALUE",
                        help="scenario override, e.g. time_limit_s:=30")
    args = parser.parse_args(argv)
    if not 1 <= args.seeds <= MAX_EVALUATION_SEEDS:
        parser.error(f"--seeds must be in 1..{MAX_EVALUATION_SEEDS}")
    try:
        scenario = load_scenario(args.scenario, tuple(args.set))
    except ValueError as exc:
        parser.error(str(exc))
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    specs, skipped = controller_specs(names, args.params_file, args.ampc_params_file)
    for note in skipped:
        print(f"compare: skipped {note}", file=sys.stderr)
    seeds = list(range(args.seeds))
    args.out.mkdir(parents=True, exist_ok=True)
    summaries: list[CampaignSummary] = []
    per_run: list[RunResult] = []
    for spec in specs:
        try:
            results = run_campaign(spec, scenario, seeds, workers=args.workers)
        except Exception as exc:  # noqa: BLE001 - one controller's failure must not lose the table
            note = f"{spec.name}: failed with {type(exc).__name__}: {exc}"
            print(f"compare: {note}", file=sys.stderr)
            skipped.append(note)
            continue
        summaries.append(summarise(results))
        per_run.extend(results)
    table = (f"Docking phase, scenario `{scenario.name}`, seeds 0..{args.seeds - 1}, shared "
             "mission runner and metrics (refuel_evaluation.metrics).\n\n"
             + markdown_table(summaries) + "\n")
    if skipped:
        table += "\nNot run: " + "; ".join(skipped) + "\n"
    (args.out / "summary.md").write_text(table, encoding="utf-8")
    _write_csv(args.out / "summary.csv", [summary_row(s) for s in summaries])
    if per_run:
        write_runs_csv(per_run, args.out / "runs.csv")
    sys.stdout.write(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
