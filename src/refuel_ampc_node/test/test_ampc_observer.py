"""Incremental disturbance observer (paper §4.1): convergence to an injected constant disturbance,
the exact first-order step response, rejection of non-finite inputs, parameter checks."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_ampc_node.observer import IncrementalDisturbanceObserver


def _random_plant(rng: np.random.Generator, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """A random discrete plant of spectral radius 0.95 (stable: the test state stays bounded)."""
    a = rng.normal(size=(n, n))
    a *= 0.95 / np.max(np.abs(np.linalg.eigvals(a)))
    b = rng.normal(size=(n, m))
    return a, b


def test_converges_to_injected_constant_disturbance() -> None:
    rng = np.random.default_rng(5)
    n, m, lam = 13, 4, 0.9
    a, b = _random_plant(rng, n, m)
    d_true = rng.normal(size=n)
    obs = IncrementalDisturbanceObserver(n, lam)
    x = rng.normal(size=n)
    steps = 200
    for k in range(1, steps + 1):
        u = rng.normal(size=m)
        x_next = a @ x + b @ u + d_true
        assert obs.update(x_next, x, u, a, b)
        # The residual is exactly d_true here, so the estimate is the first-order step response.
        np.testing.assert_allclose(obs.d_hat, (1.0 - lam**k) * d_true, rtol=1e-9, atol=1e-12)
        x = x_next
    np.testing.assert_allclose(obs.d_hat, d_true, rtol=1e-8)
    assert obs.updates == steps and obs.rejected == 0


def test_converges_with_noise_and_model_error() -> None:
    """With a slightly wrong model and measurement noise, d_hat settles near the true total
    one-step error (disturbance plus the model mismatch at the operating point)."""
    rng = np.random.default_rng(11)
    n, m, lam = 6, 2, 0.95
    a, b = _random_plant(rng, n, m)
    a_model = a + 1e-3 * rng.normal(size=(n, n))
    d_true = np.array([0.2, -0.1, 0.05, 0.0, 0.3, -0.2])
    obs = IncrementalDisturbanceObserver(n, lam)
    x = np.zeros(n)
    u = np.zeros(m)
    errors = []
    for _ in range(600):
        x_next = a @ x + b @ u + d_true
        meas_prev = x + 1e-3 * rng.normal(size=n)
        meas = x_next + 1e-3 * rng.normal(size=n)
        obs.update(meas, meas_prev, u, a_model, b)
        expected = d_true + (a - a_model) @ x
        errors.append(np.max(np.abs(obs.d_hat - expected)))
        x = x_next
    assert max(errors[-100:]) < 0.01


def test_non_finite_inputs_are_rejected_and_counted() -> None:
    rng = np.random.default_rng(2)
    n, m = 5, 2
    a, b = _random_plant(rng, n, m)
    obs = IncrementalDisturbanceObserver(n, 0.8)
    x = rng.normal(size=n)
    u = rng.normal(size=m)
    obs.update(a @ x + b @ u + 1.0, x, u, a, b)
    before = obs.d_hat
    bad_x = x.copy()
    bad_x[2] = np.nan
    bad_u = u.copy()
    bad_u[0] = np.inf
    bad_a = a.copy()
    bad_a[1, 1] = np.nan
    assert not obs.update(bad_x, x, u, a, b)
    assert not obs.update(x, bad_x, u, a, b)
    assert not obs.update(x, x, bad_u, a, b)
    assert not obs.update(x, x, u, bad_a, b)
    np.testing.assert_array_equal(obs.d_hat, before)
    assert obs.rejected == 4 and obs.updates == 1
    obs.reset()
    np.testing.assert_array_equal(obs.d_hat, np.zeros(n))
    assert obs.rejected == 0 and obs.updates == 0


@pytest.mark.parametrize("lam", [-0.1, 1.0, 1.5, float("nan")])
def test_lambda_outside_unit_interval_is_refused(lam: float) -> None:
    with pytest.raises(ValueError, match="lambda"):
        IncrementalDisturbanceObserver(3, lam)


def test_reset_checks_initial_estimate() -> None:
    obs = IncrementalDisturbanceObserver(3, 0.5)
    obs.reset([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(obs.d_hat, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        obs.reset([1.0, np.nan, 0.0])
    with pytest.raises(ValueError):
        obs.reset([1.0, 2.0])
