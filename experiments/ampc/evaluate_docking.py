"""Docking-phase evaluation of the AMPC: ``python -m experiments.ampc.evaluate_docking``.

A thin wrapper on the shared campaign runner (``refuel montecarlo default --controllers ampc``):
each run is :func:`refuel_mission.inprocess.run_docking` (JSBSim plant, hose-drogue, mode switch
with its breakaway limits, the nodes' message conversion) from the 10 m handover point of
``scenario.with_seed(seed)``; metrics are :func:`refuel_evaluation.metrics.compute_metrics`
(DESIGN §5); the campaign summary, the Wilson interval, the CSV and the miss/closure plot are
:mod:`refuel_evaluation.campaign`'s. What this module adds: an :class:`AmpcController` built from
this package's YAML plus ``-p name:=value`` overrides (the shared runner builds controllers by
name from the shipped YAML only), and the controller's own figures (X RMSE against its gated
plan, fallback cycles, cycle-time p99, deadline misses, median/p95 miss, breakaway reasons).
With no overrides the runs are the shared runner's runs (same seeds, same trajectories).

* success: the probe tip crosses the drogue's capture plane within 0.3 m at a closure speed of
  0.5..1.5 m/s, before the time limit, without breakaway;
* windowed RMSE per axis over [t0 + 2 s, first crossing] (tanker frame, probe tip minus drogue):
  Y and Z against the drogue, X against the controller's planned closure profile (its ramp to
  ``closure_speed_mps``; :class:`~refuel_ampc_node.reference.ClosureProfile`); the mission's X
  RMSE against X(t0) + 1 m/s (t - t0) is in the CSV too (``rmse_x_m``);
* terminal miss and closure speed at the capture plane; saturation rate (share of 50 Hz command
  cycles beyond ±25° or 60°/s before the actuators clip).

Prints the shared summary table (success with its Wilson 95 % interval) plus the AMPC figures and
writes ``runs.csv`` (the shared columns plus the AMPC's), ``campaign.png`` (the shared plot),
``docking.png`` (Y/Z error traces) and ``closure.png`` (the judged closure against the one along
the track and the plane's tilt) into ``--out``. Runs go to a process pool (``--workers``,
default 2).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import (
    NODE_NAME,
    AmpcParams,
    default_params_file,
    scenario_overrides,
)
from refuel_core.constants import CAPTURE_RADIUS_M, CLOSURE_SPEED_MAX_MPS, CLOSURE_SPEED_MIN_MPS
from refuel_core.frames import ned_to_tanker
from refuel_core.params import ParameterError, load_params
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import embedded_scenarios, load_scenario
from refuel_evaluation.campaign import (
    RunResult,
    map_with_progress,
    markdown_table,
    plot_campaign,
)
from refuel_evaluation.campaign import summarise as shared_summarise
from refuel_evaluation.metrics import DEFAULT_WINDOW_START_S, compute_metrics
from refuel_mission.inprocess import run_docking
from refuel_sim_node.aircraft_params import RECEIVER, ReceiverParams

FloatArray = npt.NDArray[np.float64]

#: Scenario name the paper's setting goes by; the embedded ``default`` scenario is the paper's
#: (wake + sigma_w = 3.0 m/s, bow wave off) when no separate ``paper`` file is shipped.
PAPER_SCENARIO = "paper"
PAPER_SCENARIO_FALLBACK = "default"
#: Default process count: the machines have two cores.
DEFAULT_WORKERS = 2
#: Name the receiver variation's parameters are reported under (``-r name:=value``).
RECEIVER_VARIATION_NAME = "receiver"


@dataclass(frozen=True)
class RunRecord:
    """One run: the shared runner's record (``result.metrics``: DockingMetrics), the AMPC's own
    counters and the trace for the plot (t (T,) [s], tip minus drogue (T, 3) [m])."""

    result: RunResult
    rmse_x_plan_m: float
    fallbacks: int
    cycle_p99_ms: float
    deadline_misses: int
    t_s: FloatArray
    rel_tanker_m: FloatArray
    crossing_t_s: float = math.nan
    #: Wave-offs the closure plan flew before the first crossing's outcome (0 without one).
    wave_offs: int = 0
    #: Closure speed of the first crossing along the capture plane's normal [m/s], the one the
    #: success criterion judges (``result.metrics.closure_speed_mps`` is along the tanker's
    #: track, as on the wire); NaN without a crossing.
    closure_normal_mps: float = math.nan
    #: Angle of the capture plane's normal below the tanker's track at the crossing [deg]: the
    #: plane leans with the hose, so the probe's vertical velocity relative to the drogue adds
    #: sin(tilt) of itself to the normal closure.
    plane_tilt_deg: float = math.nan

    @property
    def seed(self) -> int:
        """The run's seed."""
        return self.result.seed

    @property
    def metrics(self) -> dict[str, float | bool | str]:
        """The shared metrics as a dict plus ``rmse_x_plan_m``."""
        return {**self.result.metrics.as_dict(), "rmse_x_plan_m": self.rmse_x_plan_m}


def resolve_scenario_name(name: str) -> str:
    """The scenario to load for ``name`` (``paper`` maps to ``default`` if not shipped)."""
    if name == PAPER_SCENARIO and PAPER_SCENARIO not in embedded_scenarios():
        return PAPER_SCENARIO_FALLBACK
    return name


def build_params(params_file: str | Path | None, overrides: Sequence[str],
                 scenario: ScenarioParams) -> AmpcParams:
    """AmpcParams from the YAML and overrides, with what the scenario sets (its tanker track,
    whether the drogue is measured: refuel_ampc_node.params.scenario_parameters)."""
    path = default_params_file() if params_file is None else Path(params_file)
    return load_params(AmpcParams, NODE_NAME, params_file=path,
                       overrides=[*scenario_overrides(scenario), *overrides])


def build_receiver(overrides: Sequence[str]) -> ReceiverParams:
    """The shipped receiver with ``group.name:=value`` overrides (for example
    ``propulsion.time_constant_s:=0.3``), validated like every parameter set; the receiver
    itself when there are none."""
    if not overrides:
        return RECEIVER
    return load_params(ReceiverParams, RECEIVER_VARIATION_NAME, overrides=overrides)


def run_seed(scenario: ScenarioParams, params: AmpcParams, seed: int,
             aircraft: ReceiverParams = RECEIVER) -> RunRecord:
    """Fly one seeded docking run in this process (the shared in-process runner); ``aircraft``
    is the receiver both the plant and the AMPC's prediction model are built from."""
    controller = AmpcController(params, aircraft)
    result = run_docking(scenario.with_seed(seed), controller, aircraft=aircraft)
    trace = result.trace
    # The controller's cycle times, from its diagnostics after every tick (one per MPC cycle).
    cycle_ms = controller.cycle_times_ms
    p99 = float(np.percentile(np.array(cycle_ms), 99)) if cycle_ms else math.nan
    crossing = result.first_crossing
    closure_normal, tilt = math.nan, math.nan
    if crossing is not None:
        closure_normal = crossing.closure_speed_mps
        normal = ned_to_tanker(crossing.plane_normal_ned, scenario.tanker_track_rad)
        # The normal points aft (-X) and down (-Z up): its downward angle from the track.
        tilt = math.degrees(math.atan2(-float(normal[2]), -float(normal[0])))
    return RunRecord(
        RunResult(seed, controller.name, compute_metrics(trace)),
        _rmse_x_against_plan(controller, trace.t_s, trace.rel_tanker_m, trace.crossing_t_s),
        controller.optimiser.fallbacks, p99, controller.deadline_misses, trace.t_s,
        trace.rel_tanker_m, trace.crossing_t_s, controller.closure_profile.wave_offs
        if controller.closure_profile is not None else 0, closure_normal, tilt,
    )


def _rmse_x_against_plan(controller: object, t_s: FloatArray, rel: FloatArray,
                         crossing_t_s: float) -> float:
    """X RMSE [m] against the controller's own (gated) closure plan over the mission's window."""
    profile = getattr(controller, "closure_profile", None)
    if profile is None or len(t_s) == 0:
        return math.nan
    t_end = crossing_t_s if math.isfinite(crossing_t_s) else float(t_s[-1])
    window = (t_s >= t_s[0] + DEFAULT_WINDOW_START_S) & (t_s <= t_end)
    if not np.any(window):
        return math.nan
    err = rel[window, 0] - profile.position_m(t_s[window])
    return float(np.sqrt(np.mean(err**2)))


def _run_star(args: tuple[ScenarioParams, AmpcParams, int, ReceiverParams]) -> RunRecord:
    return run_seed(*args)


def run_campaign(scenario: ScenarioParams, params: AmpcParams, seeds: Sequence[int],
                 workers: int = DEFAULT_WORKERS, progress: bool = True,
                 aircraft: ReceiverParams = RECEIVER) -> list[RunRecord]:
    """Every seed, in seed order, on ``workers`` processes."""
    jobs = [(scenario, params, int(s), aircraft) for s in seeds]
    return map_with_progress(_run_star, jobs, workers, "ampc docking", progress)


def summarise(records: Sequence[RunRecord]) -> dict[str, float]:
    """Campaign figures: the shared summary (success, Wilson interval, means) plus the AMPC's."""
    shared = shared_summarise([r.result for r in records])
    ms = [r.result.metrics for r in records]
    miss = np.array([m.miss_distance_m for m in ms])
    closure = np.array([m.closure_speed_mps for m in ms])
    normal = np.array([r.closure_normal_mps for r in records])
    tilt = np.array([r.plane_tilt_deg for r in records])
    crossed = np.isfinite(miss)
    inside = crossed & (miss <= CAPTURE_RADIUS_M)

    def finite_or_nan(fn: object, a: FloatArray) -> float:
        return float(fn(a[np.isfinite(a)])) if np.any(np.isfinite(a)) else math.nan  # type: ignore[operator]

    return {
        "runs": float(shared.runs),
        "successes": float(shared.successes),
        "success_rate": shared.success_rate,
        "success_wilson_lo": shared.success_ci95[0],
        "success_wilson_hi": shared.success_ci95[1],
        "runs_with_saturation": float(sum(m.saturation_rate > 0.0 for m in ms)),
        "saturation_rate_mean": shared.saturation_rate,
        "rmse_x_m": finite_or_nan(np.mean, np.array([r.rmse_x_plan_m for r in records])),
        "rmse_x_mission_m": shared.rmse_x_m,
        "rmse_y_m": shared.rmse_y_m,
        "rmse_z_m": shared.rmse_z_m,
        "crossed": float(np.sum(crossed)),
        "miss_mean_m": shared.miss_mean_m,
        "miss_median_m": finite_or_nan(np.median, miss),
        "miss_p95_m": finite_or_nan(lambda a: np.percentile(a, 95), miss),
        "closure_mean_mps": shared.closure_mean_mps,
        "closure_min_mps": finite_or_nan(np.min, closure),
        "closure_max_mps": finite_or_nan(np.max, closure),
        "closure_normal_mean_mps": finite_or_nan(np.mean, normal),
        "closure_normal_min_mps": finite_or_nan(np.min, normal),
        "closure_normal_max_mps": finite_or_nan(np.max, normal),
        # Crossings inside the radius whose plane-normal closure left the DESIGN §5 window.
        "closure_too_slow": float(np.sum(inside & (normal < CLOSURE_SPEED_MIN_MPS))),
        "closure_too_fast": float(np.sum(inside & (normal > CLOSURE_SPEED_MAX_MPS))),
        "plane_tilt_mean_deg": finite_or_nan(np.mean, tilt),
        "breakaways": float(shared.breakaways),
        "fallback_cycles": float(sum(r.fallbacks for r in records)),
        "deadline_misses": float(sum(r.deadline_misses for r in records)),
        "wave_offs": float(sum(r.wave_offs for r in records)),
        "runs_with_wave_off": float(sum(r.wave_offs > 0 for r in records)),
        "cycle_p99_ms_max": finite_or_nan(np.max, np.array([r.cycle_p99_ms for r in records])),
    }


def breakaway_reasons(records: Sequence[RunRecord]) -> dict[str, int]:
    """How many runs broke away for each reason."""
    return dict(Counter(r.result.metrics.breakaway_reason for r in records
                        if r.result.metrics.breakaway))


def format_summary(summary: dict[str, float], scenario_name: str,
                   reasons: dict[str, int] | None = None) -> str:
    """Human-readable report of :func:`summarise`."""
    s = summary
    why = ", ".join(f"{k}: {v}" for k, v in sorted((reasons or {}).items())) or "-"
    return "\n".join([
        f"AMPC docking phase, scenario {scenario_name}: {int(s['runs'])} runs",
        f"  success           {int(s['successes'])}/{int(s['runs'])} = "
        f"{100 * s['success_rate']:.1f} % (Wilson 95 %: {100 * s['success_wilson_lo']:.1f} - "
        f"{100 * s['success_wilson_hi']:.1f} %)",
        f"  saturation        {int(s['runs_with_saturation'])} runs with any; mean rate "
        f"{100 * s['saturation_rate_mean']:.3f} % of cycles",
        "  windowed RMSE     (t0 + 2 s .. crossing; Y, Z vs drogue, X vs the AMPC's gated plan) "
        f"X {s['rmse_x_m']:.3f}  Y {s['rmse_y_m']:.3f}  Z {s['rmse_z_m']:.3f} m "
        f"(X vs the shared planned profile: {s['rmse_x_mission_m']:.3f} m)",
        f"  terminal miss     {int(s['crossed'])} runs crossed; median {s['miss_median_m']:.3f} m,"
        f" mean {s['miss_mean_m']:.3f} m, p95 {s['miss_p95_m']:.3f} m",
        f"  closure speed     along the tanker's track: mean {s['closure_mean_mps']:.3f} m/s "
        f"(min {s['closure_min_mps']:.3f}, max {s['closure_max_mps']:.3f})",
        f"                    along the capture plane's normal (judged): mean "
        f"{s['closure_normal_mean_mps']:.3f} m/s (min {s['closure_normal_min_mps']:.3f}, max "
        f"{s['closure_normal_max_mps']:.3f}); inside the radius but too slow "
        f"{int(s['closure_too_slow'])}, too fast {int(s['closure_too_fast'])}; plane tilted "
        f"{s['plane_tilt_mean_deg']:.1f} deg below the track on average",
        f"  breakaways        {int(s['breakaways'])} ({why})",
        f"  controller        fallback cycles {int(s['fallback_cycles'])}; cycles slower than "
        f"dt_s {int(s['deadline_misses'])}; worst per-run cycle p99 {s['cycle_p99_ms_max']:.2f} ms",
        f"  wave-offs         {int(s['wave_offs'])} in {int(s['runs_with_wave_off'])} runs",
    ])


def write_outputs(records: Sequence[RunRecord], summary: dict[str, float], out: Path,
                  scenario_name: str) -> tuple[Path, Path]:
    """``runs.csv`` (shared columns plus the AMPC's), ``campaign.png`` (the shared miss/closure
    plot), ``docking.png`` (Y/Z error traces to the first crossing) and ``closure.png``
    (:func:`plot_closures`); returns the CSV's and docking.png's paths."""
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "runs.csv"
    keys = list(records[0].metrics.keys()) if records else []
    with csv_path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["seed", *keys, "fallback_cycles", "cycle_p99_ms", "deadline_misses",
                         "wave_offs", "closure_normal_mps", "plane_tilt_deg"])
        for r in records:
            writer.writerow([r.seed, *(r.metrics[k] for k in keys), r.fallbacks,
                             f"{r.cycle_p99_ms:.4f}", r.deadline_misses, r.wave_offs,
                             r.closure_normal_mps, r.plane_tilt_deg])
    plot_campaign({"ampc": [r.result for r in records]}, out / "campaign.png")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for r in records:
        # Up to the first crossing of the capture plane (what the metrics judge); runs that
        # never cross are drawn to their end, a breakaway's back-off manoeuvre included.
        keep = r.t_s <= r.crossing_t_s if math.isfinite(r.crossing_t_s) else np.ones_like(
            r.t_s, dtype=bool)
        t = r.t_s[keep] - r.t_s[0]
        colour = "tab:green" if r.result.metrics.success else "tab:red"
        axes[0].plot(t, r.rel_tanker_m[keep, 1], color=colour, lw=0.6, alpha=0.6)
        axes[1].plot(t, r.rel_tanker_m[keep, 2], color=colour, lw=0.6, alpha=0.6)
    for ax, label in zip(axes, ("Y", "Z"), strict=True):
        ax.set_xlabel("time since handover [s]")
        ax.set_ylabel(f"probe tip - drogue, {label} [m] (to first crossing)")
        ax.set_ylim(-4.0, 4.0)
        ax.axhline(CAPTURE_RADIUS_M, color="k", lw=0.5, ls="--")
        ax.axhline(-CAPTURE_RADIUS_M, color="k", lw=0.5, ls="--")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"AMPC docking, scenario {scenario_name}: "
                 f"{int(summary['successes'])}/{int(summary['runs'])} successful")
    fig.tight_layout()
    png_path = out / "docking.png"
    fig.savefig(png_path, dpi=120)
    plt.close(fig)
    plot_closures(records, out / "closure.png", scenario_name)
    return csv_path, png_path


def plot_closures(records: Sequence[RunRecord], path: Path, scenario_name: str) -> None:
    """``closure.png``: per crossing, the judged closure (along the capture plane's normal)
    against the one along the tanker's track, and against the plane's tilt; the DESIGN §5
    window shaded; successes green, failures red."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    crossed = [r for r in records if math.isfinite(r.closure_normal_mps)]
    colours = ["tab:green" if r.result.metrics.success else "tab:red" for r in crossed]
    normal = [r.closure_normal_mps for r in crossed]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    axes[0].scatter([r.result.metrics.closure_speed_mps for r in crossed], normal, c=colours,
                    s=14)
    axes[0].set_xlabel("closure along the tanker's track [m/s]")
    top = max([CLOSURE_SPEED_MAX_MPS + 0.5, *normal])
    axes[0].plot([0.0, top], [0.0, top], color="k", lw=0.5, ls=":")
    axes[1].scatter([r.plane_tilt_deg for r in crossed], normal, c=colours, s=14)
    axes[1].set_xlabel("capture plane's tilt below the track [deg]")
    axes[0].set_ylabel("closure along the plane's normal (judged) [m/s]")
    for ax in axes:
        ax.axhspan(CLOSURE_SPEED_MIN_MPS, CLOSURE_SPEED_MAX_MPS, color="tab:green", alpha=0.08)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"AMPC docking, scenario {scenario_name}: closure at the first crossing "
                 f"({len(crossed)} crossings; shaded: the 0.5-1.5 m/s window)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status (0 even when the target is missed, 2 for a
    parameter at fault)."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.evaluate_docking",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=50, help="number of seeds (0..N-1)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--scenario", default=PAPER_SCENARIO, help="embedded name or YAML path")
    ap.add_argument("--workers", type=int, default=DEFAULT_WORKERS)
    ap.add_argument("--out", type=Path, default=Path("ampc_docking_eval"))
    ap.add_argument("--params-file", default=None, help="AMPC YAML (default: the package's)")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                    help="AMPC parameter override (repeatable)")
    ap.add_argument("-s", "--scenario-param", action="append", default=[],
                    metavar="NAME:=VALUE", help="scenario override, e.g. "
                    "wind.turbulence.preset:=light (repeatable)")
    ap.add_argument("-r", "--receiver-param", action="append", default=[],
                    metavar="NAME:=VALUE", help="receiver variation for a sensitivity study, "
                    "flown by the plant and known to the AMPC's model, e.g. "
                    "propulsion.time_constant_s:=0.3 (repeatable; refuel_sim_node."
                    "aircraft_params.ReceiverParams)")
    args = ap.parse_args(argv)
    name = resolve_scenario_name(args.scenario)
    try:
        scenario = load_scenario(name, tuple(args.scenario_param))
        params = build_params(args.params_file, args.param, scenario)
        aircraft = build_receiver(args.receiver_param)
    except ParameterError as exc:
        # Configuration is checked before any run starts; the message names the field.
        print(f"{ap.prog}: error: {exc}", file=sys.stderr)
        return 2
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    start = time.perf_counter()
    records = run_campaign(scenario, params, seeds, workers=args.workers, aircraft=aircraft)
    summary = summarise(records)
    label = args.scenario if name == args.scenario else f"{args.scenario} (= {name})"
    if args.scenario_param or args.receiver_param:
        label += " with " + ", ".join([*args.scenario_param, *args.receiver_param])
    print(markdown_table([shared_summarise([r.result for r in records])]))
    print(format_summary(summary, label, breakaway_reasons(records)))
    csv_path, png_path = write_outputs(records, summary, args.out, label)
    print(f"  wrote {csv_path}, {png_path} and closure.png, campaign.png beside them "
          f"({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
