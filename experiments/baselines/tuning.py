"""One repeatable tuning procedure for every docking controller (PID, fuzzy PID, NDI, AMPC).

``python -m experiments.baselines.tuning --controller pid|fuzzy_pid|ndi|ampc --seed S``

Procedure (the same for every controller; only the gain list differs)
---------------------------------------------------------------------
* **Gains and box**: each controller declares the gains it exposes to tuning (:data:`SPACES`),
  each with a box [low, high]: by default [g0 / 4, 4 g0] around the start value g0 (the code
  defaults, or ``--base-params-file``: restarting from a tuned set re-centres the boxes, which
  widens them past any edge the previous search stopped at; the fuzzy PID is designed around
  a tuned PID, so its nominal PID gains can start from the tuned PID's with ``--pid-from``),
  searched in log coordinates (:class:`Gain`); a few bounded shares (fuzzy spans, damping
  ratios) are searched linearly. Coordinates are normalised to u in [0, 1]^d.
* **Cost** of a gain vector: the mean over the tuning seeds of

      J = min(miss, 3 m) + sqrt(RMSE_x^2 + RMSE_y^2 + RMSE_z^2) + 5 * saturation_rate
          + 1 * (0 if docked else 1) + 3 * (0 if crossed else 1)                [m-equivalent]

  with miss = 3 m when the probe never crossed the capture plane (breakaway, time limit). The
  last term makes a run that never reaches the plane (typically a divergence the mode switch
  cut short, whose truncated RMSE would otherwise look small) cost more than any crossing. Flown
  by the product's campaign runner and metrics (:mod:`experiments.baselines.flights` over
  :mod:`refuel_evaluation.campaign`, the loop the evaluation uses) in the chosen scenario
  (default: the paper's), with what the scenario sets on the controller (the AMPC's drogue
  filter under sensing, its tanker track).
* **Seeds**: tuning seeds ``first_tuning_seed + i`` (default 1000, 1001, ...), disjoint from the
  evaluation seeds 0..49 of :mod:`experiments.baselines.compare`.
* **Search**: a seeded (1+lambda) evolution strategy (Rechenberg/Schwefel; step size adapted by
  success, as the 1/5th rule): start at the defaults, sample lambda candidates
  u_i = clip(u_best + sigma N(0, I), 0, 1), keep the best if it lowers the cost; sigma grows by
  1.3 after an improving generation and shrinks by 0.85 otherwise, within [0.02, 0.5]; stop after
  ``budget`` candidate evaluations. The random numbers come only from
  ``numpy.random.default_rng(seed)`` and every run is deterministic for its seed, so the same
  ``--seed`` (and budget, seeds, scenario) reproduces the same gains, whatever ``--workers``.
* **Output**: a YAML in the node's layout (``baseline_node: ros__parameters: <controller>: ...``,
  or ``ampc_node: ros__parameters: ...`` for the AMPC) holding the controller's complete
  parameters with the tuned values, the command and the cost before and after in its header; use
  it as a second ``--params-file`` over the default YAML.
"""

from __future__ import annotations

import argparse
import dataclasses
import enum
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml
from refuel_core.params import load_params
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_evaluation.metrics import DockingMetrics
from refuel_mission.registry import CONTROLLER_NAMES

from experiments.baselines.flights import ControllerSpec, default_params, fly_campaign
from refuel_baseline_node.config import NODE_NAME, BaselineNodeParams

FloatArray = npt.NDArray[np.float64]

#: Miss charged for a run that never crossed the capture plane, and the cap on any miss [m].
MISS_CAP_M = 3.0
#: Weight of the saturation rate in the cost [m per unit rate]: 5 % saturation costs 0.25 m.
SATURATION_WEIGHT_M = 5.0
#: Cost of a failed docking [m-equivalent].
FAILURE_WEIGHT_M = 1.0
#: Extra cost of a run that never crossed the capture plane (breakaway, time limit) [m-equiv.].
NO_CROSSING_WEIGHT_M = 3.0
#: Default first tuning seed (evaluation uses 0..49).
FIRST_TUNING_SEED = 1000
#: Default number of tuning seeds and candidate evaluations.
DEFAULT_TUNING_SEEDS = 6
DEFAULT_BUDGET = 48
#: Evolution strategy constants (see the module docstring).
SIGMA0 = 0.15
SIGMA_MIN, SIGMA_MAX = 0.02, 0.5
SIGMA_UP, SIGMA_DOWN = 1.3, 0.85
#: Half-width of the default log box: [g0 / 4, 4 g0].
BOX_FACTOR = 4.0
#: Box of the fuzzy spans: up to the largest span FuzzyParams accepts (0.95: a gain never drops
#: below 5 % of its nominal value); the previous box [0, 0.9] had span_ki at its edge.
SPAN_MAX = 0.95
#: Box of the NDI error-dynamics damping ratios (linear): from very lightly damped 0.1 to
#: overdamped 2.0. The box [0.5, 1.5] had zeta_Y and zeta_Z at its lower edge, and a search in
#: [0.3, 2.0] put zeta_Y at 0.3 again (the inner loops' lag adds damping of their own).
ZETA_BOX = (0.1, 2.0)


@dataclass(frozen=True)
class Gain:
    """One tunable parameter: a dotted path into the controller's parameters (a trailing integer
    indexes a tuple), its box, and whether it is searched in log coordinates."""

    path: str
    low: float
    high: float
    log: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ValueError(f"gain {self.path}: need a finite box low < high")
        if self.log and self.low <= 0.0:
            raise ValueError(f"gain {self.path}: a log box needs low > 0")

    def to_value(self, u: float) -> float:
        """Gain value at normalised coordinate u in [0, 1]."""
        if self.log:
            return float(self.low * (self.high / self.low) ** u)
        return float(self.low + (self.high - self.low) * u)

    def to_unit(self, value: float) -> float:
        """Normalised coordinate of ``value`` (clipped into the box)."""
        v = min(max(value, self.low), self.high)
        if self.log:
            return math.log(v / self.low) / math.log(self.high / self.low)
        return (v - self.low) / (self.high - self.low)


def get_path(params: Any, path: str) -> float:
    """The number at dotted ``path`` of a (nested) parameter dataclass."""
    obj = params
    for part in path.split("."):
        obj = obj[int(part)] if part.isdigit() else getattr(obj, part)
    return float(obj)


def set_path(params: Any, path: str, value: float) -> Any:
    """A copy of ``params`` with the number at dotted ``path`` replaced (nested ``replace``)."""
    head, _, rest = path.partition(".")
    if head.isdigit():
        items = list(params)
        items[int(head)] = set_path(items[int(head)], rest, value) if rest else value
        return tuple(items)
    if not rest:
        return dataclasses.replace(params, **{head: value})
    return dataclasses.replace(params, **{head: set_path(getattr(params, head), rest, value)})


def _around(params: Any, paths: Sequence[str]) -> list[Gain]:
    """Log boxes [g0 / 4, 4 g0] around the current values."""
    gains = []
    for path in paths:
        g0 = get_path(params, path)
        if g0 <= 0.0:
            raise ValueError(f"gain {path} has default {g0}: give it an explicit box")
        gains.append(Gain(path, g0 / BOX_FACTOR, g0 * BOX_FACTOR))
    return gains


_PID_PATHS = [f"gains.{loop}.{k}" for loop in ("x_throttle", "z_pitch", "y_roll",
                                                "pitch_elevator", "roll_aileron")
              for k in ("kp", "ki", "kd")] + ["gains.yaw_rudder.kp", "gains.yaw_rudder.kd"]
_NDI_PATHS = ([f"position_omega_radps.{i}" for i in range(3)]
              + [f"position_ki.{i}" for i in range(3)]
              + ["k_phi", "k_alpha", "k_beta", "thrust_bandwidth_radps"]
              + [f"rate_bandwidth_radps.{i}" for i in range(3)])


def search_space(name: str, params: Any) -> list[Gain]:
    """The gains tuned for controller ``name`` around ``params`` (see :data:`SPACES`)."""
    if name == "pid":
        return _around(params, _PID_PATHS)
    if name == "fuzzy_pid":
        spans = [Gain(f"fuzzy.span_{k}", 0.0, SPAN_MAX, log=False) for k in ("kp", "ki", "kd")]
        return _around(params, [f"pid.{p}" for p in _PID_PATHS]) + spans
    if name == "ndi":
        zeta = [Gain(f"position_zeta.{i}", *ZETA_BOX, log=False) for i in range(3)]
        return _around(params, _NDI_PATHS) + zeta
    if name == "ampc":
        n_r = len(params.r_increment)
        return _around(params, [f"q_position.{i}" for i in range(3)]
                       + [f"q_velocity.{i}" for i in range(3)]
                       + [f"r_increment.{i}" for i in range(n_r)])
    raise ValueError(f"unknown controller {name!r}")


#: Human-readable statement of each controller's tuned gains (for --help and reports).
SPACES = {
    "pid": "PID: kp, ki, kd of X->throttle, Z->pitch, Y->bank, pitch->elevator, roll->aileron; "
           "kp, kd of the yaw damper (17 gains, log box [g0/4, 4 g0])",
    "fuzzy_pid": "fuzzy PID: the 17 nominal PID gains (as PID) + span_kp, span_ki, span_kd "
                 "(linear in [0, 0.95])",
    "ndi": "NDI: w and k_i of the X, Y, Z error dynamics, k_phi, k_alpha, k_beta, k_T, the "
           "three rate bandwidths (log box), zeta X, Y, Z (linear in [0.1, 2.0])",
    "ampc": "AMPC: Q position (3), Q velocity (3), R increment (4) (log box)",
}


def run_cost(m: DockingMetrics) -> float:
    """The per-run cost J of the module docstring [m-equivalent]."""
    miss = m.miss_distance_m if math.isfinite(m.miss_distance_m) else MISS_CAP_M
    rmse = math.sqrt(sum(v * v if math.isfinite(v) else MISS_CAP_M**2
                         for v in (m.rmse_x_m, m.rmse_y_m, m.rmse_z_m)))
    return (min(miss, MISS_CAP_M) + rmse + SATURATION_WEIGHT_M * m.saturation_rate
            + FAILURE_WEIGHT_M * (0.0 if m.success else 1.0)
            + NO_CROSSING_WEIGHT_M * (0.0 if m.crossed else 1.0))


@dataclass(frozen=True)
class TuningResult:
    """Outcome: tuned parameters, their values by path, the costs, and the evaluation log
    (one (cost, u) row per evaluated candidate, in order)."""

    controller: str
    params: Any
    values: dict[str, float]
    initial_cost: float
    best_cost: float
    evaluations: int
    history: list[tuple[float, list[float]]]


def _apply(params: Any, gains: Sequence[Gain], u: FloatArray) -> Any:
    out = params
    for gain, ui in zip(gains, u, strict=True):
        out = set_path(out, gain.path, gain.to_value(float(ui)))
    return out


def tune(name: str, *, seed: int, budget: int = DEFAULT_BUDGET,
         tuning_seeds: Sequence[int] | None = None, scenario: ScenarioParams,
         workers: int = 2, base_params: Any = None, lam: int = 4,
         progress: bool = True, drogue_lead_s: float | None = None) -> TuningResult:
    """Run the procedure of the module docstring for controller ``name`` (a baseline with
    ``drogue_lead_s``: flying on the AMPC's drogue estimate that far ahead)."""
    if budget < 0:
        raise ValueError(f"budget must be >= 0, got {budget}")
    seeds = list(tuning_seeds) if tuning_seeds is not None else [
        FIRST_TUNING_SEED + i for i in range(DEFAULT_TUNING_SEEDS)]
    if any(0 <= s < 50 for s in seeds):
        raise ValueError("tuning seeds must be disjoint from the evaluation seeds 0..49")
    base = base_params if base_params is not None else default_params(name)
    gains = search_space(name, base)
    rng = np.random.default_rng(seed)

    def cost_of(u: FloatArray, label: str) -> float:
        spec = ControllerSpec(name, _apply(base, gains, u), drogue_lead_s)
        results = fly_campaign(spec, scenario, seeds, workers=workers, progress=progress,
                               desc=label)
        return float(np.mean([run_cost(r.metrics) for r in results]))

    u_best = np.array([g.to_unit(get_path(base, g.path)) for g in gains])
    best = cost_of(u_best, f"{name} start")
    initial = best
    history: list[tuple[float, list[float]]] = [(best, u_best.tolist())]
    sigma = SIGMA0
    evaluations = 0
    generation = 0
    while evaluations < budget:
        n = min(lam, budget - evaluations)
        candidates = [np.clip(u_best + sigma * rng.standard_normal(len(gains)), 0.0, 1.0)
                      for _ in range(n)]
        generation += 1
        costs = [cost_of(c, f"{name} gen {generation} cand {i}")
                 for i, c in enumerate(candidates)]
        evaluations += n
        history.extend((c, u.tolist()) for c, u in zip(costs, candidates, strict=True))
        i_min = int(np.argmin(costs))
        if costs[i_min] < best:
            best, u_best = costs[i_min], candidates[i_min]
            sigma = min(sigma * SIGMA_UP, SIGMA_MAX)
        else:
            sigma = max(sigma * SIGMA_DOWN, SIGMA_MIN)
    tuned = _apply(base, gains, u_best)
    values = {g.path: get_path(tuned, g.path) for g in gains}
    return TuningResult(name, tuned, values, initial, best, evaluations, history)


def plain_values(obj: Any) -> Any:
    """A parameter dataclass as plain YAML data (enums by value, tuples as lists), complete:
    a partial group in a YAML file would leave its other fields at the group class's defaults."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain_values(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, tuple):
        return [plain_values(v) for v in obj]
    return obj


def result_yaml(result: TuningResult, header: str, drogue_lead_s: float | None = None) -> str:
    """The tuned parameters, complete, as a node YAML (see module docstring); tuned on the
    AMPC's drogue estimate (``drogue_lead_s``), the baseline's estimate parameters too."""
    body = plain_values(result.params)
    if result.controller == "ampc":
        doc = {"ampc_node": {"ros__parameters": body}}
    else:
        group: dict[str, Any] = {result.controller: body}
        if drogue_lead_s is not None:
            group.update(drogue_estimate="filtered_predicted", drogue_lead_s=drogue_lead_s)
        doc = {"baseline_node": {"ros__parameters": group}}
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    return comment + yaml.safe_dump(doc, sort_keys=True)


def _base_params(name: str, base_file: Path | None, pid_from: Path | None) -> Any:
    """The start point: code defaults, or a YAML's group; for fuzzy_pid optionally the nominal
    PID of another YAML's ``pid`` group (a fuzzy PID is designed around a tuned PID)."""
    if pid_from is not None and name != "fuzzy_pid":
        raise ValueError("--pid-from applies to --controller fuzzy_pid only")
    if base_file is not None and name == "ampc":
        raise ValueError("--base-params-file holds baseline_node parameters, not the AMPC's")
    base = default_params(name)
    if base_file is not None:
        base = getattr(load_params(BaselineNodeParams, NODE_NAME, params_file=base_file), name)
    if pid_from is not None:
        pid = load_params(BaselineNodeParams, NODE_NAME, params_file=pid_from).pid
        base = dataclasses.replace(base, pid=pid)
    return base


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (see module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m experiments.baselines.tuning",
        description="Tune a docking controller's gains on seeds disjoint from the evaluation's.",
        epilog="Gain spaces: " + "; ".join(SPACES.values()),
    )
    parser.add_argument("--controller", required=True, choices=CONTROLLER_NAMES)
    parser.add_argument("--seed", type=int, required=True, help="seed of the search")
    parser.add_argument("--budget", type=int, default=DEFAULT_BUDGET,
                        help="candidate evaluations after the start point")
    parser.add_argument("--tuning-seeds", type=int, default=DEFAULT_TUNING_SEEDS,
                        help="number of scenario seeds per evaluation")
    parser.add_argument("--first-tuning-seed", type=int, default=FIRST_TUNING_SEED)
    parser.add_argument("--scenario", default="paper", help="embedded scenario name or YAML")
    parser.add_argument("--time-limit", type=float, default=None,
                        help="override the scenario's time limit [s]")
    parser.add_argument("-s", "--set", action="append", default=[], metavar="NAME:=VALUE",
                        help="scenario override, e.g. sensing.preset:=modest")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--base-params-file", type=Path, default=None,
                        help="start from this baseline_node YAML's group of the controller "
                             "instead of the code defaults")
    parser.add_argument("--pid-from", type=Path, default=None,
                        help="fuzzy_pid only: take the nominal PID (fuzzy_pid.pid) from this "
                             "YAML's pid group (e.g. the tuned PID)")
    parser.add_argument("--drogue-lead", type=float, default=None, metavar="S",
                        help="a baseline on the AMPC's drogue estimate predicted S seconds "
                             "ahead (drogue_estimate: filtered_predicted; the fair baselines)")
    parser.add_argument("--out", type=Path, default=None, help="YAML to write (default stdout)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    overrides = tuple(args.set) + (
        () if args.time_limit is None else (f"time_limit_s:={args.time_limit}",))
    try:
        scenario = load_scenario(args.scenario, overrides)
    except ValueError as exc:
        parser.error(str(exc))
    seeds = [args.first_tuning_seed + i for i in range(args.tuning_seeds)]
    try:
        base = _base_params(args.controller, args.base_params_file, args.pid_from)
    except ValueError as exc:
        print(f"tuning: {exc}", file=sys.stderr)
        return 1
    started = time.monotonic()
    try:
        result = tune(args.controller, seed=args.seed, budget=args.budget, tuning_seeds=seeds,
                      scenario=scenario, workers=args.workers, progress=not args.quiet,
                      base_params=base, drogue_lead_s=args.drogue_lead)
    except ValueError as exc:
        print(f"tuning: {exc}", file=sys.stderr)
        return 1
    header = (
        f"Tuned by: python -m experiments.baselines.tuning --controller {args.controller} "
        f"--seed {args.seed} --budget {args.budget} --tuning-seeds {args.tuning_seeds} "
        f"--first-tuning-seed {args.first_tuning_seed} --scenario {args.scenario} "
        f"--workers {args.workers}"
        + (f" --base-params-file {args.base_params_file}" if args.base_params_file else "")
        + (f" --pid-from {args.pid_from}" if args.pid_from else "")
        + (f" --time-limit {args.time_limit}" if args.time_limit is not None else "")
        + (f" --drogue-lead {args.drogue_lead}" if args.drogue_lead is not None else "")
        + "".join(f" --set {o}" for o in args.set)
        + f"\ncost (mean J over seeds {seeds[0]}..{seeds[-1]}): start {result.initial_cost:.4f}"
        f" -> tuned {result.best_cost:.4f} after {result.evaluations} evaluations"
    )
    text = result_yaml(result, header, args.drogue_lead)
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
    print(f"{header}\n({time.monotonic() - started:.0f} s wall)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
