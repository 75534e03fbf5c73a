"""Random search over the AMPC's weights on tuning seeds:
``python -m experiments.ampc.tune --draws 80 --seeds 24 --out DIR``.

Each draw samples every parameter of :data:`SEARCH_SPACE` (log-uniform between its bounds, or a
coin for a switch) from ``numpy.random.default_rng(--rng-seed)``, flies the docking phase of the
scenario on the tuning seeds ``--first-seed`` .. ``--first-seed + --seeds - 1`` (>= 1000; seeds
0-49 are the evaluation's and are refused) and scores it by :func:`score`: successes minus half
the breakaways (a breakaway is the failure a pilot must not be trained into). Draw 0 is the
shipped YAML, so every table has its baseline. Random rather than grid or Bayesian search
because the score is noisy (binomial, a few successes either way on 24 seeds) and the space has
18 dimensions: Bergstra and Bengio, "Random search for hyper-parameter optimization", JMLR 13,
2012. The best draws are then re-flown on ``--confirm-seeds`` fresh tuning seeds, which keeps
the selection's optimism out of the reported figure.

Writes ``draws.csv`` (one row per draw: parameters, score, successes, breakaways, median miss)
and ``confirm.csv``; prints the YAML overrides of the best confirmed draw.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from refuel_ampc_node.params import AmpcParams
from refuel_core.scenarios import load_scenario
from refuel_evaluation.campaign import map_with_progress

from experiments.ampc.evaluate_docking import build_params, resolve_scenario_name, run_seed
from experiments.ampc.seeds import MIN_TUNING_SEED, refuses_evaluation_seeds

#: Weight of a breakaway against a success in the score.
BREAKAWAY_PENALTY = 0.5


@dataclass(frozen=True)
class Dimension:
    """One searched parameter: ``name`` as ``-p`` takes it, a YAML list element as
    ``name[i]``; log-uniform in [low, high], or a switch when ``switch``."""

    name: str
    low: float = 0.0
    high: float = 0.0
    switch: bool = False

    def sample(self, rng: np.random.Generator, centre: float | None = None,
               spread: float = 0.0) -> float:
        """One value (a switch gives 0.0 or 1.0). With ``spread`` > 1 and a positive
        ``centre``, log-uniform in [centre / spread, centre * spread] within the bounds, and a
        switch keeps ``centre`` (a local search around the shipped set)."""
        if self.switch:
            if spread > 1.0 and centre is not None:
                return float(centre)
            return float(rng.integers(0, 2))
        low, high = self.low, self.high
        if spread > 1.0 and centre is not None and centre > 0.0:
            low, high = max(low, centre / spread), min(high, centre * spread)
        return float(math.exp(rng.uniform(math.log(low), math.log(high))))


#: The searched parameters (bounds bracket the shipped values by about a decade each way).
SEARCH_SPACE: tuple[Dimension, ...] = (
    Dimension("q_position[1]", 1.0, 30.0),
    Dimension("q_position[2]", 1.0, 30.0),
    Dimension("q_velocity[1]", 0.05, 5.0),
    Dimension("q_velocity[2]", 0.05, 5.0),
    Dimension("q_body[1]", 0.01, 10.0),    # dv
    Dimension("q_body[3]", 1.0, 100.0),    # dp
    Dimension("q_body[4]", 0.3, 100.0),    # dq
    Dimension("q_body[5]", 1.0, 100.0),    # dr
    Dimension("q_body[6]", 10.0, 1000.0),  # dphi
    Dimension("q_body[7]", 10.0, 1000.0),  # dtheta
    Dimension("r_increment[0]", 5.0, 500.0),
    Dimension("r_increment[1]", 3.0, 300.0),
    Dimension("r_increment[2]", 5.0, 1000.0),
    Dimension("reference_error_limit_m[1]", 0.5, 3.0),
    Dimension("reference_error_limit_m[2]", 0.5, 3.0),
    Dimension("closure_gate_radius_m", 0.3, 0.8),
    Dimension("bank_feedforward", switch=True),
    Dimension("sideslip_reference", switch=True),
)


def overrides_for(values: dict[str, float], base: dict[str, list[float]]) -> list[str]:
    """``-p`` overrides (``name:=value``) for a draw; list elements are written into a copy of
    the shipped list ``base[name]``."""
    lists = {name: list(v) for name, v in base.items()}
    out: list[str] = []
    for key, value in values.items():
        if "[" in key:
            name, index = key[:-1].split("[")
            lists[name][int(index)] = value
        elif key in ("bank_feedforward", "sideslip_reference"):
            out.append(f"{key}:={'true' if value >= 0.5 else 'false'}")
        else:
            out.append(f"{key}:={value:.6g}")
    for name in sorted({k.split("[")[0] for k in values if "[" in k}):
        out.append(f"{name}:=[{', '.join(f'{v:.6g}' for v in lists[name])}]")
    return out


def shipped_value(params: object, key: str) -> float:
    """The shipped value of a search key (``name`` or ``name[i]``; a switch as 0.0/1.0)."""
    if "[" in key:
        name, index = key[:-1].split("[")
        return float(getattr(params, name)[int(index)])
    return float(getattr(params, key))


def score(successes: int, breakaways: int) -> float:
    """Successes minus :data:`BREAKAWAY_PENALTY` per breakaway."""
    return successes - BREAKAWAY_PENALTY * breakaways


def _fly(args: tuple[str, list[str], int]) -> tuple[bool, bool, float]:
    """(success, breakaway, miss [m]) of one seed with the given overrides."""
    scenario_name, overrides, seed = args
    scenario = load_scenario(resolve_scenario_name(scenario_name))
    params = build_params(None, overrides, scenario)
    m = run_seed(scenario, params, seed).result.metrics
    return bool(m.success), bool(m.breakaway), float(m.miss_distance_m)


def evaluate(scenario: str, overrides: list[str], seeds: Sequence[int],
             workers: int) -> tuple[int, int, float]:
    """(successes, breakaways, median miss [m]) over ``seeds``."""
    jobs = [(scenario, overrides, int(s)) for s in seeds]
    rows = map_with_progress(_fly, jobs, workers, "tune", False)
    misses = [r[2] for r in rows if math.isfinite(r[2])]
    return (sum(r[0] for r in rows), sum(r[1] for r in rows),
            float(np.median(misses)) if misses else math.nan)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: random search, then confirmation of the best draws on fresh tuning seeds."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.tune",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--draws", type=int, default=80)
    ap.add_argument("--seeds", type=int, default=24)
    ap.add_argument("--first-seed", type=int, default=MIN_TUNING_SEED)
    ap.add_argument("--confirm-seeds", type=int, default=40)
    ap.add_argument("--confirm-top", type=int, default=4)
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--rng-seed", type=int, default=0)
    ap.add_argument("--spread", type=float, default=0.0,
                    help="local search: each value within shipped / S .. shipped * S (S > 1); "
                    "0: the whole space")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--max-wall-min", type=float, default=math.inf,
                    help="stop drawing after this many minutes (the confirmation still runs)")
    ap.add_argument("--out", type=Path, default=Path("ampc_tune"))
    args = ap.parse_args(argv)
    if refuses_evaluation_seeds(args.first_seed):
        return 2
    shipped = AmpcParams()
    base = {name: [float(v) for v in getattr(shipped, name)]
            for name in ("q_position", "q_velocity", "q_body", "r_increment",
                         "reference_error_limit_m")}
    rng = np.random.default_rng(args.rng_seed)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    args.out.mkdir(parents=True, exist_ok=True)
    names = [d.name for d in SEARCH_SPACE]
    start = time.monotonic()
    draws: list[tuple[float, list[str], dict[str, float]]] = []
    with (args.out / "draws.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["draw", *names, "score", "successes", "breakaways", "miss_median_m"])
        for k in range(args.draws):
            if (time.monotonic() - start) / 60.0 > args.max_wall_min:
                break
            values = {} if k == 0 else {
                d.name: d.sample(rng, shipped_value(shipped, d.name), args.spread)
                for d in SEARCH_SPACE}
            overrides = overrides_for(values, base)
            ok, brk, miss = evaluate(args.scenario, overrides, seeds, args.workers)
            s = score(ok, brk)
            draws.append((s, overrides, values))
            writer.writerow([k, *(f"{values[n]:.6g}" if n in values else "shipped"
                                  for n in names), s, ok, brk, f"{miss:.4f}"])
            fh.flush()
            print(f"draw {k:3d}: score {s:5.1f} ({ok}/{len(seeds)} docked, {brk} breakaways,"
                  f" median miss {miss:.3f} m)  {time.monotonic() - start:6.0f} s", flush=True)
    best = sorted(range(len(draws)), key=lambda i: -draws[i][0])[: args.confirm_top]
    if 0 not in best:
        best.append(0)
    confirm = range(args.first_seed + args.seeds,
                    args.first_seed + args.seeds + args.confirm_seeds)
    results = []
    with (args.out / "confirm.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["draw", "score", "successes", "breakaways", "miss_median_m",
                         "overrides"])
        for i in best:
            ok, brk, miss = evaluate(args.scenario, draws[i][1], confirm, args.workers)
            results.append((score(ok, brk), i))
            writer.writerow([i, score(ok, brk), ok, brk, f"{miss:.4f}", " ".join(draws[i][1])])
            print(f"confirm draw {i:3d}: {ok}/{len(confirm)} docked, {brk} breakaways, "
                  f"median miss {miss:.3f} m", flush=True)
    top = max(results)[1]
    print(f"best confirmed draw {top}:", " ".join(f"-p '{o}'" for o in draws[top][1]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
