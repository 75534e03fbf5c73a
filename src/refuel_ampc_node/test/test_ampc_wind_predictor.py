"""The wind-ARX drogue predictor the shipped YAML uses: the packaged coefficients load and fit
the controller's period and horizon; the predictor answers with its fallback until both
histories are full, rejects non-finite samples, bounds its displacement; the file format
round-trips and a broken or mismatched file is refused with a clear error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from refuel_ampc_node.params import load_ampc_params
from refuel_ampc_node.reference import DroguePredictor, IncrementArDroguePredictor
from refuel_ampc_node.wind_predictor import (
    DEFAULT_FILE,
    WindArxDroguePredictor,
    WindArxModel,
    regressor,
)

DT = 0.1
NP = 20
HORIZON = DT * np.arange(1, NP + 1, dtype=float)


def _fallback() -> IncrementArDroguePredictor:
    return IncrementArDroguePredictor(np.array([[0.5]] * 3), DT, NP, 5.0,
                                      DroguePredictor(0.3, 1.0, DT))


def _model(increments: int = 2, wind_samples: int = 1, scale: float = 0.0) -> WindArxModel:
    n = 3 * increments + 3 * wind_samples + 1
    theta = np.zeros((n, 3 * NP))
    theta[-1, :] = scale  # the constant regressor: every look-ahead moves every axis by scale
    return WindArxModel(theta, increments, wind_samples, DT)


def test_packaged_model_fits_the_shipped_controller() -> None:
    p = load_ampc_params()
    assert p.drogue_predictor == "wind_arx" and p.drogue_wind_arx_file == ""
    model = WindArxModel.load(DEFAULT_FILE)
    assert (model.np_steps, model.dt_s) == (p.np_steps, p.dt_s)
    assert (model.increments, model.wind_samples) == (30, 10)
    assert model.theta.shape == (model.n_regressors, 3 * p.np_steps)


def test_falls_back_until_both_histories_are_full_then_uses_the_model() -> None:
    pred = WindArxDroguePredictor(_model(scale=0.01), DT, NP, 5.0, _fallback())
    for k in range(3):  # 3 positions give 2 increments, 2 winds give 1 wind increment
        assert not pred.ready
        pos = np.full(3, 0.1 * k)
        pred.observe(pos, np.zeros(3))
        if k >= 1:
            pred.observe_wind(np.full(3, float(k)))
    assert pred.ready
    pos_now = np.full(3, 0.2)
    p, v = pred.predict(pos_now, HORIZON)
    np.testing.assert_allclose(p, np.tile(pos_now + 0.01, (NP, 1)))
    # Velocities are differences of the predicted track (the first from the current position).
    np.testing.assert_allclose(v[0], (p[1] - pos_now) / (2 * DT))
    np.testing.assert_allclose(v[-1], np.zeros(3), atol=1e-15)


def test_non_finite_samples_are_rejected_and_the_displacement_bounded() -> None:
    pred = WindArxDroguePredictor(_model(scale=50.0), DT, NP, 2.0, _fallback())
    pred.observe(np.array([np.nan, 0.0, 0.0]), np.zeros(3))
    pred.observe_wind(np.array([0.0, np.inf, 0.0]))
    assert pred.rejected == 2 and not pred.ready
    for _ in range(3):
        pred.observe(np.zeros(3), np.zeros(3))
        pred.observe_wind(np.zeros(3))
    p, _ = pred.predict(np.zeros(3), HORIZON)
    np.testing.assert_allclose(p, np.full((NP, 3), 2.0))


def test_the_regressor_is_newest_first_with_a_constant() -> None:
    inc = np.arange(6.0).reshape(2, 3)
    winc = np.array([[10.0, 11.0, 12.0]])
    np.testing.assert_array_equal(regressor(inc, winc),
                                  [3.0, 4.0, 5.0, 0.0, 1.0, 2.0, 10.0, 11.0, 12.0, 1.0])


def test_file_round_trip_and_refusals(tmp_path: Path) -> None:
    model = _model(scale=0.3)
    path = tmp_path / "m.npz"
    model.save(path, {"seeds": [1, 2]})
    back = WindArxModel.load(path)
    np.testing.assert_array_equal(back.theta, model.theta)
    assert (back.increments, back.wind_samples, back.dt_s) == (2, 1, DT)
    assert '"seeds"' in path.with_suffix(".json").read_text()
    (tmp_path / "bad.npz").write_bytes(b"nothing")
    with pytest.raises(ValueError, match="wind-ARX"):
        WindArxModel.load(tmp_path / "bad.npz")
    np.savez(tmp_path / "shape.npz", theta=np.zeros((5, 60)), increments=2, wind_samples=1,
             dt_s=DT)
    with pytest.raises(ValueError, match="shape"):
        WindArxModel.load(tmp_path / "shape.npz")
    with pytest.raises(ValueError, match="dt"):
        WindArxDroguePredictor(model, 0.05, NP, 5.0, _fallback())
