"""The rolling optimisation of paper §4.2 with failure handled as a value.

Each cycle :meth:`RollingOptimiser.step` condenses the QP (:mod:`refuel_ampc_node.qp`), solves it
with the configured backend (:mod:`refuel_ampc_node.solvers`) and applies the first increment
(receding horizon). When the build or the solve fails (non-finite data, solver status other than
solved, time limit, NaN solution), it falls back, in this order:

1. ``SHIFTED_PLAN``: the next increment of the last good plan (u held after Nc, so a plan covers
   at most Nc - 1 further cycles);
2. ``LQR``: a discrete LQR designed on the same linear model (state weight C'QC plus a small
   regularisation, input weight R), saturated to the magnitude and rate limits; if the current
   model is not usable, the gain of the last successful design;
3. ``HOLD``: the previous command, when no gain exists yet.

Every command leaving this module lies within u_min..u_max and within du_max of u(k-1): the
first increment is projected onto the intersection of both boxes, which is never empty because
u(k-1) is first clipped into [u_min, u_max] (non-finite components of u(k-1) are replaced by the
model's origin, the trim, which lies inside the limits).
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from refuel_ampc_node.linear_model import (
    DiscreteLinearModel,
    ModelStack,
    discrete_lqr_gain,
    increment_lqr_terminal_weight,
)
from refuel_ampc_node.qp import BuildStatus, CondensedQpBuilder
from refuel_ampc_node.solvers import QpBackend, QpSolution

FloatArray = npt.NDArray[np.float64]

#: Regularisation added to C'QC for the LQR state weight, relative to its largest diagonal entry:
#: makes the weight positive definite so that states not seen by y (attitude, rates) are still
#: penalised a little and the Riccati equation is well posed (detectability).
LQR_STATE_REGULARISATION = 1e-4
#: A QP solution may break a bound by this much (interior-point tolerance, same units as u)
#: before the projection counts as a violation in the diagnostics.
CONSTRAINT_TOLERANCE = 1e-6


class PlanSource(enum.Enum):
    """Where this cycle's command came from."""

    QP = "qp"
    SHIFTED_PLAN = "shifted_plan"
    LQR = "lqr"
    HOLD = "hold"


@dataclass(frozen=True)
class MpcStep:
    """One cycle's outcome.

    ``u`` (nu,) command in the model's input coordinates, inside both limits;
    ``du_plan`` (Nc, nu) the plan it belongs to (None for LQR/HOLD); ``solution`` the backend's
    answer (None when no solve was attempted); ``cost`` the paper's J of the applied plan (NaN when
    not from a QP); ``y_pred`` (Np, ny) predicted outputs of the plan; ``max_violation`` how far the
    raw QP increment broke a bound before projection; ``build_time_s`` the wall time of the
    condensing [s]; ``detail`` why a fallback was taken.
    """

    u: FloatArray
    source: PlanSource
    du_plan: FloatArray | None
    solution: QpSolution | None
    cost: float
    y_pred: FloatArray | None
    max_violation: float
    detail: str = ""
    build_time_s: float = 0.0


class RollingOptimiser:
    """Receding-horizon loop around one builder and one backend (sizes fixed at construction)."""

    def __init__(self, builder: CondensedQpBuilder, backend: QpBackend, q_diag: FloatArray,
                 r_diag: FloatArray) -> None:
        self.builder = builder
        self.backend = backend
        self._q_diag = np.asarray(q_diag, dtype=float)
        self._r_diag = np.asarray(r_diag, dtype=float)
        self._plan: FloatArray | None = None
        self._plan_age = 0
        self._lqr_gain: FloatArray | None = None
        self.fallbacks = 0

    def reset(self) -> None:
        """Forget the stored plan (the LQR gain is kept: it only depends on the model)."""
        self._plan = None
        self._plan_age = 0
        self.fallbacks = 0

    @property
    def plan(self) -> FloatArray | None:
        """The last QP plan (Nc, nu) of increments, a copy (None before the first or after a
        fallback that dropped it)."""
        return None if self._plan is None else self._plan.copy()

    @property
    def lqr_gain(self) -> FloatArray | None:
        """The last LQR gain (nu, n) or None."""
        return None if self._lqr_gain is None else self._lqr_gain.copy()

    def _state_weight(self, model: DiscreteLinearModel) -> FloatArray:
        """C'QC plus the regularisation (n, n): the LQ state weight of the LQR fallback and of
        the terminal weight."""
        qx = model.c.T @ (self._q_diag[:, None] * model.c)
        scale = max(float(np.max(np.diag(qx))), 1.0)
        return np.asarray(qx + LQR_STATE_REGULARISATION * scale * np.eye(model.n_states))

    def design_terminal_weight(self, model: DiscreteLinearModel) -> bool:
        """Give the builder the increment-LQ cost-to-go of ``model`` as its terminal weight
        (:func:`~refuel_ampc_node.linear_model.increment_lqr_terminal_weight`); False (and no
        change) when the Riccati equation fails."""
        if not model.is_finite():
            return False
        pf = increment_lqr_terminal_weight(model.a, model.b, self._state_weight(model),
                                           np.diag(self._r_diag))
        if pf is None:
            return False
        self.builder.set_terminal_weight(pf)
        return True

    def design_lqr(self, model: DiscreteLinearModel) -> bool:
        """Design (and keep) the fallback LQR gain on ``model``; False when that fails."""
        if not model.is_finite():
            return False
        qx = self._state_weight(model)
        gain = discrete_lqr_gain(model.a, model.b, qx, np.diag(self._r_diag))
        if gain is None:
            return False
        self._lqr_gain = gain
        return True

    def project(self, u_prev: FloatArray, u_wanted: FloatArray) -> FloatArray:
        """Nearest command to ``u_wanted`` inside both boxes around u(k-1) (per component)."""
        b = self.builder
        lo = np.maximum(b.u_min, u_prev - b.du_max)
        hi = np.minimum(b.u_max, u_prev + b.du_max)
        return np.clip(u_wanted, lo, hi)

    def step(
        self,
        model: DiscreteLinearModel,
        x0: FloatArray,
        u_prev: FloatArray,
        y_ref: FloatArray,
        d_hat: FloatArray,
        x_target: FloatArray,
        x_terminal: FloatArray | None = None,
        horizon: ModelStack | None = None,
    ) -> MpcStep:
        """One cycle for model, state x0 (n,), previous command u_prev (nu,), reference y_ref
        (Np, ny), disturbance estimate d_hat (n,) (B_d = I), the LQR set-point x_target (n,) and
        the terminal weight's target state x_terminal (n,) (zero when None). ``horizon`` (Np
        stacked models, optional) predicts step i with its model i instead of ``model`` (successive
        linearisation, :meth:`CondensedQpBuilder.build_ltv`); the fallbacks use ``model``."""
        u_prev = np.asarray(u_prev, dtype=float)
        if not np.all(np.isfinite(u_prev)):
            # No usable previous input: the model's origin (trim) stands in for the missing
            # components, so every later bound is still relative to a finite point.
            u_prev = np.where(np.isfinite(u_prev), u_prev, 0.0)
        u_prev = self.builder.clip_previous_input(u_prev)
        w = model.w + d_hat
        start = time.perf_counter()
        if horizon is not None:
            built = self.builder.build_ltv(horizon.with_disturbance(d_hat), x0, u_prev, y_ref)
        else:
            built = self.builder.build(model.a, model.b, model.c, w, x0, u_prev, y_ref,
                                       model.b_delta, model.y_offset, x_terminal)
        build_s = time.perf_counter() - start
        if built.status is not BuildStatus.OK or built.problem is None:
            return self._fallback(model, x0, u_prev, x_target, None, f"build: {built.reason}",
                                  build_s)
        problem = built.problem
        solution = self.backend.solve(problem)
        if not solution.status.usable or solution.du is None:
            return self._fallback(model, x0, u_prev, x_target, solution,
                                  f"solve: {solution.status.value} {solution.detail}".strip(),
                                  build_s)
        du = solution.du
        nu = self.builder.nu
        u_rows = problem.cumulative @ du
        violation = float(max(
            np.max(du - problem.du_upper), np.max(problem.du_lower - du),
            np.max(u_rows - problem.u_upper), np.max(problem.u_lower - u_rows), 0.0,
        ))
        u = self.project(u_prev, u_prev + du[:nu])
        self._plan = du.reshape(self.builder.nc_steps, nu).copy()
        self._plan_age = 0
        y_pred = (problem.y_free.reshape(-1) + problem.theta @ du).reshape(problem.y_free.shape)
        return MpcStep(u, PlanSource.QP, self._plan.copy(), solution, problem.cost(du), y_pred,
                       violation, build_time_s=build_s)

    def _fallback(
        self,
        model: DiscreteLinearModel,
        x0: FloatArray,
        u_prev: FloatArray,
        x_target: FloatArray,
        solution: QpSolution | None,
        reason: str,
        build_s: float = 0.0,
    ) -> MpcStep:
        self.fallbacks += 1
        nan = math.nan
        if self._plan is not None and self._plan_age + 1 < self.builder.nc_steps:
            self._plan_age += 1
            du = self._plan[self._plan_age]
            u = self.project(u_prev, u_prev + du)
            return MpcStep(u, PlanSource.SHIFTED_PLAN, self._plan[self._plan_age:].copy(),
                           solution, nan, None, 0.0, reason, build_s)
        self._plan = None
        self.design_lqr(model)
        if self._lqr_gain is not None and np.all(np.isfinite(x0)) and np.all(np.isfinite(x_target)):
            u_lqr = -self._lqr_gain @ (x0 - x_target)
            if np.all(np.isfinite(u_lqr)):
                u = self.project(u_prev, u_lqr)
                return MpcStep(u, PlanSource.LQR, None, solution, nan, None, 0.0, reason, build_s)
        return MpcStep(u_prev.copy(), PlanSource.HOLD, None, solution, nan, None, 0.0,
                       reason + "; no usable LQR gain", build_s)
