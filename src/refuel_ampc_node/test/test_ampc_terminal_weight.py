"""The optional terminal weight of the AMPC (``terminal_cost``): the increment-LQ cost-to-go.

* The weight plus the last stage's weight solves the Riccati equation of the velocity-form system
  (residual check); the weight is symmetric positive semidefinite.
* The condensed cost with the terminal term equals the cost summed along an explicit simulation
  of the linear model (outputs, increments and the weighted terminal state), for random plans.
* With Nc = Np and no constraints active, the first increment of the MPC with the terminal weight
  equals the infinite-horizon LQR increment for the same weights (the terminal weight makes the
  finite horizon exact: Rawlings, Mayne and Diehl 2017, §2.5).
* Bad weights are refused at construction.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.linear_model import increment_lqr_terminal_weight
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.qp import CondensedQpBuilder

#: Seeds of the random plans and models in this file.
RNG_SEED = 20261215


def _normal(rng: np.random.Generator, *shape: int) -> np.ndarray:
    """Standard normal array of ``shape``."""
    return np.asarray(rng.standard_normal(shape), dtype=float)


def _random_system(rng: np.random.Generator, n: int = 4, m: int = 2) -> tuple[np.ndarray, ...]:
    """A stable-ish random discrete system (A (n,n), B (n,m), C = I)."""
    a = 0.9 * np.eye(n) + 0.05 * _normal(rng, n, n)
    b = 0.1 * _normal(rng, n, m)
    return a, b, np.eye(n)


def test_weight_solves_the_velocity_form_riccati_equation() -> None:
    rng = np.random.default_rng(RNG_SEED)
    a, b, _ = _random_system(rng)
    n, m = b.shape
    q = np.diag(rng.uniform(0.5, 2.0, n))
    r = np.diag(rng.uniform(0.1, 1.0, m))
    tail = increment_lqr_terminal_weight(a, b, q, r)
    assert tail is not None
    q_aug = scipy.linalg.block_diag(q, np.zeros((m, m)))
    p = tail + q_aug
    a_aug = np.block([[a, b], [np.zeros((m, n)), np.eye(m)]])
    b_aug = np.vstack([b, np.eye(m)])
    gain_term = a_aug.T @ p @ b_aug @ np.linalg.solve(r + b_aug.T @ p @ b_aug, b_aug.T @ p @ a_aug)
    residual = a_aug.T @ p @ a_aug - p - gain_term + q_aug
    assert np.max(np.abs(residual)) < 1e-8 * np.max(np.abs(p))
    assert np.allclose(tail, tail.T)
    assert np.min(np.linalg.eigvalsh(tail)) > -1e-9 * np.max(np.abs(p))


def test_condensed_cost_with_terminal_term_matches_explicit_simulation() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    a, b, c = _random_system(rng)
    n, m = b.shape
    np_steps, nc_steps = 8, 3
    q_diag = rng.uniform(0.5, 2.0, n)
    r_diag = rng.uniform(0.1, 1.0, m)
    builder = CondensedQpBuilder(np_steps=np_steps, nc_steps=nc_steps, q_diag=q_diag,
                                 r_diag=r_diag, u_min=-np.ones(m), u_max=np.ones(m),
                                 du_max=0.5 * np.ones(m))
    pf = increment_lqr_terminal_weight(a, b, np.diag(q_diag), np.diag(r_diag))
    assert pf is not None
    builder.set_terminal_weight(pf)
    b_delta = -0.5 * b  # a ramped input, as the controller's first-order hold
    for _ in range(20):
        x0 = _normal(rng, n)
        u_prev = 0.3 * _normal(rng, m)
        w = 0.05 * _normal(rng, n)
        y_ref = _normal(rng, np_steps, n)
        x_terminal = _normal(rng, n)
        built = builder.build(a, b, c, w, x0, u_prev, y_ref, b_delta, None, x_terminal)
        assert built.problem is not None
        du = 0.2 * _normal(rng, nc_steps * m)
        # Explicit simulation of x(k+1) = A x + B u + B_delta du + w, u held after Nc.
        x, u, cost = x0.copy(), u_prev.copy(), 0.0
        for i in range(np_steps):
            d = du[i * m:(i + 1) * m] if i < nc_steps else np.zeros(m)
            u = u + d
            x = a @ x + b @ u + b_delta @ d + w
            e = c @ x - y_ref[i]
            cost += float(e @ (q_diag * e)) + float(d @ (r_diag * d))
        xi = np.concatenate([x - x_terminal, u])
        cost += float(xi @ pf @ xi)
        assert built.problem.cost(du) == pytest.approx(cost, rel=1e-10)


def test_unconstrained_first_increment_equals_the_lqr_increment() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    a, b, c = _random_system(rng)
    n, m = b.shape
    np_steps = 6
    q_diag = rng.uniform(0.5, 2.0, n)
    r_diag = rng.uniform(0.1, 1.0, m)
    big = 1e6  # limits that never bind
    builder = CondensedQpBuilder(np_steps=np_steps, nc_steps=np_steps, q_diag=q_diag,
                                 r_diag=r_diag, u_min=-big * np.ones(m),
                                 u_max=big * np.ones(m), du_max=big * np.ones(m))
    pf = increment_lqr_terminal_weight(a, b, np.diag(q_diag), np.diag(r_diag))
    assert pf is not None
    builder.set_terminal_weight(pf)
    a_aug = np.block([[a, b], [np.zeros((m, n)), np.eye(m)]])
    b_aug = np.vstack([b, np.eye(m)])
    r = np.diag(r_diag)
    p_full = pf + scipy.linalg.block_diag(np.diag(q_diag), np.zeros((m, m)))
    k_aug = np.linalg.solve(r + b_aug.T @ p_full @ b_aug, b_aug.T @ p_full @ a_aug)
    for _ in range(5):
        x0 = _normal(rng, n)
        u_prev = _normal(rng, m)
        built = builder.build(a, b, c, np.zeros(n), x0, u_prev, np.zeros((np_steps, n)))
        assert built.problem is not None
        du = np.linalg.solve(built.problem.p, -built.problem.q)
        assert np.allclose(du[:m], -k_aug @ np.concatenate([x0, u_prev]), atol=1e-8)


def test_bad_terminal_weights_are_refused() -> None:
    builder = CondensedQpBuilder(np_steps=4, nc_steps=2, q_diag=np.ones(3), r_diag=np.ones(1),
                                 u_min=[-1.0], u_max=[1.0], du_max=[0.5])
    with pytest.raises(ValueError, match="square"):
        builder.set_terminal_weight(np.ones((4, 3)))
    with pytest.raises(ValueError, match="symmetric"):
        builder.set_terminal_weight(np.array([[1.0, 2.0], [0.0, 1.0]]))
    bad = np.eye(4)
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="finite"):
        builder.set_terminal_weight(bad)
    builder.set_terminal_weight(None)
    assert builder.terminal_weight is None


def test_controller_builds_its_terminal_weight_on_the_trim_model() -> None:
    ctrl = AmpcController(AmpcParams(terminal_cost=True))
    pf = ctrl.builder.terminal_weight
    assert pf is not None and pf.shape == (13 + 4, 13 + 4)
    assert np.min(np.linalg.eigvalsh(pf)) > -1e-9 * np.max(np.abs(pf))
    assert AmpcController(AmpcParams()).builder.terminal_weight is None
