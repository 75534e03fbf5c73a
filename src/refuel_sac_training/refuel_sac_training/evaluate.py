"""Held-out evaluation of a SAC policy file on the full hose-drogue.

    python -m refuel_sac_training.evaluate --seeds 100 --policy PATH --out DIR [--drogue hose]
        [--selection]

Flies ``--seeds`` episodes with reset seeds ``EVALUATION_SEED_BASE + j`` (disjoint from the
training and validation seeds, see :mod:`refuel_sac_training.train`; with ``--selection`` the
model-selection seeds ``SELECTION_SEED_BASE + j`` instead, for choosing among checkpoints
without touching the held-out set) through the same
:class:`~refuel_sac_node.policy.SacRendezvousController` the node uses (NumPy policy +
guidance tracker, decision schedule), on the JSBSim plant with the full lumped-mass hose.

Writes ``evaluation.json`` (gate success rate with its Wilson 95 % interval, outcome counts,
collision-envelope and vortex-core entries, minimum clearances, time to the gate) and
``paths.png`` (side and top views of every receiver path in the tanker frame, vortex cores and
the drogue marked), and ``episodes.csv``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker
from refuel_core.statistics import wilson_interval
from refuel_sac_node.geometry import Outcome, envelope_check
from refuel_sac_node.policy import SHIPPED_POLICY_PATH, SacPolicy, SacRendezvousController

from refuel_sac_node.config import EnvParams, load_sac_params
from refuel_sac_training.drogue_models import DrogueModelKind
from refuel_sac_training.env import RendezvousEnv
from refuel_sac_training.train import EVALUATION_SEED_BASE, SELECTION_SEED_BASE

FloatArray = npt.NDArray[np.float64]



@dataclass(frozen=True)
class EpisodeRecord:
    """One evaluation episode: outcome, time [s], minimum clearances [m] and the CG path
    (M, 3) in the tanker frame relative to the tanker's reference point."""

    seed: int
    outcome: str
    t_s: float
    min_vortex_clearance_m: float
    min_hose_clearance_m: float
    min_tanker_clearance_m: float
    path_tanker_m: FloatArray
    drogue_tanker_m: FloatArray


def fly_episode(
    env: RendezvousEnv, controller: SacRendezvousController, seed: int
) -> EpisodeRecord:
    """One episode with the controller in the loop, ticking the env's plant/drogue directly so
    that the node's code path (decision schedule in the controller) is what is evaluated."""
    env.reset(seed=seed)
    receiver, drogue = env.receiver_state, env.drogue_state
    controller.reset(receiver, drogue)
    tanker = env.tanker
    vortex = hose = body = math.inf
    path = [
        ned_to_tanker(receiver.pos_ned_m - tanker.position_ned_m(receiver.t_s), tanker.track_rad)
    ]
    outcome = Outcome.RUNNING
    max_ticks = env.params.max_decisions * env.params.ticks_per_decision
    for _ in range(max_ticks):
        out = controller.step(receiver, drogue)
        receiver = env.plant.step(out.command)
        drogue = env._drogue.advance(receiver.t_s, receiver) if env._drogue is not None else drogue
        env._receiver, env._drogue_state = receiver, drogue
        check = envelope_check(
            receiver.pos_ned_m, receiver.t_s, drogue, tanker, env.wake, env.params.envelope
        )
        vortex = min(vortex, check.vortex_clearance_m)
        hose = min(hose, check.hose_clearance_m)
        body = min(body, check.tanker_clearance_m)
        path.append(
            ned_to_tanker(
                receiver.pos_ned_m - tanker.position_ned_m(receiver.t_s), tanker.track_rad
            )
        )
        outcome = env._tick_outcome()
        if outcome is not Outcome.RUNNING:
            break
    if outcome is Outcome.RUNNING:
        outcome = Outcome.TIMEOUT
    drogue_rel = ned_to_tanker(
        drogue.pos_ned_m - tanker.position_ned_m(drogue.t_s), tanker.track_rad
    )
    return EpisodeRecord(
        seed,
        outcome.value,
        float(receiver.t_s),
        vortex,
        hose,
        body,
        np.asarray(path),
        np.asarray(drogue_rel),
    )


def summarise(records: Sequence[EpisodeRecord]) -> dict[str, Any]:
    """Success rate with its Wilson interval, outcome counts, entries and clearances."""
    n = len(records)
    succ = sum(r.outcome == Outcome.GATE.value for r in records)
    lo, hi = wilson_interval(succ, n)
    counts: dict[str, int] = {}
    for r in records:
        counts[r.outcome] = counts.get(r.outcome, 0) + 1
    collision_values = {o.value for o in Outcome if o.is_collision}
    gate_times = [r.t_s for r in records if r.outcome == Outcome.GATE.value]
    return {
        "episodes": n,
        "gate_successes": succ,
        "gate_success_rate": succ / n if n else 0.0,
        "gate_success_wilson95": [lo, hi],
        "outcomes": counts,
        "collision_envelope_entries": sum(r.outcome in collision_values for r in records),
        "vortex_core_entries": sum(r.min_vortex_clearance_m < 0.0 for r in records),
        "min_vortex_clearance_m": min(
            (r.min_vortex_clearance_m for r in records), default=math.inf
        ),
        "min_hose_clearance_m": min((r.min_hose_clearance_m for r in records), default=math.inf),
        "min_tanker_clearance_m": min(
            (r.min_tanker_clearance_m for r in records), default=math.inf
        ),
        "time_to_gate_s_mean": float(np.mean(gate_times)) if gate_times else None,
        "time_to_gate_s_max": float(np.max(gate_times)) if gate_times else None,
    }


def plot_paths(records: Sequence[EpisodeRecord], env: RendezvousEnv, out_png: Path) -> None:
    """Side (X-Z) and top (X-Y) views of the CG paths, tanker frame, with the vortex cores."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tanker = env.tanker
    fig, (ax_side, ax_top) = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    for r in records:
        colour = "tab:green" if r.outcome == Outcome.GATE.value else "tab:red"
        ax_side.plot(r.path_tanker_m[:, 0], r.path_tanker_m[:, 2], color=colour, lw=0.6, alpha=0.6)
        ax_top.plot(r.path_tanker_m[:, 0], r.path_tanker_m[:, 1], color=colour, lw=0.6, alpha=0.6)
    if env.wake is not None:
        stations = np.linspace(0.0, 110.0, 56)
        cores = env.wake.vortex_centres_ned_m(stations, 0.0)
        for c in range(2):
            rel = ned_to_tanker(cores[:, c, :] - tanker.position_ned_m(0.0), tanker.track_rad)
            label = "vortex core" if c == 0 else None
            ax_side.plot(rel[:, 0], rel[:, 2], "k--", lw=1.2, label=label)
            ax_top.plot(rel[:, 0], rel[:, 1], "k--", lw=1.2, label=label)
            radius = env.params.envelope.vortex_radius_m
            ax_top.fill_between(
                rel[:, 0], rel[:, 1] - radius, rel[:, 1] + radius, color="grey", alpha=0.2
            )
            ax_side.fill_between(
                rel[:, 0],
                rel[:, 2] - radius,
                rel[:, 2] + radius,
                color="grey",
                alpha=0.2,
                label="core keep-out" if c == 0 else None,
            )
    drogues = np.array([r.drogue_tanker_m for r in records])
    if drogues.size:
        ax_side.plot(drogues[:, 0], drogues[:, 2], "bo", ms=3, label="drogue (end of episode)")
        ax_top.plot(drogues[:, 0], drogues[:, 1], "bo", ms=3)
    ax_side.set_ylabel("Z up [m] (tanker frame)")
    ax_top.set_ylabel("Y left [m]")
    ax_top.set_xlabel("X forward [m] (tanker frame, from its reference point)")
    ax_side.set_title("Receiver CG paths (green: docking gate reached, red: not) - side view")
    ax_top.set_title("top view")
    ax_side.legend(loc="lower right", fontsize=8)
    for ax in (ax_side, ax_top):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def evaluate(
    policy_path: Path,
    n_seeds: int,
    out_dir: Path,
    drogue: DrogueModelKind = DrogueModelKind.HOSE,
    params: EnvParams | None = None,
    progress: bool = True,
    seed_base: int = EVALUATION_SEED_BASE,
) -> dict[str, Any]:
    """Run the evaluation on reset seeds ``seed_base + j`` and write the files (module
    docstring); returns the summary."""
    from tqdm import tqdm

    params = params if params is not None else EnvParams()
    policy = SacPolicy.load(policy_path)
    out_dir.mkdir(parents=True, exist_ok=True)
    records: list[EpisodeRecord] = []
    t0 = time.perf_counter()
    with RendezvousEnv(params, drogue_kind=drogue) as env:
        controller = SacRendezvousController(policy, params, env.tanker)
        for j in tqdm(range(n_seeds), desc="evaluate", unit="ep", disable=not progress):
            records.append(fly_episode(env, controller, seed_base + j))
        summary = summarise(records)
        summary.update(
            {
                "policy": policy_path.name,
                "drogue": drogue.value,
                "seed_base": seed_base,
                "wall_s": time.perf_counter() - t0,
                "policy_metadata": policy.metadata,
                "rejected_inputs": controller.rejected_inputs,
                "rejected_outputs": controller.rejected_outputs,
            }
        )
        plot_paths(records, env, out_dir / "paths.png")
    with (out_dir / "episodes.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(
            [
                "seed",
                "outcome",
                "t_s",
                "min_vortex_clearance_m",
                "min_hose_clearance_m",
                "min_tanker_clearance_m",
            ]
        )
        for r in records:
            w.writerow(
                [
                    r.seed,
                    r.outcome,
                    f"{r.t_s:.2f}",
                    f"{r.min_vortex_clearance_m:.2f}",
                    f"{r.min_hose_clearance_m:.2f}",
                    f"{r.min_tanker_clearance_m:.2f}",
                ]
            )
    (out_dir / "evaluation.json").write_text(
        json.dumps(summary, indent=2, default=str), encoding="utf-8"
    )
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; prints the summary."""
    ap = argparse.ArgumentParser(
        prog="refuel_sac_training.evaluate", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--policy", type=Path, default=SHIPPED_POLICY_PATH)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument(
        "--drogue", choices=[k.value for k in DrogueModelKind], default=DrogueModelKind.HOSE.value
    )
    ap.add_argument("--params-file", type=Path, default=None)
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument(
        "--selection",
        action="store_true",
        help="fly the model-selection seeds instead of the held-out evaluation seeds",
    )
    a = ap.parse_args(argv)
    if a.seeds < 1:
        ap.error("--seeds must be >= 1")
    params = load_sac_params(a.params_file) if a.params_file else EnvParams()
    summary = evaluate(
        a.policy,
        a.seeds,
        a.out,
        DrogueModelKind(a.drogue),
        params,
        not a.no_progress,
        SELECTION_SEED_BASE if a.selection else EVALUATION_SEED_BASE,
    )
    print(
        json.dumps(
            {k: v for k, v in summary.items() if k != "policy_metadata"}, indent=2, default=str
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
