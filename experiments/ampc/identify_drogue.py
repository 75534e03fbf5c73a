"""Identify the increment-AR drogue predictor offline:
``python -m experiments.ampc.identify_drogue --first-seed 1000 --seeds 8 --order 7``.

Flies the scenario's hose-drogue alone (:func:`experiments.ampc.drogue_record.record_drogue`;
with the bow wave off it does not depend on the receiver) for each *tuning* seed (>= 1000;
seeds 0-49 are the evaluation's), samples the drogue once per MPC cycle in the tanker frame,
and fits Delta d(k+1) = sum_j b_j Delta d(k+1-j) per axis by linear least squares (Ljung,
*System Identification*, 2nd ed., §7.3, the ARX least-squares estimate). Prints the YAML lines
for ``src/refuel_ampc_node/config/ampc_node.yaml`` (nothing is written: pasting them there is a
manual step) and the held-out RMS prediction error at 0.5 / 1 / 2 s on ``--test-seeds``
further seeds.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.reference import DroguePredictor, IncrementArDroguePredictor
from refuel_core.frames import ned_to_tanker
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario

from experiments.ampc.drogue_record import record_drogue
from experiments.ampc.seeds import MIN_TUNING_SEED, refuses_evaluation_seeds

FloatArray = npt.NDArray[np.float64]

#: Samples skipped at the start of each record [s]: the hose settles from its initial shape.
SETTLE_S = 2.0
#: Look-ahead times at which the held-out error is reported [s].
CHECK_HORIZONS_S = (0.5, 1.0, 2.0)
#: Excursion bound used while scoring: large enough never to reject a prediction [m].
UNBOUNDED_EXCURSION_M = 1e6


def sampled_positions(scenario: ScenarioParams, seed: int, dt_s: float) -> FloatArray:
    """Drogue positions (N, 3) [m] in the tanker frame, every ``dt_s``, relative to its start
    moving at the mean velocity (the controller's nominal station up to a constant)."""
    rec = record_drogue(scenario.with_seed(seed))
    stride = max(1, round(dt_s / scenario.control_period_s))
    t = rec.t_s[::stride]
    pos = rec.pos_ned_m[::stride]
    v_mean = (rec.pos_ned_m[-1] - rec.pos_ned_m[0]) / (rec.t_s[-1] - rec.t_s[0])
    rel = pos - pos[0] - np.outer(t - t[0], v_mean)
    keep = t - t[0] >= SETTLE_S
    return ned_to_tanker(rel[keep], scenario.tanker_track_rad)


def fit_increment_ar(records: Sequence[FloatArray], order: int) -> FloatArray:
    """Least-squares increment-AR coefficients (3, order) from position records (N_i, 3)."""
    coeffs = np.zeros((3, order))
    for axis in range(3):
        rows, targets = [], []
        for rec in records:
            inc = np.diff(rec[:, axis])
            for k in range(order - 1, len(inc) - 1):
                rows.append(inc[k - order + 1:k + 1][::-1])
                targets.append(inc[k + 1])
        coeffs[axis] = np.linalg.lstsq(np.array(rows), np.array(targets), rcond=None)[0]
    return coeffs


def heldout_rms(records: Sequence[FloatArray], coeffs: FloatArray, dt_s: float,
                np_steps: int) -> FloatArray:
    """RMS prediction error (len(CHECK_HORIZONS_S), 3) [m] of the predictor on ``records``."""
    horizon: FloatArray = dt_s * np.arange(1, np_steps + 1, dtype=float)
    steps = [round(h / dt_s) - 1 for h in CHECK_HORIZONS_S]
    errs: list[FloatArray] = []
    for rec in records:
        pred = IncrementArDroguePredictor(coeffs, dt_s, np_steps, UNBOUNDED_EXCURSION_M,
                                          DroguePredictor(1.0, 1.0, dt_s))
        for k in range(len(rec) - np_steps):
            pred.observe(rec[k], np.zeros(3))
            if k < coeffs.shape[1] + 1:
                continue
            pos, _ = pred.predict(rec[k], horizon)
            errs.append(np.array([pos[s] - rec[k + 1 + s] for s in steps]))
    return np.sqrt(np.mean(np.square(np.array(errs)), axis=0))


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: fit on tuning seeds, print YAML lines and the held-out errors."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.identify_drogue")
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--first-seed", type=int, default=MIN_TUNING_SEED)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--test-seeds", type=int, default=8)
    ap.add_argument("--order", type=int, default=7)
    args = ap.parse_args(argv)
    if refuses_evaluation_seeds(args.first_seed):
        return 2
    scenario = load_scenario(args.scenario)
    p = AmpcParams()
    fit = [sampled_positions(scenario, s, p.dt_s)
           for s in range(args.first_seed, args.first_seed + args.seeds)]
    test = [sampled_positions(scenario, s, p.dt_s)
            for s in range(args.first_seed + args.seeds,
                           args.first_seed + args.seeds + args.test_seeds)]
    coeffs = fit_increment_ar(fit, args.order)
    for axis, name in enumerate("xyz"):
        values = ", ".join(f"{c:.5f}" for c in coeffs[axis])
        print(f"    drogue_increment_ar_{name}: [{values}]")
    rms = heldout_rms(test, coeffs, p.dt_s, p.np_steps)
    for h, row in zip(CHECK_HORIZONS_S, rms, strict=True):
        print(f"# held-out RMS at {h:.1f} s: X {row[0]:.3f}  Y {row[1]:.3f}  Z {row[2]:.3f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
