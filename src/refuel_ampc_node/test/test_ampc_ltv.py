"""The time-varying prediction of the AMPC (``ltv_points``: successive linearisation).

* With every step model equal, ``build_ltv`` condenses exactly :meth:`build`'s problem.
* With models that differ per step, the condensed cost equals the cost summed along an explicit
  simulation of the time-varying model, for random plans.
* Non-finite data gives a NON_FINITE status, never an exception; wrong sizes raise.
* The controller with the shipped 6 points keeps every command inside the magnitude and rate
  limits over random states, also on the tick after a poisoned record it held through (before
  the fix that tick moved two ticks' worth: 120°/s); each QP it solves is predicted by Np
  models, this cycle's own one first and a fresh linearisation at each of the 6 steps.
* Parameters: ltv_points below np_steps and not with the terminal weight, naming the field.
"""

from __future__ import annotations

import numpy as np
import pytest
from refuel_ampc_node.controller import AmpcController
from refuel_ampc_node.linear_model import DiscreteLinearModel, ModelStack
from refuel_ampc_node.params import AmpcParams, load_ampc_params
from refuel_ampc_node.qp import BuildStatus, CondensedQpBuilder
from refuel_core.params import ParameterError
from refuel_core.records import DrogueState
from refuel_sim_node.jsbsim_plant import PlantParams
from refuel_sim_node.numpy_plant import NumpyPlant

#: Seed of the random models, states and plans in this file.
RNG_SEED = 515
N, NU, NY = 5, 2, 4
NP_STEPS, NC_STEPS = 7, 3


def _normal(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return np.asarray(rng.standard_normal(shape), dtype=float)


#: Step of the random models [s] (only carried along).
DT_S = 0.1


def _step(rng: np.random.Generator) -> DiscreteLinearModel:
    return DiscreteLinearModel(
        a=0.9 * np.eye(N) + 0.05 * _normal(rng, N, N), b=0.1 * _normal(rng, N, NU),
        c=_normal(rng, NY, N), w=0.01 * _normal(rng, N), dt_s=DT_S,
        b_delta=0.02 * _normal(rng, N, NU), y_offset=0.1 * _normal(rng, NY))


def _builder(rng: np.random.Generator) -> CondensedQpBuilder:
    return CondensedQpBuilder(np_steps=NP_STEPS, nc_steps=NC_STEPS,
                              q_diag=rng.uniform(0.5, 2.0, NY), r_diag=rng.uniform(0.1, 1.0, NU),
                              u_min=-np.ones(NU), u_max=np.ones(NU), du_max=0.5 * np.ones(NU))


def test_equal_step_models_give_the_time_invariant_problem() -> None:
    rng = np.random.default_rng(RNG_SEED)
    builder = _builder(rng)
    m = _step(rng)
    for _ in range(10):
        x0, u_prev, y_ref = _normal(rng, N), 0.3 * _normal(rng, NU), _normal(rng, NP_STEPS, NY)
        lti = builder.build(m.a, m.b, m.c, m.w, x0, u_prev, y_ref, m.b_delta, m.y_offset).problem
        ltv = builder.build_ltv(ModelStack.repeated(m, NP_STEPS), x0, u_prev, y_ref).problem
        assert lti is not None and ltv is not None
        np.testing.assert_allclose(ltv.p, lti.p, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ltv.q, lti.q, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ltv.y_free, lti.y_free, rtol=1e-10, atol=1e-12)


def test_time_varying_cost_matches_explicit_simulation() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    builder = _builder(rng)
    q_diag, r_diag = builder._q_bar[:NY], builder._r_bar[:NU]
    for _ in range(10):
        models = [_step(rng) for _ in range(NP_STEPS)]
        x0, u_prev, y_ref = _normal(rng, N), 0.3 * _normal(rng, NU), _normal(rng, NP_STEPS, NY)
        problem = builder.build_ltv(ModelStack.of_models(models), x0, u_prev, y_ref).problem
        assert problem is not None
        du = 0.2 * _normal(rng, NC_STEPS * NU)
        x, u, cost = x0.copy(), u_prev.copy(), 0.0
        for i, m in enumerate(models):
            d = du[i * NU:(i + 1) * NU] if i < NC_STEPS else np.zeros(NU)
            u = u + d
            x = m.a @ x + m.b @ u + m.b_delta @ d + m.w
            e = m.c @ x + m.y_offset - y_ref[i]
            cost += float(e @ (q_diag * e)) + float(d @ (r_diag * d))
        assert problem.cost(du) == pytest.approx(cost, rel=1e-10)


def test_bad_time_varying_data_is_a_status_and_bad_sizes_raise() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    builder = _builder(rng)
    models = ModelStack.of_models([_step(rng) for _ in range(NP_STEPS)])
    x0, u_prev, y_ref = _normal(rng, N), np.zeros(NU), np.zeros((NP_STEPS, NY))
    bad_a = models.a.copy()
    bad_a[3, 0, 0] = np.nan
    poisoned = ModelStack(bad_a, models.b, models.b_delta, models.w, models.c, models.y_offset,
                          DT_S)
    assert not poisoned.finite()[3] and poisoned.finite().sum() == NP_STEPS - 1
    assert builder.build_ltv(poisoned, x0, u_prev, y_ref).status is BuildStatus.NON_FINITE
    inf_ref = y_ref.copy()
    inf_ref[2, 1] = np.inf
    assert builder.build_ltv(models, x0, u_prev, inf_ref).status is BuildStatus.NON_FINITE
    with pytest.raises(ValueError, match="step models"):
        builder.build_ltv(models.take(np.arange(NP_STEPS - 1)), x0, u_prev, y_ref)
    with pytest.raises(ValueError, match="at least one"):
        ModelStack.of_models([])


def test_shipped_controller_commands_stay_in_limits_over_random_states() -> None:
    rng = np.random.default_rng(RNG_SEED + 3)
    params = load_ampc_params()
    assert params.ltv_points == 6
    ctrl = AmpcController(params)
    plant = NumpyPlant(params=PlantParams(control_period_s=0.02))
    base = plant.state
    v_nom = ctrl.model.operating_point.v_nom_ned_mps
    drogue = DrogueState(base.t_s, base.probe_tip_ned_m + np.array([8.0, 0.0, 0.0]), v_nom)
    ctrl.reset(base, drogue)
    prev = None
    horizons: list[tuple[DiscreteLinearModel, ModelStack]] = []
    solve = ctrl.optimiser.step

    def spy(model, *args, **kwargs):  # type: ignore[no-untyped-def]
        horizon = kwargs.get("horizon", args[-1] if len(args) >= 7 else None)
        if horizon is not None:
            horizons.append((model, horizon))
        return solve(model, *args, **kwargs)

    ctrl.optimiser.step = spy  # type: ignore[method-assign]
    for k in range(600):
        t = base.t_s + 0.02 * (k + 1)
        jitter = rng.normal(size=3) * np.array([0.5, 0.5, 0.5])
        rates = rng.normal(size=3) * 0.05
        if k % 97 == 5:
            rates[1] = np.nan  # a poisoned record now and then
        state = type(base)(**{**base.__dict__, "t_s": t,
                              "pos_ned_m": base.pos_ned_m + v_nom * (t - base.t_s),
                              "probe_tip_ned_m": base.probe_tip_ned_m + v_nom * (t - base.t_s)
                              + jitter,
                              "rates_body_radps": rates})
        d = DrogueState(t, drogue.pos_ned_m + v_nom * (t - base.t_s)
                        + rng.normal(size=3) * 0.3, v_nom)
        out = ctrl.step(state, d)
        cmd = out.command.as_array()
        assert np.all(np.isfinite(cmd))
        assert np.all(cmd >= ctrl.u_min - 1e-9) and np.all(cmd <= ctrl.u_max + 1e-9)
        if prev is not None:
            assert np.all(np.abs(cmd[:3] - prev[:3]) <= ctrl.du_max[:3] / 5.0 + 1e-9)
        prev = cmd
    assert len(horizons) > 50
    steps = ctrl._ltv_steps.tolist()
    assert len(steps) == 6
    for model, horizon in horizons:
        assert len(horizon) == params.np_steps
        for name in ("a", "b", "b_delta", "w", "c", "y_offset"):
            np.testing.assert_array_equal(getattr(horizon.model(0), name), getattr(model, name))
        changes = [i for i in range(1, len(horizon))
                   if not np.array_equal(horizon.a[i], horizon.a[i - 1])]
        assert changes == steps


def test_ltv_parameters_are_validated() -> None:
    with pytest.raises(ParameterError, match="ltv_points"):
        AmpcParams(ltv_points=20)
    with pytest.raises(ParameterError, match="ltv_points"):
        AmpcParams(ltv_points=3, terminal_cost=True)
