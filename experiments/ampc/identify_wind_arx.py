"""Identify the AMPC's wind-ARX drogue predictor offline:
``python -m experiments.ampc.identify_wind_arx --out DIR [--install]``.

The model and the predictor are the product's (:mod:`refuel_ampc_node.wind_predictor`); this
tool fits the coefficients. Identification data: the scenario's hose-drogue flown alone (with
the bow wave off it does not depend on the receiver) on tuning seeds, with the wind sampled from
the scenario's own field at the receiver's centre of gravity on a docking-like approach (probe
tip 0-10 m behind the drogue, CG 4.8 m behind the tip: :data:`PROBE_ARM_M`), wake included,
exactly what ``wind_ned_mps`` of the receiver's state reports in flight. The fit is ridge-
regularised least squares over the three axes jointly, one column per look-ahead and axis.

On held-out records the increments predict as well as the absolute wind at 0.5-1 s (1 s:
0.188 / 0.236 m against 0.187 / 0.240 m) and a little worse at 2 s (0.67 / 0.75 m against
0.62 / 0.73 m).

Writes ``drogue_wind_arx.npz`` and ``drogue_wind_arx.json`` (seeds, held-out errors, command)
into ``--out`` (default ``ampc_wind_arx/``). The packaged coefficients the controller loads
(:data:`refuel_ampc_node.wind_predictor.DEFAULT_FILE`) are replaced only with ``--install``,
or by copying the two files there by hand.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.wind_predictor import DEFAULT_FILE, WindArxModel, regressor
from refuel_core.frames import ned_to_tanker, tanker_to_ned
from refuel_core.scenario import ScenarioParams
from refuel_core.scenarios import load_scenario
from refuel_core.wind.field import build_wind_field

from experiments.ampc.drogue_record import record_drogue
from experiments.ampc.seeds import refuses_evaluation_seeds

FloatArray = npt.NDArray[np.float64]

#: Drogue increments and wind samples in the regressor.
DEFAULT_INCREMENTS = 30
DEFAULT_WIND_SAMPLES = 10
#: Ridge weight relative to the mean diagonal of the normal matrix.
RIDGE = 1e-6
#: Probe tip ahead of the CG along the body axis [m] (refuel_sim_node.aircraft_params Geometry).
PROBE_ARM_M = 4.8
#: The identification approach: tip distance behind the drogue swings over [0, 2 A] [m] with
#: period PERIOD_S [s] (a docking phase covers 10 m to 0).
APPROACH_HALF_RANGE_M = 5.0
APPROACH_PERIOD_S = 40.0
#: Record start skipped while the hose settles [s].
SETTLE_S = 2.0
#: Look-ahead times of the held-out report [s].
CHECK_HORIZONS_S = (0.5, 1.0, 2.0)
#: Default output folder (relative to the working directory).
DEFAULT_OUT = Path("ampc_wind_arx")


def fit(records: Sequence[tuple[FloatArray, FloatArray]], np_steps: int, dt_s: float,
        increments: int = DEFAULT_INCREMENTS,
        wind_samples: int = DEFAULT_WIND_SAMPLES) -> WindArxModel:
    """Least-squares model from records of (positions (N, 3) [m], winds (N, 3) [m/s]), tanker
    frame, sampled every ``dt_s`` [s]; ``np_steps`` look-aheads."""
    rows, targets = [], []
    lag = max(increments, wind_samples)
    for pos, wind in records:
        inc = np.diff(pos, axis=0)  # inc[k-1] = d(k) - d(k-1)
        winc = np.diff(wind, axis=0)
        for k in range(lag, len(pos) - np_steps):
            rows.append(regressor(inc[k - increments:k], winc[k - wind_samples:k]))
            targets.append((pos[k + 1:k + 1 + np_steps] - pos[k]).reshape(-1))
    phi = np.array(rows)
    y = np.array(targets)
    normal = phi.T @ phi
    normal += RIDGE * float(np.mean(np.diag(normal))) * np.eye(normal.shape[0])
    theta = np.linalg.solve(normal, phi.T @ y)
    return WindArxModel(theta, increments, wind_samples, dt_s)


def identification_record(scenario: ScenarioParams, seed: int,
                          dt_s: float) -> tuple[FloatArray, FloatArray]:
    """(positions (N, 3) [m], winds (N, 3) [m/s]) every ``dt_s`` [s], tanker frame: the
    hose-drogue flown alone, the wind sampled at a receiver CG on the identification approach."""
    seeded = scenario.with_seed(seed)
    rec = record_drogue(seeded)
    field = build_wind_field(seeded.wind, seeded.tanker())
    stride = max(1, round(dt_s / seeded.control_period_s))
    t = rec.t_s[::stride]
    pos = rec.pos_ned_m[::stride]
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi)
    behind = (APPROACH_HALF_RANGE_M * (1.0 + np.cos(2.0 * math.pi * t / APPROACH_PERIOD_S
                                                     + phase)) + PROBE_ARM_M)
    offsets = np.column_stack([-behind, np.zeros_like(behind), np.zeros_like(behind)])
    cg = pos + tanker_to_ned(offsets, seeded.tanker_track_rad)
    wind = np.array([field.velocity_ned_mps(cg[i:i + 1], float(t[i]))[0]
                     for i in range(len(t))])
    v_mean = (pos[-1] - pos[0]) / (t[-1] - t[0])
    rel = pos - pos[0] - np.outer(t - t[0], v_mean)
    keep = t - t[0] >= SETTLE_S
    track = seeded.tanker_track_rad
    return ned_to_tanker(rel[keep], track), ned_to_tanker(wind[keep], track)


def heldout_rms(model: WindArxModel, records: Sequence[tuple[FloatArray, FloatArray]],
                ) -> FloatArray:
    """RMS error (len(CHECK_HORIZONS_S), 3) [m] of the model on held-out records."""
    steps = [round(h / model.dt_s) - 1 for h in CHECK_HORIZONS_S]
    lag = max(model.increments, model.wind_samples)
    errs = []
    for pos, wind in records:
        inc = np.diff(pos, axis=0)
        winc = np.diff(wind, axis=0)
        for k in range(lag, len(pos) - model.np_steps):
            phi = regressor(inc[k - model.increments:k], winc[k - model.wind_samples:k])
            disp = (phi @ model.theta).reshape(-1, 3)
            errs.append([disp[s] - (pos[k + 1 + s] - pos[k]) for s in steps])
    return np.asarray(np.sqrt(np.mean(np.square(np.array(errs)), axis=0)))


def install(model_file: Path, target: Path = DEFAULT_FILE) -> Path:
    """Copy ``model_file`` (.npz) and its .json beside it over the packaged coefficients
    ``target``, after checking that the model loads; returns ``target``."""
    WindArxModel.load(model_file)
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(model_file, target)
    shutil.copyfile(model_file.with_suffix(".json"), target.with_suffix(".json"))
    return target


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: identify on tuning seeds, print held-out errors, write the model into ``--out``
    (and over the packaged one with ``--install``)."""
    ap = argparse.ArgumentParser(prog="python -m experiments.ampc.identify_wind_arx",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--first-seed", type=int, default=1100)
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--test-seeds", type=int, default=8)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT,
                    help="folder for drogue_wind_arx.npz/.json (default: %(default)s)")
    ap.add_argument("--install", action="store_true",
                    help="also copy the result over the packaged coefficients "
                    "(refuel_ampc_node/predictor_data/drogue_wind_arx.*)")
    args = ap.parse_args(argv)
    if refuses_evaluation_seeds(args.first_seed):
        return 2
    scenario = load_scenario(args.scenario)
    p = AmpcParams()
    fit_seeds = range(args.first_seed, args.first_seed + args.seeds)
    test_seeds = range(fit_seeds.stop, fit_seeds.stop + args.test_seeds)
    fit_recs = [identification_record(scenario, s, p.dt_s) for s in fit_seeds]
    test_recs = [identification_record(scenario, s, p.dt_s) for s in test_seeds]
    model = fit(fit_recs, p.np_steps, p.dt_s)
    rms = heldout_rms(model, test_recs)
    table = {f"{h:.1f}s": {"x_m": float(r[0]), "y_m": float(r[1]), "z_m": float(r[2])}
             for h, r in zip(CHECK_HORIZONS_S, rms, strict=True)}
    for h, r in zip(CHECK_HORIZONS_S, rms, strict=True):
        print(f"held-out RMS at {h:.1f} s: X {r[0]:.3f}  Y {r[1]:.3f}  Z {r[2]:.3f} m")
    out_file = args.out / DEFAULT_FILE.name
    model.save(out_file, {
        "scenario": args.scenario, "fit_seeds": [fit_seeds.start, fit_seeds.stop - 1],
        "test_seeds": [test_seeds.start, test_seeds.stop - 1], "heldout_rms": table,
        "increments": model.increments, "wind_samples": model.wind_samples,
        "dt_s": model.dt_s, "np_steps": model.np_steps,
        "command": "python -m experiments.ampc.identify_wind_arx "
                   + " ".join(sys.argv[1:] if argv is None else argv),
    })
    print(f"wrote {out_file} and {out_file.with_suffix('.json').name} beside it")
    if args.install:
        print(f"installed as the packaged predictor: {install(out_file)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
