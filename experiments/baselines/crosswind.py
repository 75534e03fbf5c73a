"""The crosswind case of paper §5.3.2: each controller's aileron command against the +-25 deg limit.

``python -m experiments.baselines.crosswind --out DIR [--seed S] [--controllers pid,...]
[--scenario paper_crosswind] [--set wind.crosswind.peak_mps:=10]``

The crosswind is a scenario option (group ``wind.crosswind``, :mod:`refuel_core.wind.crosswind`):
the embedded scenario ``paper_crosswind`` is the paper's scenario with the transient gust
superimposed at t = 12 s and the docking start 16 m behind the drogue, so the gust arrives in
mid-approach. It lives in the one shared wind field, so the receiver and the hose-drogue both fly
in it. Every controller (the registry's, or with ``--params-file`` / ``--ampc-params-file`` as in
:mod:`experiments.baselines.compare`) flies the same seeded run through the shared mission
runner (:func:`refuel_mission.inprocess.run_docking`, metrics by
:mod:`refuel_evaluation.metrics`);
the plot shows each controller's *requested* aileron (before the actuator clips it) with the
+-25 deg limit and the gust speed, plus the PID with its anti-windup off (the windup the paper
describes). The time series go to ``crosswind_runs.csv`` beside the plot.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from refuel_baseline_node.pid import AntiWindup, PidController, PidParams
from refuel_core.constants import RAD_TO_DEG, SURFACE_LIMIT_RAD
from refuel_core.records import Controller
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.trace import RunTrace
from refuel_core.wind.crosswind import TransientCrosswind
from refuel_evaluation.metrics import DockingMetrics, compute_metrics
from refuel_mission.inprocess import run_docking

from experiments.baselines.compare import controller_specs
from experiments.baselines.flights import build
from refuel_baseline_node.config import load_baseline_params

#: Name of the PID variant with anti-windup off in the plot.
WINDUP_VARIANT_NAME = "pid_windup_off"
#: The embedded scenario of the case.
CROSSWIND_SCENARIO = "paper_crosswind"
#: Samples of the gust curve in the plot.
GUST_PLOT_SAMPLES = 600


@dataclass(frozen=True)
class CrosswindRun:
    """One controller's run of the case: its trace and metrics."""

    controller: str
    trace: RunTrace
    metrics: DockingMetrics

    @property
    def max_abs_aileron_cmd_rad(self) -> float:
        """Largest requested aileron magnitude over the controller's own commands [rad]."""
        ail = self.trace.surfaces_cmd_rad[: self.trace.n_controller_commands(), 1]
        return float(np.max(np.abs(ail))) if ail.size else 0.0


def fly_case(scenario: ScenarioParams, controllers: Sequence[Controller]) -> list[CrosswindRun]:
    """Fly the (seeded) scenario once per controller through the shared runner."""
    runs = []
    for controller in controllers:
        trace = run_docking(scenario, controller).trace
        runs.append(CrosswindRun(controller.name, trace, compute_metrics(trace)))
    return runs


def plot_ailerons(runs: Sequence[CrosswindRun], gust: TransientCrosswind, path: Path,
                  limit_rad: float = SURFACE_LIMIT_RAD) -> None:
    """PNG of every run's requested aileron [deg] against +-limit, with the gust speed."""
    matplotlib.use("Agg")
    fig, (ax, ax_g) = plt.subplots(2, 1, sharex=True, figsize=(9, 6),
                                   gridspec_kw={"height_ratios": [3, 1]})
    t_max = 0.0
    for run in runs:
        t = run.trace.command_t_s
        ax.plot(t, run.trace.surfaces_cmd_rad[:, 1] * RAD_TO_DEG, label=run.controller)
        t_max = max(t_max, float(t[-1]) if t.size else 0.0)
    lim = limit_rad * RAD_TO_DEG
    for sign in (1.0, -1.0):
        ax.axhline(sign * lim, color="k", linestyle="--", linewidth=1.0)
    ax.text(0.0, lim, f" +-{lim:.0f} deg limit", va="bottom")
    ax.set_ylabel("aileron command [deg]")
    ax.set_title("Transient crosswind (paper §5.3.2): requested aileron")
    ax.legend(loc="lower left", ncol=3, fontsize=8)
    ax.grid(True, alpha=0.3)
    p = gust.params
    t = np.linspace(0.0, max(t_max, p.onset_s + p.duration_s), GUST_PLOT_SAMPLES)
    ax_g.plot(t, [gust.speed_mps(float(x)) for x in t], color="tab:gray")
    ax_g.set_ylabel("gust [m/s]")
    ax_g.set_xlabel("time since handover [s]")
    ax_g.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_runs_csv(runs: Sequence[CrosswindRun], path: Path) -> None:
    """The requested surfaces of every run, one row per command."""
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["controller", "t_s", "elevator_cmd_rad", "aileron_cmd_rad",
                         "rudder_cmd_rad"])
        for run in runs:
            for t, cmd in zip(run.trace.command_t_s, run.trace.surfaces_cmd_rad, strict=True):
                writer.writerow([run.controller, f"{t:.3f}", *(f"{c:.6f}" for c in cmd)])


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (see module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.baselines.crosswind",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", default=CROSSWIND_SCENARIO,
                        help="embedded name or YAML path (needs wind.crosswind.enabled)")
    parser.add_argument("--controllers", default="pid,fuzzy_pid,ndi,ampc")
    parser.add_argument("--params-file", type=Path, action="append", default=[])
    parser.add_argument("--ampc-params-file", type=Path, default=None)
    parser.add_argument("--set", action="append", default=[], metavar="NAME:=VALUE",
                        help="scenario override, e.g. wind.crosswind.peak_mps:=10")
    parser.add_argument("--no-windup-variant", action="store_true",
                        help="leave out the PID with anti-windup off")
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario, tuple(args.set)).with_seed(args.seed)
    except ValueError as exc:
        parser.error(str(exc))
    if not scenario.wind.crosswind.enabled:
        parser.error(f"scenario {args.scenario!r} has no crosswind (wind.crosswind.enabled)")
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    try:
        specs = controller_specs(names, args.params_file, args.ampc_params_file)
    except ValueError as exc:
        parser.error(str(exc))
    controllers: list[Controller] = []
    for spec in specs:
        controllers.append(build(spec, scenario))
        if spec.name == "pid" and not args.no_windup_variant:
            # The paper's point (§5.3.2) is integrator windup: show the PID without anti-windup.
            pid: PidParams = (spec.params if spec.params is not None
                              else load_baseline_params().pid)
            controllers.append(PidController(replace(pid, anti_windup=AntiWindup.OFF),
                                             name=WINDUP_VARIANT_NAME))
    runs = fly_case(scenario, controllers)
    args.out.mkdir(parents=True, exist_ok=True)
    gust = TransientCrosswind(scenario.wind.crosswind, scenario.tanker_track_rad)
    plot_ailerons(runs, gust, args.out / "crosswind_aileron.png")
    write_runs_csv(runs, args.out / "crosswind_runs.csv")
    for run in runs:
        m = run.metrics
        outcome = "docked" if m.success else (
            f"breakaway ({m.breakaway_reason})" if m.breakaway else
            "missed" if m.crossed else "no crossing")
        print(f"{run.controller:15s} max |aileron cmd| "
              f"{run.max_abs_aileron_cmd_rad * RAD_TO_DEG:6.1f} deg  saturation "
              f"{100 * m.saturation_rate:5.1f} %  {outcome}  miss {m.miss_distance_m:.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
