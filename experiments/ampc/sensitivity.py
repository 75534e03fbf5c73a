"""Receiver sensitivity study of the AMPC's docking: ``python -m experiments.ampc.sensitivity``.

One receiver parameter is swept over a list of values; at each value the same seeds of the same
scenario are flown by :func:`experiments.ampc.evaluate_docking.run_campaign` with the plant and
the AMPC's prediction model both built from the varied receiver (the controller knows the
aircraft it flies, as with the shipped one). The question it answers is what limits docking:
whether a failure mode is the controller's or the airframe's. The shipped study sweeps the
engine's thrust lag (``propulsion.time_constant_s``, shipped 1.0 s from the F-16 model of
Stevens and Lewis; the paper states none): the judged closure at the capture plane leaves the
0.5..1.5 m/s window when the basket swings in the last second, and only thrust moves the
receiver along the track.

Writes ``sensitivity.csv`` (one row per value: success with its Wilson 95 % interval, the
closure failures, misses, breakaways, the judged closure's spread) and ``sensitivity.png``
(success against the value, and the judged closure's range) into ``--out``, plus each value's
campaign outputs (``runs.csv`` and plots) in a subfolder.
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

from refuel_core.constants import CLOSURE_SPEED_MAX_MPS, CLOSURE_SPEED_MIN_MPS
from refuel_core.params import ParameterError
from refuel_core.scenarios import load_scenario

from experiments.ampc.evaluate_docking import (
    DEFAULT_WORKERS,
    PAPER_SCENARIO,
    build_params,
    build_receiver,
    resolve_scenario_name,
    run_campaign,
    summarise,
    write_outputs,
)

#: The study's default: the engine's thrust lag [s], the shipped value first.
DEFAULT_PARAMETER = "propulsion.time_constant_s"
DEFAULT_VALUES = (1.0, 0.7, 0.5, 0.3)
#: Columns of sensitivity.csv after the parameter's value.
SUMMARY_COLUMNS = ("runs", "successes", "success_rate", "success_wilson_lo", "success_wilson_hi",
                   "closure_too_slow", "closure_too_fast", "crossed", "miss_median_m",
                   "breakaways", "closure_normal_mean_mps", "closure_normal_min_mps",
                   "closure_normal_max_mps", "wave_offs")


@dataclass(frozen=True)
class SensitivityPoint:
    """One value of the swept parameter and its campaign summary (evaluate_docking's keys)."""

    value: float
    summary: dict[str, float]


def parse_values(text: str) -> tuple[float, ...]:
    """Comma-separated finite numbers, at least one (``1.0,0.5``); ValueError otherwise."""
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError as exc:
        raise ValueError(f"values must be comma-separated numbers, got {text!r}") from exc
    if not values or not all(math.isfinite(v) for v in values):
        raise ValueError(f"values must be one or more finite numbers, got {text!r}")
    return values


def write_table(points: Sequence[SensitivityPoint], parameter: str, path: Path) -> None:
    """sensitivity.csv: the parameter's value, then :data:`SUMMARY_COLUMNS`."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow([parameter, *SUMMARY_COLUMNS])
        for p in points:
            writer.writerow([p.value, *(f"{p.summary[c]:.6g}" for c in SUMMARY_COLUMNS)])


def plot_points(points: Sequence[SensitivityPoint], parameter: str, path: Path,
                label: str) -> None:
    """Success rate with its Wilson interval and the judged closure's range against the value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [p.value for p in points]
    rate = [100.0 * p.summary["success_rate"] for p in points]
    lo = [100.0 * (p.summary["success_rate"] - p.summary["success_wilson_lo"]) for p in points]
    hi = [100.0 * (p.summary["success_wilson_hi"] - p.summary["success_rate"]) for p in points]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.errorbar(x, rate, yerr=[lo, hi], fmt="o-", capsize=4, label="success (Wilson 95 %)")
    ax1.set_xlabel(parameter)
    ax1.set_ylabel("docking success [%]")
    ax1.set_ylim(top=101.0)
    ax1.grid(alpha=0.3)
    ax1.legend(loc="lower left")
    mean = [p.summary["closure_normal_mean_mps"] for p in points]
    low = [p.summary["closure_normal_min_mps"] for p in points]
    high = [p.summary["closure_normal_max_mps"] for p in points]
    ax2.fill_between(x, low, high, alpha=0.25, label="judged closure, min..max")
    ax2.plot(x, mean, "o-", label="judged closure, mean")
    for bound in (CLOSURE_SPEED_MIN_MPS, CLOSURE_SPEED_MAX_MPS):
        ax2.axhline(bound, color="k", ls="--", lw=0.8)
    ax2.set_xlabel(parameter)
    ax2.set_ylabel("closure along the capture plane's normal [m/s]")
    ax2.grid(alpha=0.3)
    ax2.legend(loc="upper left")
    fig.suptitle(f"AMPC docking against {parameter}: {label}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; 0 when the study ran, 2 for a parameter or value at fault."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.sensitivity",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--parameter", default=DEFAULT_PARAMETER,
                    help="receiver parameter to sweep, group.name (ReceiverParams)")
    ap.add_argument("--values", default=",".join(str(v) for v in DEFAULT_VALUES),
                    help="comma-separated values of the parameter")
    ap.add_argument("--seeds", type=int, default=100, help="number of seeds (0..N-1)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--scenario", default=PAPER_SCENARIO, help="embedded name or YAML path")
    ap.add_argument("--workers", type=int, default=DEFAULT_WORKERS)
    ap.add_argument("--out", type=Path, default=Path("ampc_sensitivity"))
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                    help="AMPC parameter override (repeatable)")
    args = ap.parse_args(argv)
    try:
        values = parse_values(args.values)
        scenario = load_scenario(resolve_scenario_name(args.scenario), ())
        params = build_params(None, args.param, scenario)
        receivers = [build_receiver([f"{args.parameter}:={v!r}"]) for v in values]
    except (ParameterError, ValueError) as exc:
        # Every value is checked before the first run starts.
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    args.out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    points = []
    for value, aircraft in zip(values, receivers, strict=True):
        records = run_campaign(scenario, params, seeds, workers=args.workers, aircraft=aircraft)
        summary = summarise(records)
        label = f"{args.scenario} with {args.parameter}:={value!r}"
        write_outputs(records, summary, args.out / f"{args.parameter}={value!r}", label)
        points.append(SensitivityPoint(value, summary))
        print(f"  {args.parameter} = {value!r}: success {int(summary['successes'])}/"
              f"{int(summary['runs'])} (Wilson {100 * summary['success_wilson_lo']:.1f} - "
              f"{100 * summary['success_wilson_hi']:.1f} %), closure too slow "
              f"{int(summary['closure_too_slow'])}, too fast {int(summary['closure_too_fast'])}, "
              f"breakaways {int(summary['breakaways'])}", flush=True)
    write_table(points, args.parameter, args.out / "sensitivity.csv")
    plot_points(points, args.parameter, args.out / "sensitivity.png",
                f"{args.scenario}, seeds {seeds.start}-{seeds.stop - 1}")
    print(f"  wrote {args.out / 'sensitivity.csv'} and sensitivity.png "
          f"({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
