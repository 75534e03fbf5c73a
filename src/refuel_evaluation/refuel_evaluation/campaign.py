"""Monte Carlo campaigns: many seeded docking runs in parallel processes, or on a Ray cluster.

Each run is :func:`refuel_mission.inprocess.run_docking` (the graph's cores and message
conversion in one process) for ``scenario.with_seed(seed)``. On one machine the runs go to a
process pool with a progress bar; with ``ray_address`` they go to a Ray cluster
(``ray.init(address=...)``, DESIGN §6) — never a home-made scheduler.

The paper compares its docking controllers over the docking phase (Tables 2 and 3), and its own
system as the whole chain. :func:`paper_comparison` gives each controller its run that way:
:data:`FULL_CHAIN_NAME` (``sac-ampc``) flies the whole mission (SAC rendezvous from the
observation area, then the AMPC), every other controller the docking phase from the 10 m
handover point, both in the same world (wind, tanker, drogue, sensing).

The other comparison, every docking controller behind the same SAC rendezvous, is a campaign
name too: ``sac-<docking controller>`` (:data:`FULL_CHAIN_PREFIX`; ``sac-pid``,
``sac-fuzzy_pid``, ``sac-ndi``, :data:`BEHIND_SAC_NAMES`, and ``sac-<anything the registry
builds>``, ``sac-pid_fair`` say) flies the whole mission with that controller docking from the
handover. A baseline behind the SAC stands by while far and restarts at the handover range
(refuel_baseline_node.engagement), as the AMPC does.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from refuel_core.constants import CAPTURE_RADIUS_M, CLOSURE_SPEED_MAX_MPS, CLOSURE_SPEED_MIN_MPS
from refuel_core.scenario import MissionPhase, ScenarioParams
from refuel_core.statistics import wilson_interval
from refuel_core.threads import limit_math_threads
from refuel_drogue_node.capture import CaptureOutcome
from refuel_mission.inprocess import run_mission
from refuel_mission.registry import AMPC_NAME, BASELINE_NAMES, RENDEZVOUS_NAME, make_controller

from refuel_evaluation.metrics import DockingMetrics, compute_metrics, json_safe

J = TypeVar("J")
R = TypeVar("R")

#: Prefix of a campaign name that flies the whole mission: the SAC rendezvous, then the docking
#: controller named after the prefix (``sac-ampc``, ``sac-pid``).
FULL_CHAIN_PREFIX = f"{RENDEZVOUS_NAME}-"
#: Campaign name of the paper's whole chain: the SAC rendezvous, then the AMPC docking.
FULL_CHAIN_NAME = f"{FULL_CHAIN_PREFIX}{AMPC_NAME}"
#: Docking controller of :data:`FULL_CHAIN_NAME`.
FULL_CHAIN_DOCKING = AMPC_NAME
#: The paper's baselines behind the SAC rendezvous (whole missions): the other comparison.
BEHIND_SAC_NAMES = tuple(f"{FULL_CHAIN_PREFIX}{b}" for b in BASELINE_NAMES)
#: Embedded scenarios whose approach (phase, start, spread, time limit) a controller flies when
#: the campaign's scenario is of the other phase: the whole mission and the docking phase.
APPROACH_SCENARIO = {MissionPhase.FULL: "full", MissionPhase.DOCKING: "default"}
#: The fields of a scenario that make its approach; the others make its world.
APPROACH_FIELDS = (
    "name",
    "phase",
    "time_limit_s",
    "rendezvous_start_tanker_m",
    "docking_start_tanker_m",
    "start_spread_tanker_m",
    "docking_controller",
    "seed",
)


def full_chain_docking(controller_name: str) -> str | None:
    """The docking controller of a whole-mission campaign name (``sac-pid`` -> ``pid``), None
    for any other name (a docking controller flown from the handover point)."""
    name = controller_name.strip()
    if name.startswith(FULL_CHAIN_PREFIX) and len(name) > len(FULL_CHAIN_PREFIX):
        return name[len(FULL_CHAIN_PREFIX):]
    return None


def docking_name(controller_name: str) -> str:
    """The registry name of the docking controller a campaign name flies (``sac-pid`` ->
    ``pid``, ``pid`` -> ``pid``)."""
    docking = full_chain_docking(controller_name)
    return controller_name.strip() if docking is None else docking


def phase_of(controller_name: str) -> MissionPhase:
    """The phase a controller is compared over: the whole mission for a ``sac-<docking>``
    name (:data:`FULL_CHAIN_NAME`, :data:`BEHIND_SAC_NAMES`), the docking phase for every other
    (the paper's docking controllers)."""
    if full_chain_docking(controller_name) is not None:
        return MissionPhase.FULL
    return MissionPhase.DOCKING


def same_world(a: ScenarioParams, b: ScenarioParams) -> bool:
    """Whether ``a`` and ``b`` differ in their approach only (:data:`APPROACH_FIELDS`)."""
    return all(
        getattr(a, f.name) == getattr(b, f.name)
        for f in fields(ScenarioParams)
        if f.name not in APPROACH_FIELDS
    )


def paper_comparison(
    scenario: ScenarioParams, controller_name: str, overrides: tuple[str, ...] = ()
) -> ScenarioParams:
    """The scenario ``controller_name`` flies in a campaign on ``scenario``: ``scenario`` itself
    when its phase is the controller's (:func:`phase_of`), otherwise its world with the approach
    of the embedded scenario of that phase (:data:`APPROACH_SCENARIO`, loaded with the same
    ``overrides``); named after that scenario when the worlds are the same, else
    ``<scenario>_<phase>``."""
    from refuel_core.scenarios import load_scenario

    phase = phase_of(controller_name)
    if scenario.phase is phase:
        return scenario
    reference = load_scenario(APPROACH_SCENARIO[phase], overrides)
    approach: dict[str, Any] = {
        name: getattr(reference, name) for name in APPROACH_FIELDS if name not in ("seed",)
    }
    if not same_world(scenario, reference):
        approach["name"] = f"{scenario.name}_{phase.value}"
    approach["docking_controller"] = scenario.docking_controller
    return replace(scenario, **approach)


@dataclass(frozen=True)
class RunResult:
    """One run of a campaign."""

    seed: int
    controller: str
    metrics: DockingMetrics
    #: Closure speed of the first crossing along the capture plane's normal, what success is
    #: judged on [m/s] (NaN: no crossing, or not recorded).
    closure_normal_mps: float = math.nan
    #: Outcome of the first crossing (:class:`refuel_drogue_node.capture.CaptureOutcome` value;
    #: "" when the probe never crossed within the report radius).
    crossing_outcome: str = ""

    @property
    def unsafe_contact(self) -> bool:
        """True when the probe struck the drogue: it crossed the capture plane within the report
        radius faster than the capture window (what the mode switch's strike guard prevents)."""
        return self.crossing_outcome == CaptureOutcome.CLOSURE_TOO_FAST.value


def run_one(scenario: ScenarioParams, controller_name: str, seed: int) -> RunResult:
    """Fly ``scenario`` with ``seed`` and the controller ``controller_name`` (in this process).

    ``controller_name`` is anything :func:`refuel_mission.registry.make_controller` takes (a
    built-in, an entry-point name, ``package.module:callable``): the worker builds the controller
    itself from that string, so a plug-in never has to be pickled. A ``sac-<docking>`` name
    (:data:`FULL_CHAIN_NAME`, :data:`BEHIND_SAC_NAMES`) docks with the controller after the
    prefix and needs a FULL scenario. A FULL scenario is flown with the SAC rendezvous first.
    """
    seeded = scenario.with_seed(seed)
    docking = docking_name(controller_name)
    if full_chain_docking(controller_name) is not None and seeded.phase is not MissionPhase.FULL:
        raise ValueError(f"{controller_name} flies the whole mission: a FULL scenario")
    rendezvous = (
        make_controller(RENDEZVOUS_NAME, seeded) if seeded.phase is MissionPhase.FULL else None
    )
    result = run_mission(seeded, make_controller(docking, seeded), rendezvous)
    crossing = result.first_crossing
    closure_normal = crossing.closure_speed_mps if crossing is not None else math.nan
    outcome = crossing.outcome.value if crossing is not None else ""
    return RunResult(seed, controller_name, compute_metrics(result.trace), closure_normal,
                     outcome)


def _run_star(args: tuple[ScenarioParams, str, int]) -> RunResult:
    return run_one(*args)


def run_campaign(
    scenario: ScenarioParams,
    controller_name: str,
    seeds: Sequence[int],
    workers: int = 2,
    ray_address: str | None = None,
    progress: bool = True,
) -> list[RunResult]:
    """Run every seed; results in seed order."""
    jobs = [(scenario, controller_name, int(s)) for s in seeds]
    if ray_address is not None:
        return _run_on_ray(jobs, ray_address)
    return map_with_progress(_run_star, jobs, workers, f"{controller_name} x{len(jobs)}", progress)


def map_with_progress(
    fn: Callable[[J], R], jobs: Sequence[J], workers: int, desc: str, progress: bool = True
) -> list[R]:
    """``[fn(j) for j in jobs]`` in job order, in this process (``workers <= 1``) or on a pool of
    ``workers`` processes, with a progress bar (``fn`` must be picklable for a pool)."""
    from tqdm import tqdm

    results: list[R] = []
    with tqdm(total=len(jobs), desc=desc, disable=not progress, unit="run") as bar:
        if workers <= 1:
            for job in jobs:
                results.append(fn(job))
                bar.update()
        else:
            # One math thread per worker: workers x BLAS threads would oversubscribe the cores
            # (refuel_core.threads).
            with ProcessPoolExecutor(max_workers=workers, initializer=limit_math_threads) as pool:
                for result in pool.map(fn, jobs):
                    results.append(result)
                    bar.update()
    return results


def _run_on_ray(jobs: list[tuple[ScenarioParams, str, int]], address: str) -> list[RunResult]:
    try:
        import ray
    except ImportError as exc:
        raise RuntimeError("Ray is not installed: pip install -e '.[all]'") from exc
    ray.init(address=address, ignore_reinit_error=True)
    remote = ray.remote(_run_star)
    return list(ray.get([remote.remote(job) for job in jobs]))


@dataclass(frozen=True)
class CampaignSummary:
    """Aggregate of a campaign (means over runs; miss and closure over runs that crossed)."""

    controller: str
    runs: int
    successes: int
    success_rate: float
    success_ci95: tuple[float, float]
    breakaways: int
    miss_mean_m: float
    closure_mean_mps: float
    rmse_x_m: float
    rmse_y_m: float
    rmse_z_m: float
    overshoot_y_m: float
    overshoot_z_m: float
    pitch_std_deg: float
    energy_rad2s: float
    saturation_rate: float
    time_to_dock_s: float
    successes_paper_rule: int = 0
    success_rate_paper_rule: float = math.nan
    success_ci95_paper_rule: tuple[float, float] = (0.0, 1.0)
    closure_normal_mean_mps: float = math.nan
    rmse_full_x_m: float = math.nan
    rmse_full_y_m: float = math.nan
    rmse_full_z_m: float = math.nan
    scenario: str = ""
    phase: str = ""
    seeds: tuple[int, ...] = ()
    #: Breakaways by cause (:class:`refuel_mission.mode_switch.BreakawayReason` values).
    breakaway_causes: tuple[tuple[str, int], ...] = ()
    #: Runs whose probe struck the drogue (crossed faster than the capture window).
    unsafe_contacts: int = 0

    def as_json(self) -> dict[str, Any]:
        """The summary under the names of a run's summary object
        (:func:`refuel_evaluation.metrics.run_summary`), each a mean over the runs (miss and
        closures over the runs that crossed, time to dock over the docked ones; null where no
        run counts), with the success rates and their Wilson 95 % intervals by both rules."""
        return json_safe(
            {
                "scenario": self.scenario,
                "phase": self.phase,
                "runs": self.runs,
                "seeds": [self.seeds[0], self.seeds[-1]] if self.seeds else [],
                "successes": self.successes,
                "success_rate": self.success_rate,
                "success_ci95": list(self.success_ci95),
                "successes_paper_rule": self.successes_paper_rule,
                "success_rate_paper_rule": self.success_rate_paper_rule,
                "success_ci95_paper_rule": list(self.success_ci95_paper_rule),
                "breakaways": self.breakaways,
                "breakaway_causes": dict(self.breakaway_causes),
                "unsafe_contacts": self.unsafe_contacts,
                "miss_distance_m": self.miss_mean_m,
                "closure_normal_mps": self.closure_normal_mean_mps,
                "closure_tanker_x_mps": self.closure_mean_mps,
                "rmse_m": {"x": self.rmse_x_m, "y": self.rmse_y_m, "z": self.rmse_z_m},
                "rmse_full_phase_m": {
                    "x": self.rmse_full_x_m, "y": self.rmse_full_y_m, "z": self.rmse_full_z_m,
                },
                "max_overshoot_m": {"y": self.overshoot_y_m, "z": self.overshoot_z_m},
                "pitch_std_deg": self.pitch_std_deg,
                "energy_rad2_s": self.energy_rad2s,
                "saturation_rate": self.saturation_rate,
                "time_to_dock_s": self.time_to_dock_s,
            }
        )


def _nanmean(values: list[float]) -> float:
    arr = np.array([v for v in values if math.isfinite(v)])
    return float(arr.mean()) if len(arr) else math.nan


def summarise(
    results: Sequence[RunResult], scenario: ScenarioParams | None = None
) -> CampaignSummary:
    """Success rates (ours and the paper's rule) with their Wilson 95 % intervals, and mean
    metrics; ``scenario`` (the one the runs flew) names it."""
    if not results:
        raise ValueError("no runs to summarise")
    ms = [r.metrics for r in results]
    n, k = len(ms), sum(m.success for m in ms)
    k_paper = sum(m.success_paper_rule for m in ms)
    return CampaignSummary(
        controller=results[0].controller,
        runs=n,
        successes=k,
        success_rate=k / n,
        success_ci95=wilson_interval(k, n),
        breakaways=sum(m.breakaway for m in ms),
        miss_mean_m=_nanmean([m.miss_distance_m for m in ms]),
        closure_mean_mps=_nanmean([m.closure_speed_mps for m in ms]),
        rmse_x_m=_nanmean([m.rmse_x_m for m in ms]),
        rmse_y_m=_nanmean([m.rmse_y_m for m in ms]),
        rmse_z_m=_nanmean([m.rmse_z_m for m in ms]),
        overshoot_y_m=_nanmean([m.overshoot_y_m for m in ms]),
        overshoot_z_m=_nanmean([m.overshoot_z_m for m in ms]),
        pitch_std_deg=_nanmean([m.pitch_std_deg for m in ms]),
        energy_rad2s=_nanmean([m.energy_rad2s for m in ms]),
        saturation_rate=_nanmean([m.saturation_rate for m in ms]),
        time_to_dock_s=_nanmean([m.time_to_dock_s for m in ms]),
        successes_paper_rule=k_paper,
        success_rate_paper_rule=k_paper / n,
        success_ci95_paper_rule=wilson_interval(k_paper, n),
        closure_normal_mean_mps=_nanmean(
            [r.closure_normal_mps for r in results if r.metrics.crossed]
        ),
        rmse_full_x_m=_nanmean([m.rmse_full_x_m for m in ms]),
        rmse_full_y_m=_nanmean([m.rmse_full_y_m for m in ms]),
        rmse_full_z_m=_nanmean([m.rmse_full_z_m for m in ms]),
        scenario=scenario.name if scenario is not None else "",
        phase=scenario.phase.value if scenario is not None else "",
        seeds=tuple(r.seed for r in results),
        breakaway_causes=tuple(sorted(Counter(m.breakaway_reason for m in ms
                                              if m.breakaway).items())),
        unsafe_contacts=sum(r.unsafe_contact for r in results),
    )


TABLE_COLUMNS = (
    ("controller", "controller", "{}"),
    ("success", "success_rate", "{:.1%}"),
    ("95% CI", "success_ci95", "{0[0]:.0%}-{0[1]:.0%}"),
    ("paper rule", "success_rate_paper_rule", "{:.1%}"),
    ("miss [m]", "miss_mean_m", "{:.3f}"),
    ("closure [m/s]", "closure_mean_mps", "{:.2f}"),
    ("RMSE X/Y/Z [m]", None, ""),
    ("overshoot Y/Z [m]", None, ""),
    ("pitch std [deg]", "pitch_std_deg", "{:.2f}"),
    ("J_u [rad^2 s]", "energy_rad2s", "{:.4f}"),
    ("saturation", "saturation_rate", "{:.1%}"),
    ("time to dock [s]", "time_to_dock_s", "{:.1f}"),
    ("breakaways", "breakaways", "{}"),
    ("strikes", "unsafe_contacts", "{}"),
)


def markdown_table(summaries: Sequence[CampaignSummary]) -> str:
    """One Markdown table row per controller."""
    header = "| " + " | ".join(c[0] for c in TABLE_COLUMNS) + " |"
    rule = "|" + "---|" * len(TABLE_COLUMNS)
    rows = [header, rule]
    for s in summaries:
        cells = []
        for _title, attr, fmt in TABLE_COLUMNS:
            if attr is None and _title.startswith("RMSE"):
                cells.append(f"{s.rmse_x_m:.2f}/{s.rmse_y_m:.2f}/{s.rmse_z_m:.2f}")
            elif attr is None:
                cells.append(f"{s.overshoot_y_m:.2f}/{s.overshoot_z_m:.2f}")
            else:
                cells.append(fmt.format(getattr(s, attr)))
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


def write_runs_csv(results: Sequence[RunResult], path: Path) -> Path:
    """Every run's metrics as CSV."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        columns = [
            "controller", "seed", *results[0].metrics.as_dict().keys(),
            "success_paper_rule", "closure_normal_mps",
        ]
        writer = csv.DictWriter(fh, fieldnames=columns)
        writer.writeheader()
        for r in results:
            writer.writerow({
                "controller": r.controller, "seed": r.seed, **r.metrics.as_dict(),
                "success_paper_rule": r.metrics.success_paper_rule,
                "closure_normal_mps": r.closure_normal_mps,
            })
    return path


def plot_campaign(results_by_controller: Mapping[str, Sequence[RunResult]], path: Path) -> Path:
    """Terminal miss and closure speed per run, per controller, against the capture window."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for name, results in results_by_controller.items():
        crossed = [r.metrics for r in results if r.metrics.crossed]
        ax.scatter(
            [m.closure_speed_mps for m in crossed],
            [m.miss_distance_m for m in crossed],
            label=f"{name} ({len(crossed)}/{len(results)} crossed)",
            s=14,
        )
    ax.axhline(CAPTURE_RADIUS_M, color="g", ls="--", label="capture radius")
    ax.axvspan(
        CLOSURE_SPEED_MIN_MPS, CLOSURE_SPEED_MAX_MPS, color="g", alpha=0.1, label="closure window"
    )
    ax.set_xlabel("closure speed at the capture plane [m/s]")
    ax.set_ylabel("radial miss [m]")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
