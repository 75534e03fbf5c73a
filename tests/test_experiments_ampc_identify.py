"""The offline identification of the AMPC's drogue predictors (experiments/ampc): the
increment-AR least squares recovers a simulated process; the wind-ARX fit recovers a process
driven by the wind and agrees with the product's predictor fed the same samples; the wind-ARX
tool writes into its --out folder and never over the packaged coefficients unless asked."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.reference import DroguePredictor, IncrementArDroguePredictor
from refuel_ampc_node.wind_predictor import DEFAULT_FILE, WindArxDroguePredictor, WindArxModel

from experiments.ampc import identify_drogue, identify_wind_arx
from experiments.ampc.identify_drogue import fit_increment_ar, heldout_rms

DT = 0.1
HORIZON: npt.NDArray[np.float64] = DT * np.arange(1, 21, dtype=float)


def test_identification_recovers_the_coefficients_of_a_simulated_process() -> None:
    """Least squares on a seeded AR process of the increments recovers its coefficients and its
    held-out 1 s prediction beats holding the last position."""
    rng = np.random.default_rng(11)
    # Increments oscillating at 0.2 Hz with pole radius 0.98 (a lightly damped hose mode).
    true_b = np.array([2 * 0.98 * math.cos(2 * math.pi * 0.2 * DT), -0.98**2])
    records = []
    for _ in range(4):
        inc = np.zeros((400, 3))
        for k in range(2, 400):
            inc[k] = true_b[0] * inc[k - 1] + true_b[1] * inc[k - 2] + rng.normal(0, 0.02, 3)
        records.append(np.cumsum(inc, axis=0))
    coeffs = fit_increment_ar(records[:3], order=2)
    np.testing.assert_allclose(coeffs, np.array([true_b] * 3), atol=0.05)
    rms = heldout_rms(records[3:], coeffs, DT, len(HORIZON))
    test = records[3]
    hold_1s = np.sqrt(np.mean((test[10:] - test[:-10]) ** 2, axis=0))
    assert np.all(rms[1] < 0.5 * hold_1s)


#: Steps by which the wind's increments lead the drogue's response in the synthetic process
#: (longer than the 1 s look-ahead checked, so that the measured wind foretells it).
WIND_LEAD = 12


def _wind_driven_records(n_records: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Drogue positions (N, 3) whose increments follow a damped mode driven by the wind's
    increments WIND_LEAD steps earlier, with a little noise of their own: (positions, winds)."""
    rng = np.random.default_rng(seed)
    records = []
    for _ in range(n_records):
        wind = np.cumsum(rng.normal(0.0, 0.3, (400, 3)), axis=0)
        winc = np.diff(wind, axis=0, prepend=wind[:1])
        inc = np.zeros((400, 3))
        for k in range(WIND_LEAD, 400):
            inc[k] = 1.6 * inc[k - 1] - 0.7 * inc[k - 2] + 0.05 * winc[k - WIND_LEAD] + rng.normal(
                0.0, 0.002, 3)
        records.append((np.cumsum(inc, axis=0), wind))
    return records


def test_wind_arx_fit_uses_the_wind_and_matches_the_product_predictor() -> None:
    records = _wind_driven_records(4, seed=5)
    model = identify_wind_arx.fit(records[:3], len(HORIZON), DT, increments=4,
                                  wind_samples=WIND_LEAD)
    assert (model.np_steps, model.n_regressors) == (len(HORIZON), 3 * 4 + 3 * WIND_LEAD + 1)
    rms = identify_wind_arx.heldout_rms(model, records[3:])
    pos, wind = records[3]
    hold_1s = np.sqrt(np.mean((pos[10:] - pos[:-10]) ** 2, axis=0))
    assert np.all(rms[1] < 0.2 * hold_1s)
    # Without the wind the same fit predicts worse: the wind is what it learned from.
    calm = [(p, np.zeros_like(w)) for p, w in records]
    calm_model = identify_wind_arx.fit(calm[:3], len(HORIZON), DT, increments=4,
                                       wind_samples=WIND_LEAD)
    rms_calm = identify_wind_arx.heldout_rms(calm_model, calm[3:])
    assert np.all(rms[1] < 0.5 * rms_calm[1])
    # The controller's predictor, fed the samples one cycle at a time, predicts what the fit's
    # regressor does (the identification and the product agree on the regressor's layout).
    fallback = IncrementArDroguePredictor(np.array([[0.5]] * 3), DT, len(HORIZON), 1e6,
                                          DroguePredictor(0.3, 1.0, DT))
    pred = WindArxDroguePredictor(model, DT, len(HORIZON), 1e6, fallback)
    inc, winc = np.diff(pos, axis=0), np.diff(wind, axis=0)
    for k in range(60):
        pred.observe(pos[k], np.zeros(3))
        pred.observe_wind(wind[k])
    k = 59
    assert pred.ready
    predicted, _ = pred.predict(pos[k], HORIZON)
    phi = np.concatenate([inc[k - 4:k][::-1].reshape(-1),
                          winc[k - WIND_LEAD:k][::-1].reshape(-1), [1.0]])
    np.testing.assert_allclose(predicted, pos[k] + (phi @ model.theta).reshape(-1, 3),
                               rtol=0.0, atol=1e-12)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_the_tool_writes_into_its_out_folder_and_leaves_the_packaged_model(
    tmp_path: Path,
) -> None:
    shipped = (_digest(DEFAULT_FILE), _digest(DEFAULT_FILE.with_suffix(".json")))
    assert not identify_wind_arx.DEFAULT_OUT.is_absolute()
    out = tmp_path / "arx"
    assert identify_wind_arx.main(["--first-seed", "1100", "--seeds", "1", "--test-seeds", "1",
                                   "--out", str(out)]) == 0
    model = WindArxModel.load(out / DEFAULT_FILE.name)
    p = AmpcParams()
    assert (model.np_steps, model.dt_s) == (p.np_steps, p.dt_s)
    assert np.all(np.isfinite(model.theta))
    assert (out / DEFAULT_FILE.with_suffix(".json").name).is_file()
    assert (_digest(DEFAULT_FILE), _digest(DEFAULT_FILE.with_suffix(".json"))) == shipped


def test_install_copies_a_loadable_model_and_refuses_a_broken_one(tmp_path: Path) -> None:
    model = WindArxModel(np.zeros((3 * 2 + 3 * 1 + 1, 3 * 20)), 2, 1, DT)
    made = tmp_path / "made" / "drogue_wind_arx.npz"
    model.save(made, {"note": "test"})
    target = tmp_path / "package" / "predictor_data" / "drogue_wind_arx.npz"
    assert identify_wind_arx.install(made, target) == target
    np.testing.assert_array_equal(WindArxModel.load(target).theta, model.theta)
    assert target.with_suffix(".json").read_text() == made.with_suffix(".json").read_text()
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a model")
    with pytest.raises(ValueError, match="wind-ARX"):
        identify_wind_arx.install(broken, tmp_path / "other.npz")
    assert not (tmp_path / "other.npz").exists()


def test_the_tools_refuse_evaluation_seeds(tmp_path: Path) -> None:
    assert identify_wind_arx.main(["--first-seed", "0", "--out", str(tmp_path)]) == 2
    assert not any(tmp_path.iterdir())
    assert identify_drogue.main(["--first-seed", "49"]) == 2
