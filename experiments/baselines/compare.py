"""Monte Carlo comparison of the docking controllers on the same seeds, in one table.

``python -m experiments.baselines.compare --seeds 50 --scenario paper --out DIR
[--set sensing.preset:=modest]``

Every controller (PID, fuzzy PID, NDI, AMPC) flies the docking phase of the same scenario on the
same seeds 0..N-1 (the evaluation seeds; tuning uses 1000+) through the product's campaign
runner (:mod:`refuel_evaluation.campaign`, the in-process mission runner; definitions in
:mod:`refuel_evaluation.metrics`), two worker processes by default. Without ``--params-file``
/ ``--ampc-params-file`` every controller is the registry's
(:func:`refuel_mission.registry.make_controller`: the package YAML, where the tuned gains live,
with what the scenario sets on it, as the nodes fly); a ``--params-file`` overlays the baselines'
package YAML, ``--ampc-params-file`` replaces the AMPC's (:mod:`experiments.baselines.flights`),
the scenario's parameters still applied.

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

from refuel_ampc_node.params import load_ampc_params
from refuel_core.params import load_params
from refuel_core.scenarios import load_scenario
from refuel_evaluation.campaign import (
    CampaignSummary,
    RunResult,
    markdown_table,
    summarise,
    write_runs_csv,
)

from experiments.baselines.flights import ControllerSpec, fly_campaign
from refuel_baseline_node.config import NODE_NAME, BaselineNodeParams, default_params_file

#: Evaluation seeds are 0..N-1 (tuning seeds start at 1000).
MAX_EVALUATION_SEEDS = 1000


def controller_specs(names: Sequence[str], params_files: Sequence[Path],
                     ampc_params_file: Path | None) -> list[ControllerSpec]:
    """Specs for ``names``: the registry's controllers, except the baselines when
    ``params_files`` overlay their package YAML and the AMPC when ``ampc_params_file`` is given."""
    baseline: BaselineNodeParams | None = None
    if params_files:
        files: list[str | Path] = [default_params_file(), *params_files]
        baseline = load_params(BaselineNodeParams, NODE_NAME, params_file=files)
    specs = []
    for name in names:
        if name == "ampc":
            params = None if ampc_params_file is None else load_ampc_params(ampc_params_file)
        else:
            params = None if baseline is None else getattr(baseline, name)
        specs.append(ControllerSpec(name, params))
    return specs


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
    parser = argparse.ArgumentParser(prog="python -m experiments.baselines.compare",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=50, help="evaluation seeds 0..N-1")
    parser.add_argument("--scenario", default="paper", help="embedded name or YAML path")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.add_argument("--controllers", default="pid,fuzzy_pid,ndi,ampc")
    parser.add_argument("--params-file", type=Path, action="append", default=[],
                        help="baseline_node YAML(s), later ones override (default: package)")
    parser.add_argument("--ampc-params-file", type=Path, default=None)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("-s", "--set", action="append", default=[], metavar="NAME:=VALUE",
                        help="scenario override, e.g. sensing.preset:=modest")
    args = parser.parse_args(argv)
    if not 1 <= args.seeds <= MAX_EVALUATION_SEEDS:
        parser.error(f"--seeds must be in 1..{MAX_EVALUATION_SEEDS}")
    try:
        scenario = load_scenario(args.scenario, tuple(args.set))
    except ValueError as exc:
        parser.error(str(exc))
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    try:
        specs = controller_specs(names, args.params_file, args.ampc_params_file)
    except ValueError as exc:
        parser.error(str(exc))
    skipped: list[str] = []
    seeds = list(range(args.seeds))
    args.out.mkdir(parents=True, exist_ok=True)
    summaries: list[CampaignSummary] = []
    per_run: list[RunResult] = []
    for spec in specs:
        try:
            results = fly_campaign(spec, scenario, seeds, workers=args.workers)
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
