"""The AMPC's complementary drogue filter: the measurement passes at gain 1; a straight track is
followed exactly at any gain (the trapezoid of the measured velocity is exact for it); white
position noise is cut to sigma sqrt(alpha / (2 - alpha)) (the first-order filter's steady-state
variance); a reset starts again at the measurement; a gain outside (0, 1] is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from refuel_ampc_node.drogue_filter import DrogueFilter

DT_S = 0.02
VEL = np.array([120.0, 0.5, -0.3])


def _track(k: int) -> np.ndarray:
    return np.array([5.0, -2.0, -3000.0]) + VEL * k * DT_S


def test_gain_one_passes_the_measurement() -> None:
    f = DrogueFilter(1.0)
    for k in range(5):
        noisy = _track(k) + 0.1 * k
        assert np.array_equal(f.update(k * DT_S, noisy, VEL), noisy)


@pytest.mark.parametrize("gain", [0.02, 0.1, 0.5])
def test_a_straight_track_is_followed_exactly(gain: float) -> None:
    f = DrogueFilter(gain)
    for k in range(200):
        assert np.allclose(f.update(k * DT_S, _track(k), VEL), _track(k), atol=1e-9)


@pytest.mark.parametrize("gain", [0.05, 0.1, 0.3])
def test_white_position_noise_is_cut_as_the_filter_predicts(gain: float) -> None:
    rng = np.random.default_rng(11)
    sigma, steps = 0.02, 20_000
    f = DrogueFilter(gain)
    errors = []
    for k in range(steps):
        out = f.update(k * DT_S, _track(k) + rng.normal(scale=sigma, size=3), VEL)
        if k > 10.0 / gain:  # past the start-up transient
            errors.append(out - _track(k))
    expected = sigma * math.sqrt(gain / (2.0 - gain))
    assert np.allclose(np.array(errors).std(axis=0), expected, rtol=0.1)


def test_reset_starts_at_the_measurement_and_bad_gains_are_refused() -> None:
    f = DrogueFilter(0.1)
    f.update(0.0, _track(0), VEL)
    f.update(DT_S, _track(1) + 1.0, VEL)
    f.reset()
    assert np.array_equal(f.update(2 * DT_S, _track(2) + 1.0, VEL), _track(2) + 1.0)
    for bad in (0.0, -0.1, 1.5, math.nan):
        with pytest.raises(ValueError, match="gain"):
            DrogueFilter(bad)
