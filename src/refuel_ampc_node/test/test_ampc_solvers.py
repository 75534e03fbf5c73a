"""Clarabel (persistent, updated each cycle) against DAQP and OSQP at tight tolerance on the same
condensed MPC problems, plus the failure-as-value behaviour of the backends."""

from __future__ import annotations

import numpy as np
import pytest
from refuel_ampc_node.qp import CondensedQpBuilder, QpProblem
from refuel_ampc_node.solvers import (
    ClarabelBackend,
    QpsolversBackend,
    SolveStatus,
    make_backend,
)

NP_STEPS, NC_STEPS, NU, NY, N = 20, 5, 4, 6, 13
DU_MAX = np.array([0.1, 0.1, 0.1, 0.05])
U_MAX = np.array([0.4, 0.4, 0.4, 0.6])
U_MIN = np.array([-0.4, -0.4, -0.4, -0.4])
#: Agreement required between solvers: 1e-3 of the smallest rate step (du_max = 0.05).
AGREEMENT_TOL = 5e-5
#: Agreement on the (ill-conditioned) docking-model QPs [rad]; see the test's docstring.
DOCKING_AGREEMENT_TOL_RAD = 2e-5


def _builder() -> CondensedQpBuilder:
    return CondensedQpBuilder(
        np_steps=NP_STEPS, nc_steps=NC_STEPS, q_diag=[1.0, 4.0, 4.0, 0.5, 1.0, 1.0],
        r_diag=[5.0, 5.0, 5.0, 2.0], u_min=U_MIN, u_max=U_MAX, du_max=DU_MAX,
    )


def _problems(count: int, seed: int) -> list[QpProblem]:
    """Random but MPC-shaped problems: a lightly unstable discrete model (spectral radius up to
    1.02, like an aircraft's spiral mode under Euler), outputs that read six of the states, random
    states and references large enough that many bounds are active."""
    rng = np.random.default_rng(seed)
    builder = _builder()
    out = []
    c = np.zeros((NY, N))
    c[:, N - NY:] = np.eye(NY)
    for _ in range(count):
        a = rng.normal(size=(N, N))
        a *= rng.uniform(0.8, 1.02) / np.max(np.abs(np.linalg.eigvals(a)))
        b = 0.3 * rng.normal(size=(N, NU))
        x0 = rng.normal(size=N) * rng.uniform(0.1, 3.0)
        u_prev = rng.uniform(U_MIN, U_MAX)
        y_ref = rng.normal(size=(NP_STEPS, NY))
        built = builder.build(a, b, c, 0.05 * rng.normal(size=N), x0, u_prev, y_ref)
        assert built.problem is not None
        out.append(built.problem)
    return out


def test_clarabel_agrees_with_daqp_and_tight_osqp() -> None:
    problems = _problems(120, seed=3)
    clarabel = ClarabelBackend(n_vars=NC_STEPS * NU, cumulative=problems[0].cumulative,
                               time_limit_s=1.0)
    daqp = QpsolversBackend("daqp", time_limit_s=1.0)
    osqp = QpsolversBackend("osqp", time_limit_s=5.0, settings={
        "eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 200_000, "polishing": True})
    active_counts = []
    for prob in problems:
        sc, sd, so = clarabel.solve(prob), daqp.solve(prob), osqp.solve(prob)
        assert sc.status is SolveStatus.SOLVED and sc.du is not None
        assert sd.status is SolveStatus.SOLVED and sd.du is not None
        assert so.status is SolveStatus.SOLVED and so.du is not None
        np.testing.assert_allclose(sc.du, sd.du, atol=AGREEMENT_TOL, rtol=0)
        np.testing.assert_allclose(sc.du, so.du, atol=AGREEMENT_TOL, rtol=0)
        # Same optimal cost (relative), and Clarabel's point is feasible to its tolerance.
        assert abs(prob.cost(sc.du) - prob.cost(sd.du)) <= 1e-6 * max(1.0, abs(prob.cost(sd.du)))
        assert prob.is_feasible(sc.du, tol=1e-6)
        u_rows = prob.cumulative @ sd.du
        active_counts.append(
            int(np.sum(np.isclose(np.abs(sd.du), np.tile(DU_MAX, NC_STEPS), atol=1e-7)))
            + int(np.sum(np.isclose(u_rows, prob.u_upper, atol=1e-7)
                         | np.isclose(u_rows, prob.u_lower, atol=1e-7)))
        )
    # The comparison is only meaningful if constraints bind in a good share of the problems.
    assert sum(1 for a in active_counts if a > 0) >= len(problems) // 3
    # One solver object served every problem: the persistent path really was used.
    assert clarabel.rebuilds == 1


def test_clarabel_agrees_with_daqp_on_docking_model_problems() -> None:
    """The same comparison on QPs of the real docking prediction model (re-linearised at random
    docking-sized states, with measured wind), built exactly as the controller builds them.

    These Hessians are far worse conditioned (cond(P) about 1e6: the elevator moves the tip
    fastest) than the random ones above, so at Clarabel's 1e-10 tolerances an increment next to
    an active bound may differ from DAQP's by a few 1e-6 rad (measured with the shipped settings,
    equilibration and refinement off: 3.8e-6 at most over these 60 problems, median 6e-10; with
    both on 6.4e-6, median 3e-9): 2e-5 rad is 0.02 % of one 6° rate step. The optimal costs
    must agree to 1e-8 relative."""
    from refuel_ampc_node.controller import AmpcController
    from refuel_ampc_node.params import AmpcParams

    ctrl = AmpcController(AmpcParams())
    model, builder = ctrl.model, ctrl.builder
    clarabel = ClarabelBackend(n_vars=builder.nz, cumulative=builder.cumulative,
                               time_limit_s=1.0)
    daqp = QpsolversBackend("daqp", time_limit_s=1.0)
    rng = np.random.default_rng(21)
    p_nom = np.array([0.0, 0.0, -6000.0])
    scale = np.array([1.0, 1.0, 1.0, 0.05, 0.05, 0.05, 0.1, 0.05, 0.1, 0.1, 8.0, 2.0, 2.0])
    for _ in range(60):
        x0 = rng.normal(size=13) * scale
        u_prev = rng.uniform(builder.u_min, builder.u_max) * 0.5
        lin = model.linearise(model.plant_state(x0, p_nom), x0,
                              model.input_absolute(u_prev), rng.normal(size=3) * 3.0)
        y_ref = np.zeros((builder.np_steps, model.n_outputs))
        y_ref[:, 0:3] = x0[10:13] + rng.normal(size=3) * np.array([2.0, 1.0, 1.0])
        built = builder.build(lin.a, lin.b, lin.c, lin.w, x0, u_prev, y_ref, lin.b_delta,
                              lin.y_offset)
        assert built.problem is not None
        prob = built.problem
        sc, sd = clarabel.solve(prob), daqp.solve(prob)
        assert sc.du is not None and sd.du is not None
        np.testing.assert_allclose(sc.du, sd.du, atol=DOCKING_AGREEMENT_TOL_RAD, rtol=0)
        assert abs(prob.cost(sc.du) - prob.cost(sd.du)) <= 1e-8 * max(1.0, prob.cost(sd.du))


def test_persistent_update_equals_fresh_solver() -> None:
    problems = _problems(30, seed=8)
    persistent = ClarabelBackend(n_vars=NC_STEPS * NU, cumulative=problems[0].cumulative,
                                 time_limit_s=1.0)
    for prob in problems:
        fresh = ClarabelBackend(n_vars=NC_STEPS * NU, cumulative=prob.cumulative, time_limit_s=1.0)
        a, b = persistent.solve(prob), fresh.solve(prob)
        assert a.du is not None and b.du is not None
        np.testing.assert_allclose(a.du, b.du, atol=1e-7)


def test_time_limit_is_reported_as_a_value() -> None:
    prob = _problems(1, seed=1)[0]
    backend = ClarabelBackend(n_vars=prob.n_vars, cumulative=prob.cumulative, time_limit_s=1e-9)
    sol = backend.solve(prob)
    assert sol.status in (SolveStatus.TIME_LIMIT, SolveStatus.SLOW)
    assert not sol.status.usable and sol.du is None


def test_non_finite_problem_data_do_not_raise() -> None:
    prob = _problems(1, seed=2)[0]
    bad_q = prob.q.copy()
    bad_q[0] = np.nan
    bad = QpProblem(prob.p, bad_q, prob.du_lower, prob.du_upper, prob.u_lower, prob.u_upper,
                    prob.cumulative, prob.y_free, prob.theta, prob.error_weight_const)
    for backend in (
        ClarabelBackend(n_vars=prob.n_vars, cumulative=prob.cumulative, time_limit_s=1.0),
        QpsolversBackend("daqp", time_limit_s=1.0),
    ):
        sol = backend.solve(bad)
        assert not sol.status.usable and sol.du is None
    # The persistent solver recovers on the next good problem.
    backend = ClarabelBackend(n_vars=prob.n_vars, cumulative=prob.cumulative, time_limit_s=1.0)
    backend.solve(bad)
    assert backend.solve(prob).status is SolveStatus.SOLVED


def test_unknown_solver_name_fails_at_construction() -> None:
    with pytest.raises(ValueError, match="not available"):
        make_backend("no_such_solver", n_vars=4, cumulative=np.eye(4), time_limit_s=0.01)
    with pytest.raises(ValueError, match="time_limit_s"):
        make_backend("clarabel", n_vars=4, cumulative=np.eye(4), time_limit_s=0.0)


def test_block_p99_is_the_median_and_largest_of_the_blocks_p99() -> None:
    """The benchmark's block statistic: 5 blocks of 100 samples, one of them a slow stretch;
    the median of the blocks' p99 ignores that stretch, the largest reports it."""
    from refuel_ampc_node.benchmarks import block_p99_ms

    rng = np.random.default_rng(31)
    blocks = [rng.uniform(1.0, 1.2, 100) for _ in range(5)]
    blocks[3] = blocks[3] + 2.0  # the host's slow stretch
    times = np.concatenate(blocks)
    per_block = sorted(float(np.percentile(b, 99)) for b in blocks)
    median, largest = block_p99_ms(times, block=100)
    assert median == per_block[2] and largest == per_block[-1]
    assert median < 1.2 < 3.0 < largest
    # Fewer samples than a block: one block, the plain p99.
    assert block_p99_ms(times[:50], block=100) == (float(np.percentile(times[:50], 99)),) * 2
