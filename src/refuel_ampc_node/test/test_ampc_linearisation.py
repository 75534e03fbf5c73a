"""The AMPC prediction model: analytic/complex-step Jacobians against finite differences,
discretisation formulas against closed forms, coordinates round trip, and the measured
Euler-versus-ZOH prediction accuracy against the nonlinear model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from refuel_ampc_node.linear_model import (
    Discretisation,
    InputHold,
    discretise,
    expm_small,
    expm_small_many,
    finite_difference_jacobians,
)
from refuel_ampc_node.prediction_model import IDX_TIP, DockingPredictionModel, wrap_pi

#: Scales of random error-state deviations: velocities [m/s], rates [rad/s], angles [rad],
#: thrust fraction, tip offsets [m] - a docking-sized neighbourhood of trim.
STATE_SCALE = np.array([1.0, 1.0, 1.0, 0.05, 0.05, 0.05, 0.1, 0.05, 0.1, 0.05, 5.0, 1.0, 1.0])
INPUT_SCALE = np.array([0.03, 0.03, 0.03, 0.05])


@pytest.fixture(scope="module")
def model() -> DockingPredictionModel:
    return DockingPredictionModel(dt_s=0.1, tanker_track_rad=0.4)


def test_error_state_jacobians_match_finite_differences(model: DockingPredictionModel) -> None:
    """The Jacobians used every cycle (plant complex step + this package's chain rule) against
    central differences of the nonlinear error dynamics, at random states, inputs and winds."""
    rng = np.random.default_rng(7)
    p_nom = np.array([300.0, -20.0, -6000.0])
    for _ in range(12):
        x_err = rng.normal(size=13) * STATE_SCALE
        u_dev = rng.normal(size=4) * INPUT_SCALE
        wind = rng.normal(size=3) * 3.0
        x_plant = model.plant_state(x_err, p_nom)
        a_c, b_c, f = model.continuous_jacobians(x_plant, model.input_absolute(u_dev), wind)

        def dyn(x: np.ndarray, u: np.ndarray, wind: np.ndarray = wind) -> np.ndarray:
            return model.continuous_dynamics(x, u, wind, p_nom)

        a_fd, b_fd = finite_difference_jacobians(dyn, x_err, u_dev)
        scale_a = np.maximum(1.0, np.abs(a_fd))
        assert np.max(np.abs(a_c - a_fd) / scale_a) < 1e-6
        assert np.max(np.abs(b_c - b_fd) / np.maximum(1.0, np.abs(b_fd))) < 1e-6
        np.testing.assert_allclose(f, dyn(x_err, u_dev), atol=1e-10)


def test_error_state_round_trip_and_trim(model: DockingPredictionModel) -> None:
    rng = np.random.default_rng(3)
    p_nom = np.array([10.0, 5.0, -6000.0])
    for _ in range(10):
        x_err = rng.normal(size=13) * STATE_SCALE
        np.testing.assert_allclose(model.error_state(model.plant_state(x_err, p_nom), p_nom),
                                   x_err, atol=1e-9)
    # Trim in calm air is an equilibrium of the error dynamics (tip rows: V_nom cancels).
    f0 = model.continuous_dynamics(np.zeros(13), np.zeros(4), np.zeros(3), p_nom)
    assert np.max(np.abs(f0)) < 1e-8
    # The tip output rows of C are the tip-velocity Jacobian: C[3:6] x = e_dot to first order.
    lin = model.trim_model()
    x_small = rng.normal(size=13) * STATE_SCALE * 1e-4
    e_dot = model.continuous_dynamics(x_small, np.zeros(4), np.zeros(3), p_nom)[IDX_TIP]
    np.testing.assert_allclose(lin.c[3:6] @ x_small, e_dot, rtol=1e-3, atol=1e-9)


def test_wrap_pi() -> None:
    for a, expected in ((0.1, 0.1), (math.pi, math.pi), (-math.pi, math.pi),
                        (3 * math.pi / 2, -math.pi / 2), (-7.0, -7.0 + 2 * math.pi)):
        assert wrap_pi(a) == pytest.approx(expected)


def test_discretisation_formulas_scalar() -> None:
    """Scalar system x' = a x + b u: the three discrete forms against their closed forms."""
    a, b, dt = -1.7, 0.8, 0.1
    ac, bc = np.array([[a]]), np.array([[b]])
    ad, bd, bdelta, _ = discretise(ac, bc, dt, Discretisation.EULER)
    assert ad[0, 0] == pytest.approx(1 + a * dt) and bd[0, 0] == pytest.approx(b * dt)
    assert bdelta[0, 0] == 0.0
    _, _, bdelta_e, _ = discretise(ac, bc, dt, Discretisation.EULER, InputHold.RAMP)
    assert bdelta_e[0, 0] == pytest.approx(-0.5 * b * dt)
    ad, bd, bdelta, _ = discretise(ac, bc, dt, Discretisation.ZOH)
    e = math.exp(a * dt)
    assert ad[0, 0] == pytest.approx(e, rel=1e-12)
    assert bd[0, 0] == pytest.approx((e - 1) / a * b, rel=1e-12)
    assert bdelta[0, 0] == 0.0
    # Ramp u(t) = u0 + du t/dt: x(dt) = e x0 + gamma0 u0 + gamma1 du with
    # gamma1 = b/dt * int_0^dt e^{a (dt - s)} s ds = b/dt * (e - 1 - a dt) / a^2.
    _, bd, bdelta, w = discretise(ac, bc, dt, Discretisation.ZOH, InputHold.RAMP, np.array([0.3]))
    gamma1 = b / dt * (e - 1 - a * dt) / a**2
    assert bd[0, 0] + bdelta[0, 0] == pytest.approx(gamma1, rel=1e-10)
    # A held constant term c integrates like a held input: w = (e - 1) / a * c.
    assert w[0] == pytest.approx((e - 1) / a * 0.3, rel=1e-12)
    _, _, _, w_euler = discretise(ac, bc, dt, Discretisation.EULER, offset=np.array([0.3]))
    assert w_euler[0] == pytest.approx(0.3 * dt)


def test_expm_small_matches_scipy() -> None:
    rng = np.random.default_rng(12)
    for scale in (1e-3, 0.1, 1.0, 12.0, 40.0):
        m = rng.normal(size=(21, 21)) * scale / 21**0.5
        ref = scipy.linalg.expm(m)
        np.testing.assert_allclose(expm_small(m), ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_array_equal(expm_small(np.zeros((3, 3))), np.eye(3))


def test_finite_difference_helper_on_a_known_function() -> None:
    def f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        return np.array([x[1], -9.81 * math.sin(x[0]) + u[0] * x[1]])

    x, u = np.array([0.3, -0.2]), np.array([0.5])
    a, b = finite_difference_jacobians(f, x, u)
    np.testing.assert_allclose(a, [[0.0, 1.0], [-9.81 * math.cos(0.3), 0.5]], atol=1e-8)
    np.testing.assert_allclose(b, [[0.0], [-0.2]], atol=1e-9)


def _prediction_error(disc: Discretisation, dt: float, seed: int) -> float:
    """Median tip-position error [m] after Np = 20 steps of the linear model against RK4 of the
    nonlinear model, for random docking-sized states and ramped increments (affine model, so
    that the linearisation is exact at the start and only the discretisation differs)."""
    model = DockingPredictionModel(dt_s=dt, discretisation=disc, hold=InputHold.RAMP,
                                   affine=True)
    op = model.operating_point
    rng = np.random.default_rng(seed)
    p_nom = np.array([0.0, 0.0, -6000.0])
    errors = []
    for _ in range(8):
        x_err = np.concatenate([rng.normal(size=10) * STATE_SCALE[:10] * 0.3,
                                rng.normal(size=3)])
        x = model.plant_state(x_err, p_nom)
        u0 = op.u_trim + rng.normal(size=4) * INPUT_SCALE * 0.3
        lin = model.linearise(x, x_err, u0, np.zeros(3))
        du = rng.uniform(-1, 1, size=(20, 4)) * np.array([0.01, 0.01, 0.01, 0.004])
        du[5:] = 0.0
        xl, u_dev, u_abs = x_err.copy(), model.input_deviation(u0), u0.copy()
        substeps = 10
        for k in range(20):
            for j in range(substeps):
                x = model.plant.step_rk4(x, u_abs + (j + 0.5) / substeps * du[k], dt / substeps)
            xl = lin.one_step(xl, u_dev + du[k], du[k])
            u_dev, u_abs = u_dev + du[k], u_abs + du[k]
        truth = model.error_state(x, p_nom + op.v_nom_ned_mps * 20 * dt)
        errors.append(float(np.linalg.norm(truth[IDX_TIP] - xl[IDX_TIP])))
    return float(np.median(errors))


def test_zoh_predicts_better_than_euler() -> None:
    """The measurement behind the default: at dt = 0.1 s over the 2 s horizon the forward-Euler
    model's lightly damped Dutch roll (|1 + dt lambda| = 1.007 > 1) and short-period phase
    errors make its tip prediction about 2-3 times worse than ZOH's (measured: 0.26-0.34 m
    against 0.12-0.13 m median after 2 s)."""
    euler = _prediction_error(Discretisation.EULER, 0.1, seed=4)
    zoh = _prediction_error(Discretisation.ZOH, 0.1, seed=4)
    assert zoh < 0.6 * euler
    assert zoh < 0.2


def test_expm_of_a_stack_equals_one_call_per_matrix() -> None:
    """Each matrix of a stack keeps its own squarings: the values equal separate calls exactly
    even when the norms (and so the squarings) differ across the stack."""
    rng = np.random.default_rng(11)
    stack = rng.normal(size=(6, 9, 9)) * np.array([0.01, 0.3, 1.0, 3.0, 10.0, 0.0])[:, None, None]
    many = expm_small_many(stack)
    for k in range(len(stack)):
        np.testing.assert_array_equal(many[k], expm_small(stack[k]))
        np.testing.assert_allclose(many[k], scipy.linalg.expm(stack[k]), rtol=1e-10,
                                   atol=1e-12 * np.abs(many[k]).max())


@pytest.mark.parametrize("discretisation", [Discretisation.EULER, Discretisation.ZOH])
def test_batched_linearisation_equals_one_point_at_a_time(
        discretisation: Discretisation) -> None:
    """linearise_many at seven scattered operating points gives the models of seven separate
    linearise calls (the controller's successive linearisation relies on it)."""
    rng = np.random.default_rng(5)
    model = DockingPredictionModel(dt_s=0.1, discretisation=discretisation, affine=True,
                                   hold=InputHold.RAMP)
    op = model.operating_point
    p_nom = op.x_trim[6:9] + np.array([-10.0, 0.5, 0.3])
    x_err = rng.normal(size=(7, 13)) * np.array(
        [1, 1, 1, .05, .05, .05, .1, .05, .1, .02, 3, 1, 1])
    x_plant = np.array([model.plant_state(x, p_nom) for x in x_err])
    u_abs = op.u_trim + rng.normal(size=(7, 4)) * np.array([0.05, 0.05, 0.05, 0.1])
    wind = np.array([1.0, -2.0, 0.5])
    x_plant[3, 0] = math.nan  # one poisoned point: flagged alone, the others unaffected
    with np.errstate(invalid="ignore"):
        batch = model.linearise_many(x_plant, x_err, u_abs, wind)
    assert len(batch) == 7
    models = [batch.model(k) for k in range(len(batch))]
    assert batch.finite().tolist() == [m.is_finite() for m in models]
    assert batch.finite().tolist() == [True, True, True, False, True, True, True]
    for k, batched in enumerate(models):
        if k == 3:
            continue
        single = model.linearise(x_plant[k], x_err[k], u_abs[k], wind)
        for name in ("a", "b", "c", "w", "b_delta", "y_offset"):
            np.testing.assert_allclose(getattr(batched, name), getattr(single, name),
                                       rtol=1e-12, atol=1e-14, err_msg=name)


def test_plant_linearize_many_equals_linearize_and_rejects_bad_shapes() -> None:
    """The plant's batched complex-step Jacobians equal one call per point (5 points at once)."""
    model = DockingPredictionModel(dt_s=0.1)
    plant = model.plant
    rng = np.random.default_rng(9)
    op = model.operating_point
    x = op.x_trim + rng.normal(size=(5, 13)) * np.r_[np.ones(3), 0.05 * np.ones(3), np.ones(3),
                                                     0.05 * np.ones(3), 50.0]
    u = op.u_trim + rng.normal(size=(5, 4)) * 0.03
    wind = np.array([2.0, -1.0, 0.5])
    xdot, a, b = plant.linearize_many(x, u, wind)
    for k in range(5):
        single = plant.linearize(x[k], u[k], wind)
        np.testing.assert_array_equal(xdot[k], single.xdot)
        np.testing.assert_array_equal(a[k], single.a)
        np.testing.assert_array_equal(b[k], single.b)
    with pytest.raises(ValueError, match=r"\(k, 13\)"):
        plant.linearize_many(x[0], u[0], wind)
    with pytest.raises(ValueError, match=r"\(k, 13\)"):
        plant.linearize_many(x, u[:3], wind)
