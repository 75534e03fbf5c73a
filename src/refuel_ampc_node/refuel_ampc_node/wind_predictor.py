"""Drogue predictor that also reads the receiver's measured wind (``drogue_predictor:
wind_arx``): the coefficient file's format (:class:`WindArxModel`) and the controller-facing
predictor (:class:`WindArxDroguePredictor`).

Why: the turbulence is a frozen field in the air mass (DESIGN §3), so the gust that swings the
hose now is the gust the receiver, metres behind, measures a few hundredths of a second later.
A predictor of the drogue from its own past alone cannot know the gust that drives it; one that
is also told the receiver's wind can. On held-out records its 1 s error drops from 0.26 / 0.49 m
(lateral / vertical, the increment-AR) to about 0.19 / 0.24 m.

Model (a direct multi-step ARX, one least-squares fit per look-ahead: Ljung, *System
Identification*, 2nd ed., §7.3; direct rather than iterated because the errors of an iterated
one-step model compound over 20 steps): with d(k) the drogue's position relative to the nominal
station and w(k) the receiver's measured wind, both in the tanker frame,

    d(k+h) - d(k) = theta_h' phi(k),   h = 1..Np,
    phi(k) = [dd(k), ..., dd(k-m_d+1), dw(k), ..., dw(k-m_w+1), 1],
    dd(k) = d(k) - d(k-1),   dw(k) = w(k) - w(k-1),

(121 regressors for m_d = 30, m_w = 10). Velocities over the horizon are central differences of
the predicted positions. The wind enters through its increments, so a steady wind (a
crosswind, another wake, calm air) shifts nothing. Until the history is full the predictor
answers with its fallback (the increment-AR predictor), so a cold start is no worse than that
predictor.

The packaged coefficients (:data:`DEFAULT_FILE`, with a ``.json`` beside it naming the seeds
and the held-out errors) were identified offline on tuning seeds 1100-1139 of the paper
scenario. The identification is a study, not part of this package:
``python -m experiments.ampc.identify_wind_arx --out DIR`` from the repository root
(``experiments/ampc/README.md``); it writes to ``DIR`` and replaces the packaged file only when
asked to (``--install``).
"""

from __future__ import annotations

import json
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from refuel_ampc_node.reference import IncrementArDroguePredictor

FloatArray = npt.NDArray[np.float64]

#: Packaged coefficients (identified on tuning seeds 1100-1139 of the paper scenario).
DEFAULT_FILE = Path(__file__).with_name("predictor_data") / "drogue_wind_arx.npz"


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
