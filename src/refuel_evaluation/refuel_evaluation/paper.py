"""The paper's evaluation reproduced: Tables 2 and 3 side by side, ablations, fair baselines,
the crosswind case and the SAC-versus-DDPG convergence (``refuel paper``).

What is flown (every run through the campaign runner, :mod:`refuel_evaluation.campaign`, in the
paper's world: embedded scenario :data:`WORLD_SCENARIO`, wake + Dryden sigma_w = 3.0 m/s, bow
wave off):

* **as the paper compares them** (:data:`PAPER_GROUP`): ``sac-ampc``, the whole chain (SAC
  rendezvous from the observation area, then the AMPC), and the baselines ``pid``,
  ``fuzzy_pid``, ``ndi`` over the docking phase from the 10 m handover point
  (:func:`refuel_evaluation.campaign.paper_comparison`), plus ``ampc`` over the same docking
  phase, the reference of the ablations;
* **behind the SAC rendezvous** (:data:`BEHIND_SAC_GROUP`): the other reading of the paper's
  comparison, ``sac-pid``, ``sac-fuzzy_pid``, ``sac-ndi``: the whole mission of ``sac-ampc``
  with each baseline docking from the handover (refuel_evaluation.campaign.BEHIND_SAC_NAMES;
  the baselines stand by while far and restart at the handover range,
  refuel_baseline_node.engagement);
* **fair baselines** (:data:`FAIR_GROUP`): each baseline on the AMPC's drogue estimate (its
  drogue filter and predictor; registry variants ``*_fair``);
* **ablations** (:data:`ABLATION_GROUP`): the AMPC without the incremental observer, without
  the drogue predictor, without the wave-off, without relinearisation along the horizon, and in
  the paper's form only (registry variants ``ampc_no_*``, ``ampc_paper``);
* **crosswind** (paper §5.3.2): one run per docking controller of :data:`CROSSWIND_SCENARIO`,
  the largest aileron request against the paper's 35 deg, plus each PID without anti-windup
  (the windup the paper describes);
* **SAC versus DDPG** (paper §5.2): the training curves kept under :data:`TRAINING_LOGS_DIR`
  (retraining takes hours; the report says so and how to regenerate them).

Run ``i`` of every controller uses seed ``seed_base + i``; the default base
:data:`REPORT_SEED_BASE` has never been used for a design decision. The paper's figures are
named constants below, each with the table or section it comes from. Nothing here imports a
transport: the CLI (``refuel_bringup.commands.paper``) only parses arguments and prints.
"""

from __future__ import annotations

import enum
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from refuel_core.constants import CAPTURE_RADIUS_M, RAD_TO_DEG, SURFACE_LIMIT_RAD
from refuel_core.scenario import ScenarioParams
from refuel_mission.inprocess import run_mission
from refuel_mission.registry import VARIANTS, base_name, make_controller

from refuel_baseline_node.config import DEFAULT_DROGUE_LEAD_S
from refuel_evaluation.campaign import (
    BEHIND_SAC_NAMES,
    FULL_CHAIN_NAME,
    CampaignSummary,
    RunResult,
    map_with_progress,
    paper_comparison,
    plot_campaign,
    run_one,
    summarise,
    write_runs_csv,
)
from refuel_evaluation.metrics import json_safe

# --- seeds and sizes ---------------------------------------------------------------------------

#: Default seed base of the report: 2027000, a base never used for a design or tuning decision
#: (docs/seeds.md lists the seeds that were); fixed here before any report ran on it. It
#: replaced 2026000 once the AMPC changed after that base's figures had been read.
REPORT_SEED_BASE = 2027000
#: Default runs per controller: the paper's 100 Monte Carlo runs (paper §5.4).
DEFAULT_RUNS = 100
#: Most runs per baseline behind the SAC, per fair baseline and per ablation by default: half
#: the paper's 100, which keeps a 100-run report within 30 minutes on two cores (the AMPC
#: without its drogue predictor flies to the 40 s time limit at 4-13 s per run; measured per-run
#: costs are in the report).
DEFAULT_ABLATION_RUNS = 50
#: Default worker processes: the two cores of the reference machine (DESIGN §7).
DEFAULT_WORKERS = 2
#: The world every controller flies (paper §5, Table 1).
WORLD_SCENARIO = "paper"
#: The crosswind case of paper §5.3.2 (gust at t = 12 s; refuel_core/scenarios).
CROSSWIND_SCENARIO = "paper_crosswind"
#: Where the kept SAC-versus-DDPG training runs are, relative to the repository root
#: (``ALGO_seedS/episodes.csv`` and ``comparison.json``; experiments/sac/README.md).
TRAINING_LOGS_DIR = Path("experiments") / "sac" / "results" / "training_logs" / "comparison"
#: Trailing window of the training-success curves [episodes] (as experiments/sac/README.md).
TRAINING_CURVE_WINDOW = 50

# --- the paper's figures -------------------------------------------------------------------------

#: Runs of the paper's Monte Carlo campaign (paper §5.4).
PAPER_RUNS = 100
#: Lock-on tolerance of the paper's success rule [m] (paper §1 and §5.3.1: <= 0.3 m).
PAPER_LOCK_ON_TOLERANCE_M = 0.3
#: Largest aileron request of the fuzzy PID in the crosswind case [deg] (paper §5.3.2: "an
#: aileron deflection command exceeding 35°").
PAPER_CROSSWIND_AILERON_DEG = 35.0
#: Onset of the paper's transient crosswind [s] (paper §5.3.2).
PAPER_CROSSWIND_ONSET_S = 12.0
#: Episodes after which SAC converged (paper §5.2: "after approximately 1800 episodes").
PAPER_SAC_CONVERGENCE_EPISODES = 1800
#: Episodes around which DDPG fell into a local optimum (paper §5.2: "around 1500 episodes").
PAPER_DDPG_LOCAL_OPTIMUM_EPISODES = 1500
#: The paper's reductions of SAC-AMPC against the fuzzy PID (paper §5.4, analysis 1 and 2):
#: RMSE X, Y, Z and control energy [share].
PAPER_REDUCTION_VS_FUZZY = {"rmse_x": 0.619, "rmse_y": 0.611, "rmse_z": 0.644, "energy": 0.288}


@dataclass(frozen=True)
class PaperFigures:
    """One controller's figures in the paper; None where the paper gives none.

    Table 2: RMSE per axis [m], energy J_u [x 10^3, unit not stated], stable docking time [s]
    (``docking_diverged``: the paper's "> 40 (Diverged)"). Table 3: maximum transient overshoot
    Y/Z [m], steady-state pitch variance [deg], actuator saturation rate [share], precise
    docking success rate [share].
    """

    label: str
    rmse_x_m: float
    rmse_y_m: float
    rmse_z_m: float
    energy_e3: float
    docking_time_s: float | None
    docking_diverged: bool = False
    overshoot_m: float | None = None
    pitch_variance_deg: float | None = None
    saturation_rate: float | None = None
    success_rate: float | None = None


#: The paper's Tables 2 and 3 by our controller name.
PAPER_FIGURES: dict[str, PaperFigures] = {
    # Table 2, row "Conventional PID" (not in Table 3).
    "pid": PaperFigures("Conventional PID", 1.45, 1.76, 1.95, 16.2, 40.0, docking_diverged=True),
    # Table 2 row "Fuzzy PID (Baseline)"; Table 3 column "Fuzzy PID".
    "fuzzy_pid": PaperFigures("Fuzzy PID (Baseline)", 0.92, 1.08, 1.35, 12.5, 38.5,
                              overshoot_m=1.45, pitch_variance_deg=2.1, saturation_rate=0.12,
                              success_rate=0.76),
    # Table 2 row "NDI Control"; Table 3 column "NDI Control".
    "ndi": PaperFigures("NDI Control", 0.75, 0.88, 1.05, 14.8, 32.4, overshoot_m=1.25,
                        pitch_variance_deg=1.6, saturation_rate=0.09, success_rate=0.82),
    # Table 2 row "SAC-AMPC (Proposed)"; Table 3 column "SAC-AMPC (Proposed)".
    FULL_CHAIN_NAME: PaperFigures("SAC-AMPC (Proposed)", 0.35, 0.42, 0.48, 8.9, 21.6,
                                  overshoot_m=0.55, pitch_variance_deg=0.6, saturation_rate=0.0,
                                  success_rate=0.98),
}


# --- what the report flies -----------------------------------------------------------------------


class ReportGroup(enum.Enum):
    """The sections of the report a controller's campaign belongs to."""

    PAPER = "paper"
    BEHIND_SAC = "behind_sac"
    FAIR = "fair"
    ABLATION = "ablation"


@dataclass(frozen=True)
class ReportEntry:
    """One campaign of the report: registry name (or ``sac-ampc``), section, what it is."""

    name: str
    group: ReportGroup
    description: str


#: The controllers as the paper compares them (Tables 2 and 3), plus the AMPC alone.
PAPER_GROUP = (
    ReportEntry(FULL_CHAIN_NAME, ReportGroup.PAPER,
                "SAC rendezvous from the observation area, then the AMPC (whole mission)"),
    ReportEntry("pid", ReportGroup.PAPER, "cascaded PID, docking phase from 10 m"),
    ReportEntry("fuzzy_pid", ReportGroup.PAPER, "fuzzy gain-scheduled PID, docking phase"),
    ReportEntry("ndi", ReportGroup.PAPER, "nonlinear dynamic inversion, docking phase"),
    ReportEntry("ampc", ReportGroup.PAPER, "the shipped AMPC alone, docking phase from 10 m"),
)
#: The paper's baselines behind the SAC rendezvous (whole missions, as ``sac-ampc``): the other
#: comparison (report section "Behind the SAC rendezvous").
BEHIND_SAC_GROUP = tuple(
    ReportEntry(name, ReportGroup.BEHIND_SAC,
                f"SAC rendezvous from the observation area, then {label} (whole mission)")
    for name, label in zip(BEHIND_SAC_NAMES, ("the cascaded PID", "the fuzzy PID", "the NDI"),
                           strict=True)
)
#: The baselines on the AMPC's drogue estimate.
FAIR_GROUP = tuple(
    ReportEntry(f"{b}_fair", ReportGroup.FAIR, VARIANTS[f"{b}_fair"].description)
    for b in ("pid", "fuzzy_pid", "ndi")
)
#: The AMPC ablations (docking phase from 10 m, as ``ampc``).
ABLATION_GROUP = tuple(
    ReportEntry(name, ReportGroup.ABLATION, VARIANTS[name].description)
    for name in ("ampc_no_observer", "ampc_no_predictor", "ampc_no_wave_off", "ampc_no_ltv",
                 "ampc_paper")
)
#: Every campaign of the report, in report order.
REPORT_ENTRIES = (*PAPER_GROUP, *BEHIND_SAC_GROUP, *FAIR_GROUP, *ABLATION_GROUP)
#: The ablations' reference.
ABLATION_REFERENCE = "ampc"
#: Docking controllers of the crosswind case: the paper's three and the AMPC, then each PID
#: with its anti-windup off (registry variants), the windup the paper describes.
CROSSWIND_CONTROLLERS = ("fuzzy_pid", "ndi", "pid", "ampc", "fuzzy_pid_no_anti_windup",
                         "pid_no_anti_windup")

#: Tuning budget each controller has had (config/baseline_node.yaml, config/ampc_node.yaml,
#: experiments/*/README.md); the report states it beside the fair baselines.
TUNING_BUDGETS = {
    "pid": "gains: (1+4)-ES, 32 evaluations after the start point, tuning seeds 1000-1005 "
           "(experiments/baselines/tuning.py)",
    "fuzzy_pid": "gains and schedule spans: the same (1+4)-ES, 32 evaluations, seeds 1000-1005",
    "ndi": "gains and bandwidths: the same (1+4)-ES, 32 evaluations, seeds 1000-1005",
    "ampc": "weights, closure, predictor, wave-off: many hand-run studies over two weeks "
            "(experiments/ampc/README.md), on seeds 0-99 as well as tuning seeds 1000+",
    "fair": "each fair baseline's gains were retuned on the AMPC's drogue estimate (0.5 s "
            "look-ahead) with the same procedure and budget, started from the shipped gains: "
            "(1+4)-ES, 32 evaluations, seeds 1000-1005 (refuel_baseline_node/config/"
            "baseline_node_fair.yaml; mean cost J pid 4.58 -> 3.28, fuzzy_pid 4.16 -> 3.13, ndi "
            "5.62 -> 4.01, against 3.31, 2.84 and 4.48 for the raw baselines on the same "
            "seeds). The look-ahead itself was chosen, not tuned: at the shipped gains a "
            "7-point grid (0-2 s) on the same seeds found every lead above 0 worse than 0 "
            "(experiments/baselines/fair_lead.py, results/fair_lead.md); 0.5 s keeps the "
            "predictor in play",
}


# --- configuration and results -------------------------------------------------------------------


@dataclass(frozen=True)
class PaperReportConfig:
    """What one report flies.

    ``runs`` per controller of Tables 2 and 3 (>= 1), seeds ``seed_base + i``;
    ``ablation_runs`` per baseline behind the SAC, fair baseline and ablation (None: ``runs``, at
    most
    :data:`DEFAULT_ABLATION_RUNS`), the first seeds of the same list; ``workers`` processes;
    ``time_limit_s`` (None: each scenario's own) caps every run, for quick checks only;
    ``entries``: the campaigns (default all, :data:`REPORT_ENTRIES`); ``crosswind``: fly the
    crosswind case; ``training_logs``: the SAC-versus-DDPG runs (None: not shown).
    """

    runs: int = DEFAULT_RUNS
    ablation_runs: int | None = None
    seed_base: int = REPORT_SEED_BASE
    workers: int = DEFAULT_WORKERS
    time_limit_s: float | None = None
    entries: tuple[ReportEntry, ...] = REPORT_ENTRIES
    crosswind: bool = True
    training_logs: Path | None = TRAINING_LOGS_DIR

    def __post_init__(self) -> None:
        if self.runs < 1:
            raise ValueError(f"runs must be >= 1, got {self.runs}")
        if self.ablation_runs is not None and self.ablation_runs < 1:
            raise ValueError(f"ablation_runs must be >= 1, got {self.ablation_runs}")
        if self.seed_base < 0:
            raise ValueError(f"seed_base must be >= 0, got {self.seed_base}")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.time_limit_s is not None and not self.time_limit_s > 0.0:
            raise ValueError(f"time_limit_s must be positive, got {self.time_limit_s}")
        if not self.entries:
            raise ValueError("entries must name at least one campaign")

    @property
    def seeds(self) -> list[int]:
        """The seeds of Tables 2 and 3."""
        return list(range(self.seed_base, self.seed_base + self.runs))

    @property
    def side_runs(self) -> int:
        """Runs per baseline behind the SAC, per fair baseline and per ablation."""
        if self.ablation_runs is not None:
            return self.ablation_runs
        return min(self.runs, DEFAULT_ABLATION_RUNS)

    def seeds_of(self, entry: ReportEntry) -> list[int]:
        """The seeds ``entry`` flies: :attr:`seeds`, or their first :attr:`side_runs` for the
        baselines behind the SAC, the fair baselines and the ablations."""
        n = self.runs if entry.group is ReportGroup.PAPER else self.side_runs
        return list(range(self.seed_base, self.seed_base + n))


@dataclass(frozen=True)
class CrosswindResult:
    """One controller's crosswind run: largest requested aileron [deg] over its own commands,
    when it happened [s since the run's start], the outcome, and the aileron series for the
    plot (times [s], requests [deg])."""

    controller: str
    max_aileron_deg: float
    max_aileron_t_s: float
    success: bool
    breakaway_reason: str
    t_s: tuple[float, ...]
    aileron_deg: tuple[float, ...]


@dataclass
class PaperReport:
    """Everything a report shows; ``wall_s`` the whole flight time [s] and ``cpu_run_s`` the
    mean wall time of one run in its worker [s] per controller."""

    config: PaperReportConfig
    scenarios: dict[str, ScenarioParams]
    results: dict[str, list[RunResult]]
    summaries: dict[str, CampaignSummary]
    run_s: dict[str, float]
    wall_s: float
    crosswind: list[CrosswindResult] = field(default_factory=list)
    crosswind_scenario: ScenarioParams | None = None
    training: dict[str, Any] | None = None


# --- flying --------------------------------------------------------------------------------------


def _timed_run(job: tuple[ScenarioParams, str, int]) -> tuple[RunResult, float]:
    start = time.perf_counter()
    result = run_one(*job)
    return result, time.perf_counter() - start


def fly_crosswind(scenario: ScenarioParams, controller_name: str) -> CrosswindResult:
    """One run of the (seeded) crosswind ``scenario`` with ``controller_name``."""
    from refuel_evaluation.metrics import compute_metrics

    trace = run_mission(scenario, make_controller(controller_name, scenario)).trace
    metrics = compute_metrics(trace)
    n = trace.n_controller_commands()
    aileron = trace.surfaces_cmd_rad[:n, 1] * RAD_TO_DEG
    t = trace.command_t_s[:n] - (trace.t_s[0] if len(trace.t_s) else 0.0)
    k = int(np.argmax(np.abs(aileron))) if aileron.size else 0
    return CrosswindResult(
        controller=controller_name,
        max_aileron_deg=float(abs(aileron[k])) if aileron.size else 0.0,
        max_aileron_t_s=float(t[k]) if aileron.size else math.nan,
        success=metrics.success,
        breakaway_reason=metrics.breakaway_reason,
        t_s=tuple(float(v) for v in t),
        aileron_deg=tuple(float(v) for v in aileron),
    )


def _crosswind_star(job: tuple[ScenarioParams, str]) -> CrosswindResult:
    return fly_crosswind(*job)


def _capped(scenario: ScenarioParams, time_limit_s: float | None) -> ScenarioParams:
    if time_limit_s is None:
        return scenario
    return replace(scenario, time_limit_s=min(scenario.time_limit_s, time_limit_s))


def run_paper_report(
    config: PaperReportConfig,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> PaperReport:
    """Fly every campaign of ``config`` (one process pool, one progress bar on stderr), the
    crosswind case and read the training runs; ``log`` gets one line per stage."""
    from refuel_core.scenarios import load_scenario

    say = log if log is not None else (lambda _line: None)
    world = load_scenario(WORLD_SCENARIO)
    scenarios = {
        e.name: _capped(paper_comparison(world, e.name), config.time_limit_s)
        for e in config.entries
    }
    jobs = [(scenarios[e.name], e.name, seed) for e in config.entries
            for seed in config.seeds_of(e)]
    say(f"refuel paper: {len(config.entries)} controllers, {config.runs} runs each for Tables 2 "
        f"and 3 and {config.side_runs} per baseline behind the SAC, fair baseline and ablation: "
        f"{len(jobs)} runs on "
        f"{config.workers} worker(s), seeds from {config.seed_base}")
    start = time.perf_counter()
    flown = map_with_progress(_timed_run, jobs, config.workers, "refuel paper", progress)
    results: dict[str, list[RunResult]] = {e.name: [] for e in config.entries}
    times: dict[str, list[float]] = {e.name: [] for e in config.entries}
    for (_sc, name, _seed), (result, seconds) in zip(jobs, flown, strict=True):
        results[name].append(result)
        times[name].append(seconds)
    crosswind: list[CrosswindResult] = []
    crosswind_scenario = None
    if config.crosswind:
        crosswind_scenario = _capped(load_scenario(CROSSWIND_SCENARIO), config.time_limit_s
                                     ).with_seed(config.seed_base)
        say(f"refuel paper: crosswind case ({CROSSWIND_SCENARIO}, seed {config.seed_base}), "
            f"{len(CROSSWIND_CONTROLLERS)} runs")
        crosswind = map_with_progress(
            _crosswind_star, [(crosswind_scenario, n) for n in CROSSWIND_CONTROLLERS],
            config.workers, "crosswind", progress)
    wall = time.perf_counter() - start
    training = read_training_logs(config.training_logs) if config.training_logs else None
    return PaperReport(
        config=config,
        scenarios=scenarios,
        results=results,
        summaries={n: summarise(rs, scenarios[n]) for n, rs in results.items()},
        run_s={n: float(np.mean(ts)) for n, ts in times.items()},
        wall_s=wall,
        crosswind=crosswind,
        crosswind_scenario=crosswind_scenario,
        training=training,
    )


def read_training_logs(root: Path) -> dict[str, Any] | None:
    """The kept SAC-versus-DDPG runs under ``root``: ``comparison.json``'s object (per run) and
    each ``ALGO_seedS/episodes.csv`` path under ``"curves"``; None when ``root`` holds none."""
    if not root.is_dir():
        return None
    curves = {d.name: d / "episodes.csv" for d in sorted(root.iterdir())
              if d.is_dir() and (d / "episodes.csv").is_file()}
    if not curves:
        return None
    summary_path = root / "comparison.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    return {"root": str(root), "summary": summary, "curves": curves}


# --- figures of a campaign -----------------------------------------------------------------------


@dataclass(frozen=True)
class ExtraFigures:
    """Figures of a campaign beyond :class:`CampaignSummary`: the largest per-run overshoot
    max(Y, Z) (mean and worst over the runs) [m], the share of runs with any saturated cycle,
    the median terminal miss [m] and the crossings."""

    overshoot_mean_m: float
    overshoot_worst_m: float
    runs_saturated: float
    miss_median_m: float
    crossed: int


def extra_figures(results: Sequence[RunResult]) -> ExtraFigures:
    """:class:`ExtraFigures` of one campaign's runs."""
    over = [max(r.metrics.overshoot_y_m, r.metrics.overshoot_z_m) for r in results]
    over = [v for v in over if math.isfinite(v)]
    misses = [r.metrics.miss_distance_m for r in results if r.metrics.crossed]
    return ExtraFigures(
        overshoot_mean_m=float(np.mean(over)) if over else math.nan,
        overshoot_worst_m=float(np.max(over)) if over else math.nan,
        runs_saturated=float(np.mean([r.metrics.saturation_rate > 0.0 for r in results])),
        miss_median_m=float(np.median(misses)) if misses else math.nan,
        crossed=len(misses),
    )


# --- text ----------------------------------------------------------------------------------------


def _f(value: float | None, fmt: str = "{:.2f}") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return fmt.format(value)


def _pct(value: float | None) -> str:
    return _f(None if value is None else 100.0 * value, "{:.1f} %")


def _ci(ci: tuple[float, float]) -> str:
    return f"{100 * ci[0]:.0f}-{100 * ci[1]:.0f} %"


def _versus(ours: float, paper: float) -> str:
    """'ours x.xx lower/higher than the paper's by n %'."""
    if not (math.isfinite(ours) and paper > 0.0):
        return "not comparable"
    ratio = ours / paper
    word = "lower" if ratio < 1.0 else "higher"
    return f"{abs(1.0 - ratio) * 100:.0f} % {word}"


#: Why our Table 2 rows differ from the paper's, by controller (the numbers are added per row).
TABLE2_REASONS = {
    "pid": "Our PID is a cascade with clamping anti-windup, tuned on tuning seeds; the paper "
           "publishes neither its structure nor its gains. Our runs end at the first crossing "
           "of the capture plane or in a breakaway, so none can 'diverge past 40 s': the "
           "paper's failures show up here as breakaways and misses.",
    "fuzzy_pid": "The paper's fuzzy rules (its reference [1]) are not published; ours schedule "
                 "the PID gains with scikit-fuzzy and were tuned with the PID's budget.",
    "ndi": "Our NDI inverts the receiver's own NumPy 6-DOF model (the plant's parameter "
           "source), so it lacks the aerodynamic model mismatch the paper blames for its "
           "NDI's oscillations; what it does not model is the wake and the turbulence.",
    FULL_CHAIN_NAME: "Our AMPC has ingredients the paper does not describe (drogue predictor, "
                     "wave-off, relinearisation along the horizon, bank feedforward; see the "
                     "ablations). Our metrics are taken over the docking phase of the whole "
                     "mission, from the 10 m handover. Our X RMSE is against the planned "
                     "closure profile, so where our AMPC holds at its alignment gate or waves "
                     "off (the paper's does neither) the wait counts as X error.",
    "ampc": "Not in the paper: the AMPC alone over the docking phase, the ablations' "
            "reference.",
}
#: Which comparison Tables 2 and 3 make, and what the rows behind the SAC rendezvous are.
BEHIND_SAC_TEXT = (
    "Tables 2 and 3 compare the controllers **the way we read the paper**: its §5.3 is the "
    "'Verification and Comparison of High-Precision Trajectory Tracking in the Docking Phase', "
    "with the fuzzy PID and the NDI 'selected as baseline comparison algorithms for "
    "verification in identical scenarios', and its figures follow the last 10 m; it does not "
    "say whether its baselines flew behind the SAC rendezvous. So Tables 2 and 3 fly each "
    "baseline over the docking phase from the 10 m handover point and `sac-ampc` as the whole "
    "mission, in one world. The rows here are the other reading: each baseline docking behind "
    "the same SAC rendezvous from the observation area, the whole mission as `sac-ampc` flies "
    "it (same world and seeds; `refuel montecarlo --controllers sac-ampc,sac-pid,sac-fuzzy_pid,"
    "sac-ndi`). Every controller computes from the start of the mission, so a baseline stands "
    "by while it is beyond 12 m (sending the plant's own command, integrators as reset) and "
    "restarts from the state at its entry into 10 m, exactly as a docking-phase run starts "
    "(refuel_baseline_node/engagement.py; the AMPC restarts the same way). The SAC hands over "
    "at its docking gate, not at rest behind the drogue: on tuning seeds 1000-1019 at 0.1-3.4 "
    "m/s of closure, lateral and vertical rates up to 3.1 and 3.6 m/s and offsets up to 3.1 m "
    "sideways and 6.5 m below, where a docking-phase run starts within about 1.1 m of the "
    "drogue's axis at the drogue's own velocity, the starts the baselines were tuned from."
)
#: What every Table 2 comparison shares (stated once under the table).
TABLE2_COMMON = (
    "RMSE: Y and Z against the drogue, X against the planned closure profile (0.8 m/s reached "
    "at 0.5 m/s^2), over [handover + 2 s, first crossing] (`rmse_m`) and over the whole "
    "docking phase [handover, first crossing] (`rmse_full_phase_m`); the paper states neither "
    "window nor X reference. J_u: our integral of the squared requested surfaces [rad^2 s]; "
    "the paper's unit is not stated ('x 10^3'), so only ratios compare (row 'SAC-AMPC / "
    "fuzzy PID'). Stable docking time: ours is the mean over the docked runs of the time from "
    "the handover to the crossing; the paper does not define its start."
)


def table2_markdown(report: PaperReport) -> str:
    """Table 2 in the paper's layout, ours beside the paper's, one note per row."""
    lines = [
        "| Control algorithm | X RMSE (m) | Y RMSE (m) | Z RMSE (m) | full-phase RMSE X/Y/Z (m) "
        "| Energy J_u | Stable docking time (s) | where we differ and why |",
        "|---|---|---|---|---|---|---|---|",
    ]
    order = [n for n in ("pid", "fuzzy_pid", "ndi", FULL_CHAIN_NAME, "ampc")
             if n in report.summaries]
    for name in order:
        s = report.summaries[name]
        paper = PAPER_FIGURES.get(name)
        label = paper.label if paper is not None else f"AMPC alone (`{name}`)"
        if paper is None:
            cells = [_f(s.rmse_x_m), _f(s.rmse_y_m), _f(s.rmse_z_m)]
            energy = f"{_f(s.energy_rad2s, '{:.3f}')} rad^2 s"
            dock = _f(s.time_to_dock_s, "{:.1f}")
            note = TABLE2_REASONS.get(name, "")
        else:
            cells = [
                f"{_f(s.rmse_x_m)} / {paper.rmse_x_m:.2f}",
                f"{_f(s.rmse_y_m)} / {paper.rmse_y_m:.2f}",
                f"{_f(s.rmse_z_m)} / {paper.rmse_z_m:.2f}",
            ]
            energy = f"{_f(s.energy_rad2s, '{:.3f}')} rad^2 s / {paper.energy_e3} x10^3"
            paper_dock = (f"> {paper.docking_time_s:.0f} (diverged)" if paper.docking_diverged
                          else f"{paper.docking_time_s}")
            dock = f"{_f(s.time_to_dock_s, '{:.1f}')} / {paper_dock}"
            note = (f"RMSE X {_versus(s.rmse_x_m, paper.rmse_x_m)}, Y "
                    f"{_versus(s.rmse_y_m, paper.rmse_y_m)}, Z "
                    f"{_versus(s.rmse_z_m, paper.rmse_z_m)} than the paper's. "
                    + TABLE2_REASONS.get(name, ""))
        full = f"{_f(s.rmse_full_x_m)}/{_f(s.rmse_full_y_m)}/{_f(s.rmse_full_z_m)}"
        lines.append(f"| {label} | " + " | ".join([*cells, full, energy, dock, note]) + " |")
    if "fuzzy_pid" in report.summaries and FULL_CHAIN_NAME in report.summaries:
        f, a = report.summaries["fuzzy_pid"], report.summaries[FULL_CHAIN_NAME]
        red = PAPER_REDUCTION_VS_FUZZY

        def reduction(ours_a: float, ours_f: float, key: str) -> str:
            ours = 1.0 - ours_a / ours_f if ours_f > 0.0 and math.isfinite(ours_a) else math.nan
            return f"{_pct(ours)} / {100 * red[key]:.1f} %"

        lines.append(
            "| SAC-AMPC reduction against the fuzzy PID | "
            + " | ".join([
                reduction(a.rmse_x_m, f.rmse_x_m, "rmse_x"),
                reduction(a.rmse_y_m, f.rmse_y_m, "rmse_y"),
                reduction(a.rmse_z_m, f.rmse_z_m, "rmse_z"),
                "-",
                reduction(a.energy_rad2s, f.energy_rad2s, "energy"),
                "-",
                "The paper's §5.4 analysis (61.9/61.1/64.4 % RMSE, 28.8 % energy); unit-free, so "
                "this row compares directly.",
            ]) + " |"
        )
    return "\n".join(lines)


#: Why our Table 3 rows differ from the paper's, by metric.
TABLE3_REASONS = {
    "overshoot": "Ours: per run the largest excursion past the drogue after the first zero "
                 "crossing, max(Y, Z); mean over the runs (worst run in brackets). The paper "
                 "does not say over which runs its single figure is taken.",
    "pitch": "Ours is the standard deviation of pitch over the RMSE window [deg]; the paper's "
             "'variance' is given in degrees, so we read it as a standard deviation.",
    "saturation": "Ours: mean share of control cycles whose request exceeds +-25 deg or 60 "
                  "deg/s before the actuator clips it (share of runs with any such cycle in "
                  "brackets); the paper does not define its rate.",
    "success": "Our rule: capture within 0.3 m at a plane-normal closure of 0.5-1.5 m/s and no "
               "breakaway; Wilson 95 % interval.",
    "success_paper": "The paper's rule: lock-on within 0.3 m at the first crossing, any "
                     "closure; Wilson 95 % interval.",
    "miss": "Not in the paper. Mean radial miss at the first crossing over the runs that "
            "crossed (median in brackets); the paper's per-axis RMSEs (0.35/0.42/0.48 m) "
            "combine to more than its 0.3 m tolerance, so tracking RMSE and terminal miss are "
            "kept apart here.",
    "closure": "Not in the paper: mean plane-normal closure speed at the crossing.",
    "breakaways": "Not in the paper: runs ended by the mode switch's breakaway.",
}


def table3_markdown(report: PaperReport) -> str:
    """Table 3 in the paper's layout (metrics as rows), ours / paper, one note per row."""
    cols = [n for n in ("fuzzy_pid", "ndi", FULL_CHAIN_NAME) if n in report.summaries]
    extra = {n: extra_figures(report.results[n]) for n in cols}
    header = "| Performance metric | " + " | ".join(PAPER_FIGURES[n].label for n in cols)
    lines = [header + " | where we differ and why |", "|---|" + "---|" * len(cols) + "---|"]

    def row(title: str, key: str, cell: Callable[[str], str]) -> None:
        lines.append(f"| {title} | " + " | ".join(cell(n) for n in cols)
                     + f" | {TABLE3_REASONS[key]} |")

    def paper_of(n: str, attr: str, fmt: Callable[[float], str]) -> str:
        value = getattr(PAPER_FIGURES[n], attr)
        return "-" if value is None else fmt(value)

    row("Max transient overshoot (Y/Z) (m)", "overshoot", lambda n: (
        f"{_f(extra[n].overshoot_mean_m)} ({_f(extra[n].overshoot_worst_m)}) / "
        + paper_of(n, "overshoot_m", lambda v: f"{v:.2f}")))
    row("Steady-state pitch variance (deg)", "pitch", lambda n: (
        f"{_f(report.summaries[n].pitch_std_deg)} / "
        + paper_of(n, "pitch_variance_deg", lambda v: f"{v:.1f}")))
    row("Actuator saturation rate", "saturation", lambda n: (
        f"{_pct(report.summaries[n].saturation_rate)} ({_pct(extra[n].runs_saturated)} of runs)"
        " / " + paper_of(n, "saturation_rate", lambda v: f"{100 * v:.0f} %")))
    row("Precise docking success rate (our rule)", "success", lambda n: (
        f"{_pct(report.summaries[n].success_rate)} ({_ci(report.summaries[n].success_ci95)}) / "
        + paper_of(n, "success_rate", lambda v: f"{100 * v:.1f} %")))
    row("Precise docking success rate (paper's rule)", "success_paper", lambda n: (
        f"{_pct(report.summaries[n].success_rate_paper_rule)} "
        f"({_ci(report.summaries[n].success_ci95_paper_rule)}) / "
        + paper_of(n, "success_rate", lambda v: f"{100 * v:.1f} %")))
    row("Terminal miss (m)", "miss", lambda n: (
        f"{_f(report.summaries[n].miss_mean_m, '{:.3f}')} "
        f"({_f(extra[n].miss_median_m, '{:.3f}')}) / -"))
    row("Closure at the capture plane (m/s)", "closure", lambda n: (
        f"{_f(report.summaries[n].closure_normal_mean_mps)} / -"))
    row("Breakaways", "breakaways", lambda n: (
        f"{report.summaries[n].breakaways} of {report.summaries[n].runs} / -"))
    lines.append("")
    for n in cols:
        paper_rate = PAPER_FIGURES[n].success_rate
        s = report.summaries[n]
        if paper_rate is None:
            continue
        low, high = s.success_ci95_paper_rule
        inside = low <= paper_rate <= high
        lines.append(
            f"* {PAPER_FIGURES[n].label}: the paper's {100 * paper_rate:.1f} % is "
            f"{'inside' if inside else 'outside'} our 95 % interval by its own rule "
            f"({_ci((low, high))}, {s.runs} runs)."
        )
    return "\n".join(lines)


def fair_lead_s(name: str) -> float:
    """The look-ahead [s] the fair variant ``name`` flies."""
    from refuel_core.scenarios import load_scenario

    controller = make_controller(name, load_scenario(WORLD_SCENARIO))
    lead = getattr(getattr(controller, "estimator", None), "lead_s", None)
    return float(lead) if lead is not None else DEFAULT_DROGUE_LEAD_S


def projected_s(report: PaperReport, runs: int, side_runs: int, workers: int) -> float:
    """Wall time [s] a report of ``runs`` (Tables 2 and 3) and ``side_runs`` (baselines behind
    the SAC, fair baselines, ablations) per controller would take on ``workers`` processes at
    this report's mean per-run costs (crosswind left out: six runs)."""
    groups = {e.name: e.group for e in report.config.entries}
    total = sum(t * (runs if groups[n] is ReportGroup.PAPER else side_runs)
                for n, t in report.run_s.items())
    return total / workers


def _group_table(report: PaperReport, names: Sequence[str], reference: str | None) -> str:
    lines = [
        "| controller | what | success (95 % CI) | paper rule (95 % CI) | miss (m) | "
        "RMSE Y/Z (m) | full-phase RMSE Y/Z (m) | breakaways | saturation |"
        + (" success vs reference | Y/Z RMSE vs reference |" if reference else ""),
        "|---|---|---|---|---|---|---|---|---|" + ("---|---|" if reference else ""),
    ]
    ref = report.summaries.get(reference) if reference else None
    entries = {e.name: e for e in report.config.entries}
    for name in names:
        s = report.summaries[name]
        cells = [
            f"`{name}`", entries[name].description,
            f"{_pct(s.success_rate)} ({_ci(s.success_ci95)})",
            f"{_pct(s.success_rate_paper_rule)} ({_ci(s.success_ci95_paper_rule)})",
            _f(s.miss_mean_m, "{:.3f}"), f"{_f(s.rmse_y_m)}/{_f(s.rmse_z_m)}",
            f"{_f(s.rmse_full_y_m)}/{_f(s.rmse_full_z_m)}", f"{s.breakaways}",
            _pct(s.saturation_rate),
        ]
        if ref is not None:
            d_succ = 100.0 * (s.success_rate - ref.success_rate)
            cells.append(f"{d_succ:+.0f} points")
            cells.append(f"{_f(s.rmse_y_m - ref.rmse_y_m, '{:+.2f}')}/"
                         f"{_f(s.rmse_z_m - ref.rmse_z_m, '{:+.2f}')} m")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def crosswind_markdown(report: PaperReport) -> str:
    """The crosswind case: each controller's largest aileron request against the paper's."""
    lines = [
        "| controller | largest aileron request (deg) | at (s after start) | beyond +-25 deg "
        "| outcome | paper |",
        "|---|---|---|---|---|---|",
    ]
    limit_deg = SURFACE_LIMIT_RAD * RAD_TO_DEG
    for r in report.crosswind:
        paper = (f"> {PAPER_CROSSWIND_AILERON_DEG:.0f} deg (windup)"
                 if base_name(r.controller) == "fuzzy_pid" and "no_anti_windup" not in r.controller
                 else ("within +-25 deg (QP constraint)" if r.controller == "ampc" else "-"))
        outcome = "docked" if r.success else (r.breakaway_reason or "no capture")
        lines.append(
            f"| `{r.controller}` | {r.max_aileron_deg:.1f} | {_f(r.max_aileron_t_s, '{:.1f}')} | "
            f"{'yes' if r.max_aileron_deg > limit_deg + 1e-6 else 'no'} | {outcome} | {paper} |"
        )
    return "\n".join(lines)


def training_markdown(training: dict[str, Any] | None, root: Path | None) -> str:
    """The SAC-versus-DDPG section from the kept runs."""
    regenerate = (
        "Regenerate (3 seeds x 800 episodes per algorithm, about 20-35 min per run on this "
        "machine): `experiments/sac/compare_sac_ddpg.sh OUT_DIR 800 0 1 2` (it runs `python -m "
        "refuel_sac_training.train sac|ddpg ...` per seed, then `python -m experiments.sac."
        "compare OUT_DIR`), then `refuel paper --training-logs OUT_DIR`."
    )
    if training is None:
        return (f"No training runs found at `{root}`: this section is empty. " + regenerate)
    lines = [
        "This report does not retrain (a run takes 20-35 min): it shows the **kept curves** of "
        f"`{training['root']}` (experiments/sac/README.md, 'SAC vs DDPG'). " + regenerate,
        "",
        "| run | episodes | episodes to convergence | training success, last 100 episodes "
        "| best validation (episode) |",
        "|---|---|---|---|---|",
    ]
    for name, s in sorted(training["summary"].items()):
        conv = s.get("episodes_to_convergence")
        lines.append(
            f"| {name} | {s.get('episodes')} | {conv if conv is not None else '- (not in budget)'}"
            f" | {_f(s.get('final_success_rate'))} | {_f(s.get('best_validation_success'))} "
            f"({s.get('best_validation_episode')}) |"
        )
    lines += [
        "",
        f"Paper (§5.2): SAC converged after about {PAPER_SAC_CONVERGENCE_EPISODES} episodes from "
        f"scratch; DDPG fell into a local optimum around episode "
        f"{PAPER_DDPG_LOCAL_OPTIMUM_EPISODES}. Ours start from demonstrations (behaviour cloning "
        "and DAgger), so the counts do not compare; the outcome in kind does: SAC recovers "
        "after the post-clone collapse and DDPG does not, in every seed kept.",
    ]
    return "\n".join(lines)


def report_markdown(report: PaperReport, figures: dict[str, str]) -> str:
    """The whole Markdown report (``figures``: PNG file names by key)."""
    c = report.config
    total_runs = sum(len(rs) for rs in report.results.values())
    per_run = report.wall_s / max(total_runs + len(report.crosswind), 1)
    capped = (f" **Every run capped at {c.time_limit_s} s (a quick check, not the paper's "
              "evaluation).**" if c.time_limit_s is not None else "")
    world = report.scenarios
    parts = [
        "# refuel: the paper's evaluation reproduced",
        "",
        f"{c.runs} runs per controller of Tables 2 and 3 (seeds {c.seeds[0]}..{c.seeds[-1]}), "
        f"{c.side_runs} per baseline behind the SAC, per fair baseline and per ablation (the "
        f"first of those seeds); seed "
        f"base {c.seed_base} (the default {REPORT_SEED_BASE} was never used for a design or "
        f"tuning decision); the paper ran {PAPER_RUNS}. World: embedded scenario "
        f"`{WORLD_SCENARIO}` "
        "(paper §5, Table 1: tanker at 6000 m and 120 m/s, Burnham-Hallock wake Gamma0 = 450 "
        "m^2/s, rc = 1.5 m, Dryden sigma_w = 3.0 m/s, bow wave off; docs/scenarios.md). "
        "`sac-ampc` (and every `sac-*` row) flies the whole mission (scenario `"
        f"{world[FULL_CHAIN_NAME].name if FULL_CHAIN_NAME in world else 'full'}`), every other "
        "controller the docking phase from the 10 m handover point; every figure is taken over "
        f"the docking phase.{capped}",
        "",
        f"Flown in {report.wall_s / 60:.1f} min on {c.workers} worker(s) ({total_runs} "
        f"campaign runs and {len(report.crosswind)} crosswind runs, {per_run:.2f} s of wall time "
        "per run overall). Mean wall time of one run in its worker [s]: "
        + ", ".join(f"`{n}` {t:.2f}" for n, t in report.run_s.items()) + f". At these costs "
        f"a report of {DEFAULT_RUNS} runs ({DEFAULT_ABLATION_RUNS} per baseline behind the SAC, "
        f"fair baseline and ablation) would take about "
        f"{projected_s(report, DEFAULT_RUNS, DEFAULT_ABLATION_RUNS, c.workers) / 60:.0f} min "
        f"on {c.workers} worker(s).",
        "",
        "Columns give **ours / the paper's**. Small campaigns have wide intervals: read the "
        "Wilson 95 % intervals before the rates.",
        "",
        "## Table 2: tracking RMSE, control energy and docking time",
        "",
        table2_markdown(report),
        "",
        TABLE2_COMMON,
        "",
        "## Table 3: dynamic performance and Monte Carlo statistics",
        "",
        table3_markdown(report),
        "",
    ]
    if "success" in figures:
        parts += [f"![success by both rules against the paper's]({figures['success']})", ""]
    if "miss" in figures:
        parts += [f"![terminal miss against closure speed, every run]({figures['miss']})", ""]
    behind = [e.name for e in c.entries if e.group is ReportGroup.BEHIND_SAC]
    if behind:
        ref = FULL_CHAIN_NAME if FULL_CHAIN_NAME in report.summaries else None
        parts += [
            "## Behind the SAC rendezvous: the other comparison",
            "",
            BEHIND_SAC_TEXT + f" Differences are against `{FULL_CHAIN_NAME}` ({c.runs} runs; "
            f"these rows fly the first {c.side_runs} of its seeds).",
            "",
            _group_table(report, ([ref] if ref else []) + behind, ref),
            "",
            "Breakaways by cause: " + "; ".join(
                f"`{n}` " + (", ".join(f"{cause} {k}" for cause, k in
                                       report.summaries[n].breakaway_causes) or "none")
                for n in behind) + ".",
            "",
        ]
    fair = [e.name for e in c.entries if e.group is ReportGroup.FAIR]
    if fair:
        paper_baselines = [n for n in ("pid", "fuzzy_pid", "ndi") if n in report.summaries]
        parts += [
            "## Fair baselines: the same drogue information as the AMPC",
            "",
            "The paper's baselines track the drogue as it is measured; the AMPC also has a "
            "drogue filter (on a measured drogue; the truth here) and a drogue predictor. The "
            "`*_fair` rows fly each baseline on that same estimate "
            "(`drogue_estimate: filtered_predicted`: the AMPC's filter and predictor, the drogue "
            "tracked where it is predicted to be "
            + ", ".join(f"{n} {fair_lead_s(n):g} s" for n in fair) + " ahead), with their "
            "gains retuned on it. The first rows are the baselines as the paper describes "
            "them.",
            "",
            _group_table(report, [*paper_baselines, *fair], None),
            "",
            "Tuning budgets (not equal; stated so the comparison can be judged):",
            "",
            *(f"* `{k}`: {v}" for k, v in TUNING_BUDGETS.items()),
            "",
        ]
    ablations = [e.name for e in c.entries if e.group is ReportGroup.ABLATION]
    if ablations:
        ref = ABLATION_REFERENCE if ABLATION_REFERENCE in report.summaries else None
        parts += [
            "## Ablations: what each ingredient of the AMPC is worth",
            "",
            "Each row is the shipped AMPC (`ampc`, docking phase from 10 m) with one ingredient "
            "switched off by a node parameter (registry variants, refuel_mission.registry."
            "VARIANTS); `ampc_paper` switches off every ingredient the paper does not describe. "
            "The differences are against `ampc` on the same seeds. The shipped weights were "
            "tuned with every ingredient on and are flown unchanged, so a row measures what "
            "the ingredient is worth *to this tuning* (the Y/Z position weight of 64, for one, "
            "was chosen for the relinearised horizon: config/ampc_node.yaml), not what a "
            "controller designed without it could do.",
            "",
            _group_table(report, ([ref] if ref else []) + ablations, ref),
            "",
        ]
    if report.crosswind:
        sc = report.crosswind_scenario
        if sc is not None:
            gust_params = sc.wind.crosswind
            gust = (f"ours: a 1-cosine gust of {gust_params.peak_mps:g} m/s over "
                    f"{gust_params.duration_s:g} s, {gust_params.direction_tanker_rad:.2f} rad "
                    "from the tanker's X axis")
            start = f"started {-sc.docking_start_tanker_m[0]:g} m behind the drogue"
        else:
            gust, start = "our gust", "started behind the handover point"
        parts += [
            "## Crosswind at 12 s (paper §5.3.2)",
            "",
            f"Scenario `{CROSSWIND_SCENARIO}`, seed {sc.seed if sc else '-'}: the paper's world "
            f"with a transient crosswind from t = {PAPER_CROSSWIND_ONSET_S:.0f} s ({gust}; the "
            f"paper gives only the onset), {start} so the gust arrives in mid-approach. "
            "Requests are before the actuator clips them. Our PIDs carry clamping anti-windup; "
            "the `*_no_anti_windup` rows switch it off, the windup the paper describes.",
            "",
            crosswind_markdown(report),
            "",
        ]
        if "crosswind" in figures:
            parts += [f"![requested aileron in the crosswind case]({figures['crosswind']})", ""]
    parts += [
        "## SAC versus DDPG convergence (paper §5.2)",
        "",
        training_markdown(report.training, c.training_logs),
        "",
    ]
    if "training" in figures:
        parts += [f"![training success of SAC and DDPG]({figures['training']})", ""]
    parts += [
        "## Reproduce",
        "",
        f"`refuel paper --runs {c.runs} --ablation-runs {c.side_runs} --seed-base "
        f"{c.seed_base} --out DIR` (add `--json` for "
        "the figures as one JSON object); the runs are deterministic for a seed.",
    ]
    return "\n".join(parts) + "\n"


# --- plots ---------------------------------------------------------------------------------------


def plot_success(report: PaperReport, path: Path) -> Path:
    """Success by our rule and the paper's with Wilson intervals, the paper's rate beside."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(report.summaries)
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(max(7.0, 0.7 * len(names) + 2.0), 4.5))
    for offset, attr, ci_attr, label in (
        (-0.2, "success_rate", "success_ci95", "ours, our rule"),
        (0.0, "success_rate_paper_rule", "success_ci95_paper_rule", "ours, paper's rule"),
    ):
        rates = np.array([getattr(report.summaries[n], attr) for n in names])
        cis = np.array([getattr(report.summaries[n], ci_attr) for n in names])
        err = np.vstack([rates - cis[:, 0], cis[:, 1] - rates])
        ax.bar(x + offset, rates, width=0.2, yerr=err, capsize=3, label=label)
    paper = [PAPER_FIGURES[n].success_rate if n in PAPER_FIGURES else None for n in names]
    px = [xi + 0.2 for xi, p in zip(x, paper, strict=True) if p is not None]
    ax.bar(px, [p for p in paper if p is not None], width=0.2, label="paper (Table 3)")
    ax.set_xticks(x, names, rotation=45, ha="right")
    ax.set_ylabel("docking success rate")
    ax.set_ylim(0.0, 1.05)
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_crosswind(report: PaperReport, path: Path) -> Path:
    """Every crosswind run's requested aileron against +-25 deg and the paper's 35 deg."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    for r in report.crosswind:
        ax.plot(r.t_s, r.aileron_deg, label=r.controller, lw=1.0)
    limit = SURFACE_LIMIT_RAD * RAD_TO_DEG
    for sign in (1.0, -1.0):
        ax.axhline(sign * limit, color="k", ls="--", lw=1.0)
        ax.axhline(sign * PAPER_CROSSWIND_AILERON_DEG, color="tab:red", ls=":", lw=1.0)
    ax.axvline(PAPER_CROSSWIND_ONSET_S, color="tab:gray", lw=1.0)
    ax.text(PAPER_CROSSWIND_ONSET_S, limit, " gust onset", va="bottom", fontsize=8)
    ax.set_xlabel("time since the docking start [s]")
    ax.set_ylabel("requested aileron [deg]")
    ax.set_title("Crosswind at 12 s: +-25 deg limit (dashed), paper's 35 deg (dotted)")
    ax.legend(fontsize=8, ncol=3)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_training(training: dict[str, Any], path: Path) -> Path:
    """The kept training curves (success and return, moving means), SAC and DDPG."""
    from refuel_sac_training.train import plot_learning_curves

    plot_learning_curves(dict(training["curves"]), path, TRAINING_CURVE_WINDOW)
    return path


# --- output --------------------------------------------------------------------------------------


def report_json(report: PaperReport) -> dict[str, Any]:
    """The report's figures as one JSON-safe object: per controller the campaign summary
    (:meth:`CampaignSummary.as_json`) with its group, the paper's figures where it has them and
    the extra figures; the crosswind case; the configuration and timings."""
    groups = {e.name: e.group.value for e in report.config.entries}
    controllers: dict[str, Any] = {}
    for name, s in report.summaries.items():
        extra = extra_figures(report.results[name])
        paper = PAPER_FIGURES.get(name)
        controllers[name] = {
            **s.as_json(),
            "group": groups[name],
            "run_wall_s": report.run_s[name],
            "overshoot_max_yz_mean_m": extra.overshoot_mean_m,
            "overshoot_max_yz_worst_m": extra.overshoot_worst_m,
            "runs_with_saturation": extra.runs_saturated,
            "miss_distance_median_m": extra.miss_median_m,
            "paper": None if paper is None else {
                k: v for k, v in vars(paper).items() if k != "label"
            },
        }
    c = report.config
    return json_safe({
        "runs": c.runs,
        "ablation_runs": c.side_runs,
        "seed_base": c.seed_base,
        "workers": c.workers,
        "time_limit_s": c.time_limit_s,
        "wall_s": report.wall_s,
        "capture_radius_m": CAPTURE_RADIUS_M,
        "controllers": controllers,
        "crosswind": [
            {"controller": r.controller, "max_aileron_deg": r.max_aileron_deg,
             "max_aileron_t_s": r.max_aileron_t_s, "success": r.success,
             "breakaway_reason": r.breakaway_reason}
            for r in report.crosswind
        ],
        "paper_crosswind_aileron_deg": PAPER_CROSSWIND_AILERON_DEG,
        "training_logs": None if report.training is None else report.training["root"],
        "training": None if report.training is None else report.training["summary"],
    })


#: File names the report writes into its folder.
REPORT_FILE = "report.md"
JSON_FILE = "report.json"
RUNS_FILE = "runs.csv"
FIGURE_FILES = {
    "success": "success.png",
    "miss": "miss_vs_closure.png",
    "crosswind": "crosswind_aileron.png",
    "training": "sac_vs_ddpg.png",
}


def write_report(report: PaperReport, out: Path) -> list[Path]:
    """Write the Markdown report, its PNG plots, ``report.json`` and every run's metrics
    (``runs.csv``) into ``out``; returns the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    written = [write_runs_csv([r for rs in report.results.values() for r in rs], out / RUNS_FILE)]
    figures: dict[str, str] = {}
    written.append(plot_success(report, out / FIGURE_FILES["success"]))
    figures["success"] = FIGURE_FILES["success"]
    written.append(plot_campaign(report.results, out / FIGURE_FILES["miss"]))
    figures["miss"] = FIGURE_FILES["miss"]
    if report.crosswind:
        written.append(plot_crosswind(report, out / FIGURE_FILES["crosswind"]))
        figures["crosswind"] = FIGURE_FILES["crosswind"]
    if report.training is not None:
        written.append(plot_training(report.training, out / FIGURE_FILES["training"]))
        figures["training"] = FIGURE_FILES["training"]
    md = out / REPORT_FILE
    md.write_text(report_markdown(report, figures), encoding="utf-8")
    js = out / JSON_FILE
    js.write_text(json.dumps(report_json(report), indent=2), encoding="utf-8")
    return [md, js, *written]


__all__ = [
    "ABLATION_GROUP",
    "BEHIND_SAC_GROUP",
    "CROSSWIND_CONTROLLERS",
    "DEFAULT_RUNS",
    "FAIR_GROUP",
    "PAPER_FIGURES",
    "PAPER_GROUP",
    "REPORT_ENTRIES",
    "REPORT_SEED_BASE",
    "PaperFigures",
    "PaperReport",
    "PaperReportConfig",
    "ReportEntry",
    "ReportGroup",
    "extra_figures",
    "fair_lead_s",
    "projected_s",
    "read_training_logs",
    "report_json",
    "report_markdown",
    "run_paper_report",
    "write_report",
]
