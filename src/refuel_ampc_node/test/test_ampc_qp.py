"""Property tests of the condensed QP and the rolling optimiser over 10 000+ random states of the
real docking prediction model, including non-finite inputs: matrices finite, Hessian symmetric
positive semidefinite, every command within the magnitude and rate limits, failures as values.

The states are drawn around 40 random operating points (the model is re-linearised at each, as
the controller does every cycle), 260 random (state, previous input, reference, disturbance)
draws each; QPs are solved with DAQP (the fast active-set solver) so the whole batch takes a few
seconds, and the same checks are applied to the optimiser's fallback path.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.linear_model import Discretisation
from refuel_ampc_node.mpc import PlanSource, RollingOptimiser
from refuel_ampc_node.params import AmpcParams
from refuel_ampc_node.qp import BuildStatus, CondensedQpBuilder
from refuel_ampc_node.solvers import QpsolversBackend, SolveStatus
from refuel_core.records import ActuatorCommand, AircraftState, ControllerStatus, DrogueState
from refuel_sim_node.aircraft_params import RECEIVER

N_OPERATING_POINTS = 40
DRAWS_PER_POINT = 260
#: Share of draws given a NaN or Inf somewhere.
NON_FINITE_SHARE = 0.1
LIMIT_TOL = 1e-9


@pytest.fixture(scope="module")
def controller() -> AmpcController:
    return AmpcController(AmpcParams(discretisation=Discretisation.ZOH))


def _state_scale() -> np.ndarray:
    return np.array([2.0, 2.0, 2.0, 0.1, 0.1, 0.1, 0.3, 0.1, 0.3, 0.2, 10.0, 3.0, 3.0])


def _poison(rng: np.random.Generator, arr: np.ndarray) -> np.ndarray:
    out = arr.copy()
    flat = out.reshape(-1)
    flat[rng.integers(flat.size)] = rng.choice([np.nan, np.inf, -np.inf])
    return out


def test_random_states_give_valid_qps_and_commands(controller: AmpcController) -> None:
    rng = np.random.default_rng(2024)
    model, builder = controller.model, controller.builder
    backend = QpsolversBackend("daqp", time_limit_s=1.0)
    optimiser = RollingOptimiser(builder, backend, np.array(controller.params.q_diag),
                                 np.array(controller.params.r_increment))
    assert optimiser.design_lqr(model.trim_model())
    u_min, u_max = builder.u_min, builder.u_max
    du_max = builder.du_max
    p_nom = np.array([0.0, 0.0, -6000.0])
    ny = model.n_outputs
    counts = {"qp": 0, "non_finite": 0, "fallback": 0, "active": 0, "bad_u_prev": 0}
    for _ in range(N_OPERATING_POINTS):
        x_op = rng.normal(size=13) * _state_scale()
        u_op = model.operating_point.u_trim + rng.uniform(-0.2, 0.2, size=4) * [1, 1, 1, 0.5]
        wind = rng.normal(size=3) * 3.0
        lin = model.linearise(model.plant_state(x_op, p_nom), x_op, u_op, wind)
        for _ in range(DRAWS_PER_POINT):
            x0 = x_op + rng.normal(size=13) * _state_scale() * 0.3
            u_prev = rng.uniform(u_min, u_max)
            y_ref = rng.normal(size=(builder.np_steps, ny)) * 2.0
            d_hat = rng.normal(size=13) * 0.02
            a = lin.a
            poisoned = rng.random() < NON_FINITE_SHARE
            if poisoned:
                which = rng.integers(5)
                if which == 0:
                    x0 = _poison(rng, x0)
                elif which == 1:
                    u_prev = _poison(rng, u_prev)
                    counts["bad_u_prev"] += 1
                elif which == 2:
                    y_ref = _poison(rng, y_ref)
                elif which == 3:
                    d_hat = _poison(rng, d_hat)
                else:
                    a = _poison(rng, a)
            built = builder.build(a, lin.b, lin.c, lin.w + d_hat, x0, u_prev, y_ref, lin.b_delta)
            if poisoned:
                assert built.status is BuildStatus.NON_FINITE and built.problem is None
                counts["non_finite"] += 1
            else:
                assert built.status is BuildStatus.OK and built.problem is not None
                prob = built.problem
                assert np.all(np.isfinite(prob.p)) and np.all(np.isfinite(prob.q))
                np.testing.assert_array_equal(prob.p, prob.p.T)
                eig = np.linalg.eigvalsh(prob.p)
                # P = Theta' Q Theta + R with R > 0: positive definite, not only semidefinite.
                assert eig[0] >= min(controller.params.r_increment) * (1 - 1e-9) - 1e-9 * eig[-1]
            step = optimiser.step(replace(lin, a=a), x0, u_prev, y_ref, d_hat, np.zeros(13))
            if not poisoned:
                # The optimiser solved the very problem checked above (same data, same build).
                sol = step.solution
                assert sol is not None and sol.status is SolveStatus.SOLVED
                assert sol.du is not None and prob.is_feasible(sol.du, tol=1e-7)
                u_rows = prob.cumulative @ sol.du
                counts["active"] += int(np.any(np.isclose(np.abs(sol.du), np.tile(du_max, 5)))
                                        or np.any(np.isclose(u_rows, prob.u_upper))
                                        or np.any(np.isclose(u_rows, prob.u_lower)))
            u = step.u
            assert np.all(np.isfinite(u))
            assert np.all(u >= u_min - LIMIT_TOL) and np.all(u <= u_max + LIMIT_TOL)
            if np.all(np.isfinite(u_prev)):
                base = np.clip(u_prev, u_min, u_max)
                assert np.all(np.abs(u - base) <= du_max + LIMIT_TOL)
            if step.source is PlanSource.QP:
                counts["qp"] += 1
            else:
                counts["fallback"] += 1
    total = N_OPERATING_POINTS * DRAWS_PER_POINT
    assert total >= 10_000
    assert counts["non_finite"] >= 0.05 * total
    # Every non-finite draw falls back, except a non-finite u(k-1), which the optimiser replaces
    # by the trim and still solves.
    assert counts["fallback"] == counts["non_finite"] - counts["bad_u_prev"]
    assert counts["bad_u_prev"] > 0
    # The random references are large: constraints bind in a good share of the problems.
    assert counts["active"] >= 0.3 * counts["qp"]


def test_builder_rejects_bad_construction() -> None:
    kw = dict(np_steps=20, nc_steps=5, q_diag=[1.0] * 6, r_diag=[1.0] * 4,
              u_min=[-1.0] * 4, u_max=[1.0] * 4, du_max=[0.1] * 4)
    CondensedQpBuilder(**kw)  # type: ignore[arg-type]
    for key, bad in (("nc_steps", 21), ("r_diag", [1.0, 0.0, 1.0, 1.0]),
                     ("u_min", [2.0] * 4), ("du_max", [0.1, 0.1, 0.1, np.nan]),
                     ("q_diag", [1.0, -1.0, 1, 1, 1, 1])):
        with pytest.raises(ValueError):
            CondensedQpBuilder(**{**kw, key: bad})  # type: ignore[arg-type]


def _records(t: float, controller: AmpcController) -> tuple[AircraftState, DrogueState]:
    op = controller.model.operating_point
    x = op.x_trim
    tip = x[6:9] + np.array([4.8, 0.45, 0.65])
    vel = op.v_nom_ned_mps
    rec = AircraftState(
        t_s=t, pos_ned_m=x[6:9] + vel * t, vel_ned_mps=vel.copy(), vel_body_mps=x[0:3].copy(),
        euler_rad=x[9:12].copy(), rates_body_radps=np.zeros(3), airspeed_mps=120.0,
        alpha_rad=float(x[10]), beta_rad=0.0, surfaces_rad=np.array([op.u_trim[0], 0.0, 0.0]),
        throttle=float(op.u_trim[3]), wind_ned_mps=np.zeros(3), probe_tip_ned_m=tip + vel * t,
    )
    drogue = DrogueState(t_s=t, pos_ned_m=tip + vel * t + np.array([10.0, 0.5, -0.5]),
                         vel_ned_mps=vel.copy())
    return rec, drogue


def test_controller_turns_non_finite_inputs_into_a_status(controller: AmpcController) -> None:
    rng = np.random.default_rng(9)
    rec, drogue = _records(0.0, controller)
    controller.reset(rec, drogue)
    lim = RECEIVER.actuators.surface_limit_rad
    last = None
    for k in range(200):
        rec, drogue = _records(0.02 * k, controller)
        bad = rng.random() < 0.3
        if bad:
            field = rng.choice(["probe_tip_ned_m", "euler_rad", "vel_body_mps", "drogue"])
            if field == "drogue":
                drogue = replace(drogue, pos_ned_m=np.array([np.nan, 0.0, 0.0]))
            else:
                arr = getattr(rec, field).copy()
                arr[rng.integers(3)] = rng.choice([np.nan, np.inf])
                rec = replace(rec, **{field: arr})
        out = controller.step(rec, drogue)
        cmd = out.command.as_array()
        assert np.all(np.isfinite(cmd))
        assert np.all(np.abs(cmd[:3]) <= lim + LIMIT_TOL)
        assert 0.0 <= cmd[3] <= 1.0
        assert not out.saturated
        if bad:
            assert out.status is ControllerStatus.INVALID_INPUT
            assert last is not None and out.command == last
        last = out.command
    assert controller.rejected_inputs > 20


def test_actuator_command_round_trip_of_controller_output(controller: AmpcController) -> None:
    rec, drogue = _records(0.0, controller)
    controller.reset(rec, drogue)
    out = controller.step(rec, drogue)
    assert isinstance(out.command, ActuatorCommand)
    diag = controller.last_diagnostics
    assert diag is not None and diag.solver == "clarabel"
    assert diag.d_hat.shape == (13,) and np.all(np.isfinite(diag.d_hat))
