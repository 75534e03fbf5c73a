"""The look-ahead of the fair baselines: which ``drogue_lead_s`` each baseline flies best on the
AMPC's drogue estimate, on tuning seeds.

``python -m experiments.baselines.fair_lead [--leads 0,0.25,...] [--tuning-seeds 6]
[--first-tuning-seed 1000] [--workers 2] [--out FILE.md]``

Each baseline (``pid``, ``fuzzy_pid``, ``ndi``, with its shipped gains) flies the paper's
scenario on ``drogue_estimate: filtered_predicted`` (the AMPC's drogue filter and predictor,
refuel_ampc_node.drogue_estimate) at every lead of the grid, on the tuning seeds of the gain
tuning (1000-1005, :mod:`experiments.baselines.tuning`), scored by the gain tuning's cost J
(:func:`experiments.baselines.tuning.run_cost`). The grid is the budget: 7 leads x 6 seeds = 42
runs per baseline, against the 33 x 6 of the gain tuning; the gains are not tuned again. The
table is written to ``--out`` (kept: ``results/fair_lead.md``).

Result (kept table): at the shipped gains every lead above 0 raised the cost of all three
baselines, and lead 0 (in the paper's truth-sensing world, the drogue as measured) was best.
The registry's ``*_fair`` variants keep the 0.5 s look-ahead nonetheless, so that the predictor
is in play; ``refuel paper`` states this beside their rows.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from refuel_core.scenarios import load_scenario
from refuel_evaluation.campaign import map_with_progress
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_mission
from refuel_mission.registry import DROGUE_ESTIMATE_PARAMETER, ControllerVariant, build_variant

from experiments.baselines.tuning import FIRST_TUNING_SEED, run_cost

#: Default grid of look-aheads [s] (0: the filtered drogue now; 2 s: the AMPC's horizon).
DEFAULT_LEADS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)
#: Default number of tuning seeds (those of the gain tuning).
DEFAULT_SEEDS = 6
BASELINES = ("pid", "fuzzy_pid", "ndi")


def _fly(job: tuple[str, float, int]) -> tuple[float, bool, bool]:
    """(cost J, docked by our rule, by the paper's) of one run."""
    base, lead, seed = job
    scenario = load_scenario("paper").with_seed(seed)
    variant = ControllerVariant(
        f"{base}_lead", base,
        ((DROGUE_ESTIMATE_PARAMETER, "filtered_predicted"), ("drogue_lead_s", lead)), "")
    metrics = compute_metrics(run_mission(scenario, build_variant(variant, scenario)).trace)
    return run_cost(metrics), metrics.success, metrics.success_paper_rule


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.baselines.fair_lead",
                                     description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--leads", default=",".join(str(v) for v in DEFAULT_LEADS))
    parser.add_argument("--tuning-seeds", type=int, default=DEFAULT_SEEDS)
    parser.add_argument("--first-tuning-seed", type=int, default=FIRST_TUNING_SEED)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    leads = [float(v) for v in args.leads.split(",") if v.strip()]
    seeds = list(range(args.first_tuning_seed, args.first_tuning_seed + args.tuning_seeds))
    if args.first_tuning_seed < 1000:
        parser.error("tuning seeds start at 1000 (evaluation seeds are never tuned on)")
    jobs = [(b, lead, s) for b in BASELINES for lead in leads for s in seeds]
    results = map_with_progress(_fly, jobs, args.workers, "fair lead")
    lines = [
        f"Seeds {seeds[0]}..{seeds[-1]}, paper scenario; mean cost J (lower is better), "
        "docked by our rule / the paper's, of seeds.",
        "",
        "| baseline | " + " | ".join(f"lead {lead:g} s" for lead in leads) + " | best |",
        "|---|" + "---|" * (len(leads) + 1),
    ]
    for b in BASELINES:
        cells, costs = [], []
        for lead in leads:
            rows = [r for (jb, jl, _), r in zip(jobs, results, strict=True)
                    if jb == b and jl == lead]
            cost = float(np.mean([r[0] for r in rows]))
            costs.append(cost)
            cells.append(f"{cost:.3f} ({sum(r[1] for r in rows)}/{sum(r[2] for r in rows)})")
        lines.append(f"| {b} | " + " | ".join(cells) + f" | {leads[int(np.argmin(costs))]:g} s |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out is not None:
        args.out.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
