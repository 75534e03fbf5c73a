"""Drogue predictor that also reads the receiver's measured wind (``drogue_predictor:
wind_arx``), and its identification: ``python -m refuel_ampc_node.wind_predictor --out FILE``.

Why: the turbulence is a frozen field in the air mass (DESIGN §3), so the gust that swings the
hose now is the gust the receiver, metres behind, measures a few hundredths of a second later.
A predictor of the drogue from its own past alone cannot know the gust that drives it; one that
is also told the receiver's wind can. On held-out records its 1 s error drops from 0.26 / 0.49 m
(lateral / vertical, the increment-AR) to about 0.19 / 0.24 m (package README).

Model (a direct multi-step ARX, one least-squares fit per look-ahead: Ljung, *System
Identification*, 2nd ed., §7.3; direct rather than iterated because the errors of an iterated
one-step model compound over 20 steps): with d(k) the drogue's position relative to the nominal
station and w(k) the receiver's measured wind, both in the tanker frame,

    d(k+h) - d(k) = theta_h' phi(k),   h = 1..Np,
    phi(k) = [dd(k), ..., dd(k-m_d+1), dw(k), ..., dw(k-m_w+1), 1],
    dd(k) = d(k) - d(k-1),   dw(k) = w(k) - w(k-1),

fitted by ridge-regularised least squares over the three axes jointly (121 regressors for
m_d = 30, m_w = 10). Velocities over the horizon are central differences of the predicted
positions. The wind enters through its increments, so a steady wind (a crosswind, another
wake, calm air) shifts nothing: on held-out records the increments predict as well as the
absolute wind at 0.5-1 s (1 s: 0.188 / 0.236 m against 0.187 / 0.240 m) and a little worse at
2 s (0.67 / 0.75 m against 0.62 / 0.73 m). Until the history is full the predictor answers
with its fallback (the increment-AR predictor), so a cold start is no worse than the first
configuration's predictor.

Identification data: the scenario's hose-drogue flown alone (with the bow wave off it does not
depend on the receiver) on tuning seeds, with the wind sampled from the scenario's own field at
the receiver's centre of gravity on a docking-like approach (probe tip 0-10 m behind the drogue,
CG 4.8 m behind the tip: :data:`PROBE_ARM_M`), wake included, exactly what ``wind_ned_mps`` of
the receiver's state reports in flight.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from refuel_core.frames import ned_to_tanker, tanker_to_ned
from refuel_core.scenario import ScenarioParams

from refuel_ampc_node.reference import IncrementArDroguePredictor

FloatArray = npt.NDArray[np.float64]

#: Packaged coefficients (identified on tuning seeds 1100-1139 of the paper scenario).
DEFAULT_FILE = Path(__file__).with_name("predictor_data") / "drogue_wind_arx.npz"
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


@dataclass(frozen=True)
class WindArxModel:
    """Coefficients ``theta`` (n_regressors, 3 Np) (columns: h = 1..Np, axes X, Y, Z), the
    regressor sizes and the step ``dt_s`` [s]."""

    theta: FloatArray
    increments: int
    wind_samples: int
    dt_s: float

    @property
    def np_steps(self) -> int:
        """Horizon length the model predicts."""
        return int(self.theta.shape[1] // 3)

    @property
    def n_regressors(self) -> int:
        """3 m_d + 3 m_w + 1."""
        return 3 * self.increments + 3 * self.wind_samples + 1

    def save(self, path: Path, meta: dict[str, object]) -> None:
        """Write the coefficients (npz) and ``meta`` next to them (same name, .json)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, theta=self.theta, increments=self.increments,
                 wind_samples=self.wind_samples, dt_s=self.dt_s)
        path.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")

    @classmethod
    def load(cls, path: Path) -> WindArxModel:
        """Read a model written by :meth:`save`; ValueError for a broken file."""
        try:
            with np.load(path) as data:
                model = cls(np.asarray(data["theta"], dtype=float), int(data["increments"]),
                            int(data["wind_samples"]), float(data["dt_s"]))
        except (OSError, KeyError, ValueError) as exc:
            raise ValueError(f"cannot read the wind-ARX drogue model {path}: {exc}") from exc
        if model.theta.shape[0] != model.n_regressors or model.theta.shape[1] % 3:
            raise ValueError(f"{path}: theta has shape {model.theta.shape}, expected "
                             f"({model.n_regressors}, 3 Np)")
        if not np.all(np.isfinite(model.theta)):
            raise ValueError(f"{path}: theta is not finite")
        return model


def regressor(increments: Sequence[FloatArray] | FloatArray,
              wind_increments: Sequence[FloatArray] | FloatArray) -> FloatArray:
    """phi (n_regressors,) from the newest-last drogue increments (m_d, 3) and wind increments
    (m_w, 3)."""
    return np.concatenate([np.asarray(increments)[::-1].reshape(-1),
                           np.asarray(wind_increments)[::-1].reshape(-1), [1.0]])


def fit(records: Sequence[tuple[FloatArray, FloatArray]], np_steps: int, dt_s: float,
        increments: int = DEFAULT_INCREMENTS,
        wind_samples: int = DEFAULT_WIND_SAMPLES) -> WindArxModel:
    """Least-squares model from records of (positions (N, 3), winds (N, 3)), tanker frame."""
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


class WindArxDroguePredictor:
    """The controller-facing predictor (same interface as the other drogue predictors, plus
    :meth:`observe_wind`). ``fallback`` answers until the history is full."""

    def __init__(self, model: WindArxModel, dt_s: float, horizon_steps: int,
                 max_excursion_m: float, fallback: IncrementArDroguePredictor) -> None:
        if abs(model.dt_s - dt_s) > 1e-9 or model.np_steps != horizon_steps:
            raise ValueError(f"wind-ARX model is for dt {model.dt_s} s / {model.np_steps} steps,"
                             f" the controller runs {dt_s} s / {horizon_steps}")
        self.model = model
        self.dt_s = dt_s
        self.max_excursion_m = max_excursion_m
        self.fallback = fallback
        self._increments: deque[FloatArray] = deque(maxlen=model.increments)
        # One more wind sample than increments.
        self._winds: deque[FloatArray] = deque(maxlen=model.wind_samples + 1)
        self._last: FloatArray | None = None
        self.rejected = 0

    def reset(self, vel_rel_m: FloatArray) -> None:
        """Forget the history (and reset the fallback)."""
        self._increments.clear()
        self._winds.clear()
        self._last = None
        self.fallback.reset(vel_rel_m)

    def observe(self, pos_rel_m: FloatArray, vel_rel_mps: FloatArray) -> None:
        """One cycle's drogue position (3,) [m] and velocity (3,) relative to the station."""
        self.fallback.observe(pos_rel_m, vel_rel_mps)
        pos = np.asarray(pos_rel_m, dtype=float)
        if not np.all(np.isfinite(pos)):
            self.rejected += 1
            return
        if self._last is not None:
            self._increments.append(pos - self._last)
        self._last = pos.copy()

    def observe_wind(self, wind_tanker_mps: FloatArray) -> None:
        """This cycle's measured wind (3,) [m/s] in the tanker frame (non-finite: rejected)."""
        wind = np.asarray(wind_tanker_mps, dtype=float)
        if not np.all(np.isfinite(wind)):
            self.rejected += 1
            return
        self._winds.append(wind.copy())

    @property
    def ready(self) -> bool:
        """True when both histories are full."""
        return (len(self._increments) == self.model.increments
                and len(self._winds) == self.model.wind_samples + 1)

    def predict(self, pos_rel_m: FloatArray,
                horizon_s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Positions and velocities (H, 3) at ``horizon_s`` (H,) = dt, 2 dt, ... [s]."""
        if not self.ready:
            return self.fallback.predict(pos_rel_m, horizon_s)
        h = len(horizon_s)
        phi = regressor(list(self._increments), np.diff(np.array(self._winds), axis=0))
        disp = (phi @ self.model.theta).reshape(-1, 3)[:h]
        disp = np.clip(disp, -self.max_excursion_m, self.max_excursion_m)
        pos0 = np.asarray(pos_rel_m, dtype=float)
        pos = pos0 + disp
        track = np.vstack([pos0, pos])
        vel = np.empty_like(pos)
        vel[:-1] = (track[2:] - track[:-2]) / (2.0 * self.dt_s)
        vel[-1] = (track[-1] - track[-2]) / self.dt_s
        return pos, vel


def identification_record(scenario: ScenarioParams, seed: int,
                          dt_s: float) -> tuple[FloatArray, FloatArray]:
    """(positions (N, 3), winds (N, 3)) every ``dt_s``, tanker frame: the hose-drogue flown
    alone, the wind sampled at a receiver CG on the identification approach."""
    from refuel_core.wind.field import build_wind_field

    from refuel_ampc_node.diagnose import record_drogue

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


def main(argv: Sequence[str] | None = None) -> int:
    """CLI: identify on tuning seeds, print held-out errors, write the model."""
    ap = argparse.ArgumentParser(prog="python -m refuel_ampc_node.wind_predictor",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="default")
    ap.add_argument("--first-seed", type=int, default=1100)
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--test-seeds", type=int, default=8)
    ap.add_argument("--out", type=Path, default=DEFAULT_FILE)
    args = ap.parse_args(argv)
    from refuel_ampc_node.identify_drogue import refuses_evaluation_seeds

    if refuses_evaluation_seeds(args.first_seed):
        return 2
    from refuel_core.scenarios import load_scenario

    from refuel_ampc_node.params import AmpcParams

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
    model.save(args.out, {
        "scenario": args.scenario, "fit_seeds": [fit_seeds.start, fit_seeds.stop - 1],
        "test_seeds": [test_seeds.start, test_seeds.stop - 1], "heldout_rms": table,
        "increments": model.increments, "wind_samples": model.wind_samples,
        "dt_s": model.dt_s, "np_steps": model.np_steps,
        "command": "python -m refuel_ampc_node.wind_predictor " + " ".join(argv or sys.argv[1:]),
    })
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
