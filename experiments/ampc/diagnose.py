"""Where the docking miss comes from: ``python -m experiments.ampc.diagnose --seeds 1000..1007``.

A diagnostic, never the shipped controller. With the bow wave off (the paper scenario) the
hose-drogue does not depend on the receiver before contact, so its trajectory for a seed can be
flown once without a receiver (:func:`experiments.ampc.drogue_record.record_drogue`) and then
handed to the controller as a *clairvoyant* predictor
(:class:`~experiments.ampc.clairvoyant.ClairvoyantPredictor`: the true future drogue position
and velocity over the horizon, relative to the nominal station). The gap between the shipped
predictor and the clairvoyant one bounds what a better drogue predictor can gain; what remains
with the clairvoyant one is tracking (airframe agility, receiver turbulence, model error).

A third mode, ``steady``, takes the drogue's motion away instead: the hose flies in the same
world without turbulence (it hangs steady in the wake) while the receiver flies in the
scenario's gusts, with the clairvoyant predictor of that steady drogue. What remains is the
receiver's own station keeping in turbulence.

Per run it prints the mission metrics (DESIGN §5) plus the tracking error's RMS over the last
``TERMINAL_WINDOW_S`` before the crossing (Y, Z) and, for the shipped predictor, the RMS error
of its 1 s-ahead drogue prediction over the run (so predictor error and tracking lag can be
told apart).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_ampc_node.params import AmpcParams
from refuel_core.frames import ned_to_tanker
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.wind import CalmAir
from refuel_evaluation.metrics import compute_metrics
from refuel_mission.inprocess import run_docking
from refuel_sim_node.numpy_plant import NumpyPlant

from experiments.ampc.clairvoyant import DiagnosticController
from experiments.ampc.drogue_record import record_drogue
from experiments.ampc.evaluate_docking import build_params, resolve_scenario_name
from experiments.ampc.linearised_plant import LinearisedPlant

FloatArray = npt.NDArray[np.float64]

#: Window before the first crossing over which the terminal tracking RMS is taken [s] (about
#: the last 2.5 m of closure at the default 0.8 m/s).
TERMINAL_WINDOW_S = 3.0


def steady_drogue_scenario(scenario: ScenarioParams) -> ScenarioParams:
    """The same scenario without turbulence: the world the ``steady`` mode's hose flies in."""
    return replace(scenario, wind=replace(scenario.wind, turbulence_enabled=False))


#: Receiver plants of ``--receiver``: JSBSim; the NumPy model in the scenario's wind or in calm
#: air; the NumPy model's linearisation at trim (linearised_plant.LinearisedPlant) in calm air.
RECEIVERS = ("jsbsim", "numpy", "numpy_calm", "linear_calm")


def receiver_factory(kind: str) -> Any:
    """The ``run_docking(receiver_plant=...)`` factory of a ``--receiver`` name (None: JSBSim)."""
    if kind == "jsbsim":
        return None
    if kind == "numpy":
        return lambda aircraft, params, wind: NumpyPlant(aircraft, params, wind)
    if kind == "numpy_calm":
        return lambda aircraft, params, wind: NumpyPlant(aircraft, params, CalmAir())
    if kind == "linear_calm":
        return lambda aircraft, params, wind: LinearisedPlant(aircraft, params, CalmAir())
    raise ValueError(f"unknown receiver {kind!r}; one of {RECEIVERS}")


def diagnose_seed(scenario: ScenarioParams, params: AmpcParams, seed: int,
                  clairvoyant: bool, steady_drogue: bool = False,
                  receiver: str = "jsbsim") -> dict[str, float]:
    """One run; metrics, terminal tracking RMS and (shipped predictor) 1 s prediction RMS.
    ``steady_drogue``: the hose flies without turbulence (see the module docstring);
    ``receiver``: one of :data:`RECEIVERS`."""
    seeded = scenario.with_seed(seed)
    hose_world = steady_drogue_scenario(seeded) if steady_drogue else None
    record = record_drogue(seeded if hose_world is None else hose_world)
    ctrl = DiagnosticController(params, record if clairvoyant else None)
    result = run_docking(seeded, ctrl, hose_scenario=hose_world,
                         receiver_plant=receiver_factory(receiver))
    m = compute_metrics(result.trace)
    tr = result.trace
    t_end = tr.crossing_t_s if math.isfinite(tr.crossing_t_s) else float(tr.t_s[-1])
    win = (tr.t_s >= t_end - TERMINAL_WINDOW_S) & (tr.t_s <= t_end)
    rms = np.sqrt(np.mean(tr.rel_tanker_m[win] ** 2, axis=0)) if np.any(win) else np.full(3, np.nan)
    # 1 s prediction error in the tanker frame (Y, Z), where the truth is known.
    t_pred = np.array([t for t, _ in ctrl.pred_log])
    p_pred = np.array([p for _, p in ctrl.pred_log])
    keep = t_pred <= t_end
    true_pos, _ = record.at(t_pred[keep])
    p_nom = np.array([ctrl.nominal_station_ned_m(float(t)) for t in t_pred[keep]])
    pred_err = p_pred[keep] - ned_to_tanker(true_pos - p_nom, params.tanker_track_rad)
    pred_rms = np.sqrt(np.mean(pred_err**2, axis=0)) if len(pred_err) else np.full(3, np.nan)
    d_rel = ned_to_tanker(record.pos_ned_m - record.pos_ned_m.mean(axis=0),
                          params.tanker_track_rad)
    return {
        "seed": float(seed), "success": float(m.success), "breakaway": float(m.breakaway),
        "miss_m": m.miss_distance_m, "closure_mps": m.closure_speed_mps,
        "term_rms_y_m": float(rms[1]), "term_rms_z_m": float(rms[2]),
        "pred1s_rms_y_m": float(pred_rms[1]), "pred1s_rms_z_m": float(pred_rms[2]),
        "drogue_std_y_m": float(np.std(d_rel[:, 1])), "drogue_std_z_m": float(np.std(d_rel[:, 2])),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: per-seed table for the shipped predictor and the clairvoyant one."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.diagnose")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--mode", choices=["shipped", "clairvoyant", "both", "steady"],
                    default="both", help="steady: the drogue hangs still (hose without "
                    "turbulence), the receiver flies in the gusts, clairvoyant predictor")
    ap.add_argument("--receiver", choices=RECEIVERS, default="jsbsim",
                    help="receiver plant (numpy_calm / linear_calm: the receiver flies in calm "
                    "air while the hose flies in the scenario's wind)")
    ap.add_argument("-p", "--param", action="append", default=[], metavar="NAME:=VALUE",
                    help="AMPC parameter override (repeatable)")
    ap.add_argument("-s", "--scenario-param", action="append", default=[],
                    metavar="NAME:=VALUE", help="scenario override, e.g. "
                    "wind.turbulence.preset:=light (repeatable)")
    args = ap.parse_args(argv)
    scenario = load_scenario(resolve_scenario_name(args.scenario), tuple(args.scenario_param))
    params = build_params(None, args.param, scenario)
    modes = ["shipped", "clairvoyant"] if args.mode == "both" else [args.mode]
    for mode in modes:
        rows = [diagnose_seed(scenario, params, s, mode != "shipped", mode == "steady",
                              args.receiver)
                for s in range(args.first_seed, args.first_seed + args.seeds)]
        keys = list(rows[0].keys())
        print(f"--- predictor: {mode}")
        print(" ".join(f"{k:>14s}" for k in keys))
        for r in rows:
            print(" ".join(f"{r[k]:14.3f}" for k in keys))
        mean = {k: float(np.nanmean([r[k] for r in rows])) for k in keys}
        print(" ".join(f"{mean[k]:14.3f}" for k in keys), "(mean)")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
