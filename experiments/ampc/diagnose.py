"""Where the docking miss comes from: ``python -m refuel_ampc_node.diagnose --seeds 1000..1007``.

A diagnostic, never the shipped controller. With the bow wave off (the paper scenario) the
hose-drogue does not depend on the receiver before contact, so its trajectory for a seed can be
flown once without a receiver (:func:`record_drogue`) and then handed to the controller as a
*clairvoyant* predictor (:class:`ClairvoyantPredictor`: the true future drogue position and
velocity over the horizon, relative to the nominal station). The gap between the shipped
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
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker
from refuel_core.records import AircraftState, DrogueState
from refuel_core.scenario import ScenarioParams

from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.params import AmpcParams

FloatArray = npt.NDArray[np.float64]

#: Window before the first crossing over which the terminal tracking RMS is taken [s] (about
#: the last 2.5 m of closure at the default 0.8 m/s).
TERMINAL_WINDOW_S = 3.0
#: Look-ahead at which the shipped predictor's error is reported [s] (half the 2 s horizon).
PREDICTION_CHECK_S = 1.0


@dataclass(frozen=True)
class DrogueRecord:
    """Drogue trajectory flown without a receiver: times (N,) [s], NED position and velocity
    (N, 3) [m, m/s]."""

    t_s: FloatArray
    pos_ned_m: FloatArray
    vel_ned_mps: FloatArray

    def at(self, t_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Linear interpolation of position and velocity (len(t), 3) at times ``t_s``."""
        pos = np.column_stack([np.interp(t_s, self.t_s, self.pos_ned_m[:, i]) for i in range(3)])
        vel = np.column_stack([np.interp(t_s, self.t_s, self.vel_ned_mps[:, i])
                               for i in range(3)])
        return pos, vel


def record_drogue(scenario: ScenarioParams, t_end_s: float | None = None) -> DrogueRecord:
    """Fly the scenario's hose-drogue alone at its control period up to ``t_end_s`` [s]."""
    from refuel_drogue_node.drogue_sim import build_hose_drogue
    from refuel_drogue_node.hose_params import HoseDrogueParams

    hose = build_hose_drogue(scenario, HoseDrogueParams())
    s0 = hose.state()
    end = scenario.time_limit_s + 3.0 if t_end_s is None else t_end_s
    n = int(math.ceil((end - s0.t_s) / scenario.control_period_s)) + 1
    ts, ps, vs = [], [], []
    for k in range(n):
        t = s0.t_s + k * scenario.control_period_s
        st = hose.tick(t).state
        ts.append(st.t_s)
        ps.append(np.asarray(st.pos_ned_m, dtype=float))
        vs.append(np.asarray(st.vel_ned_mps, dtype=float))
    return DrogueRecord(np.array(ts), np.array(ps), np.array(vs))


class ClairvoyantPredictor:
    """The true future drogue over the horizon (diagnostic only; needs the recorded run)."""

    def __init__(self, record: DrogueRecord, controller: AmpcController) -> None:
        self.record = record
        self.controller = controller
        self.t_now_s = 0.0

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Nothing to forget."""

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """Nothing to learn."""

    def predict(self, pos_rel_m: FloatArray,
                horizon_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """True positions/velocities (H, 3) relative to p_nom, tanker frame."""
        c = self.controller
        times = self.t_now_s + np.asarray(horizon_s, dtype=float)
        pos, vel = self.record.at(times)
        p_nom = np.array([c.nominal_station_ned_m(float(t)) for t in times])
        v_nom = c.model.operating_point.v_nom_ned_mps
        track = c.params.tanker_track_rad
        return ned_to_tanker(pos - p_nom, track), ned_to_tanker(vel - v_nom, track)


class DiagnosticController(AmpcController):
    """The AMPC with a swappable predictor, logging its 1 s-ahead predictions."""

    def __init__(self, params: AmpcParams, record: DrogueRecord | None) -> None:
        super().__init__(params)
        self.clairvoyant = record is not None
        if record is not None:
            self.predictor = ClairvoyantPredictor(record, self)  # type: ignore[assignment]
        #: (time [s], predicted drogue position relative to p_nom at that time (3,) [m]).
        self.pred_log: list[tuple[float, FloatArray]] = []

    def _cycle_update(self, receiver: AircraftState, drogue: DrogueState, t: float) -> None:
        if isinstance(self.predictor, ClairvoyantPredictor):
            self.predictor.t_now_s = t
        super()._cycle_update(receiver, drogue, t)
        d_pos, _ = self._drogue_relative(drogue, t)
        # The predictors answer for the horizon dt, 2 dt, ... (Np steps): take the check step.
        step = round(PREDICTION_CHECK_S / self.params.dt_s) - 1
        pos, _ = self.predictor.predict(d_pos, self._horizon_s)
        self.pred_log.append((t + PREDICTION_CHECK_S, pos[step]))


def steady_drogue_scenario(scenario: ScenarioParams) -> ScenarioParams:
    """The same scenario without turbulence: the world the ``steady`` mode's hose flies in."""
    return replace(scenario, wind=replace(scenario.wind, turbulence_enabled=False))


#: Receiver plants of ``--receiver``: JSBSim; the NumPy model in the scenario's wind or in calm
#: air; the NumPy model's linearisation at trim (tracking_probe.LinearisedPlant) in calm air.
RECEIVERS = ("jsbsim", "numpy", "numpy_calm", "linear_calm")


def receiver_factory(kind: str) -> Any:
    """The ``run_docking(receiver_plant=...)`` factory of a ``--receiver`` name (None: JSBSim)."""
    from refuel_core.wind import CalmAir
    from refuel_sim_node.numpy_plant import NumpyPlant

    from refuel_ampc_node.tracking_probe import LinearisedPlant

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
    from refuel_evaluation.metrics import compute_metrics
    from refuel_mission.inprocess import run_docking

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
    ap = argparse.ArgumentParser(prog="python -m refuel_ampc_node.diagnose")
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
    from refuel_core.scenarios import load_scenario

    from refuel_ampc_node.evaluate_docking import build_params, resolve_scenario_name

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
