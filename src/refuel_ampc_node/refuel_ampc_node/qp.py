"""Condensed MPC quadratic programme (paper §4.2, eq. for J and the constraints that follow it).

The prediction model is the discrete, disturbance-augmented linear model of paper §4.1,

    x(k+1) = A x(k) + B u(k) + B_delta du(k) + w,        y(k) = C x(k) + y_offset,

where ``w`` collects every term that is constant over the horizon (``B_d d_hat`` and any known
exogenous term) and B_delta (zero for a held input) corrects B when the input ramps from u(k-1)
to u(k) during the period (:class:`~refuel_ampc_node.linear_model.InputHold`); y_offset is the
value at x = 0 of a linearised nonlinear output. The decision variable is the stack of control
increments

    dU = [du(k), ..., du(k+Nc-1)]                            shape (Nc*nu,)

with the input held after the control horizon: u(k+j) = u(k-1) + sum_{l<=min(j,Nc-1)} du(k+l).
The cost is the paper's

    J = sum_{i=1..Np} ||y(k+i|k) - y_ref(k+i|k)||_Q^2 + sum_{j=0..Nc-1} ||du(k+j|k)||_R^2

with diagonal Q (per output) and R (per input), and the constraints are

    u_min <= u(k+j|k) <= u_max,     -du_max <= du(k+j|k) <= du_max,      j = 0..Nc-1.

Condensing (Maciejowski, *Predictive Control with Constraints*, 2002, §2.6 and §3.1): with
Gamma_m = C A^m the output at step i is

    y(k+i) = Gamma_i x(k) + sum_{m<i} Gamma_m (B u(k-1) + w) + y_offset
             + sum_{j<i, j<Nc} S_{i-j} du(k+j),

where S_l = sum_{m<l} Gamma_m B + Gamma_{l-1} B_delta is the l-step response to an increment: an
increment applied at step j is a step in u from j onwards (even past Nc) plus, for a ramp, the
one-period correction B_delta, hence the block-Toeplitz prediction matrix Theta[i, j] = S_{i-j}.
In the solver form  min 1/2 dU' P dU + q' dU  this gives

    P = Theta' Qbar Theta + Rbar,      q = Theta' Qbar (y_free - y_ref),

and J = 2 (1/2 dU' P dU + q' dU) + ||y_free - y_ref||^2_Qbar.

Everything that does not change between cycles (the Toeplitz index, the cumulative-sum matrix,
the weight vectors, the constraint matrix) is built once in :class:`CondensedQpBuilder`; a
cycle costs Np small matrix products and one batched product, all vectorised in NumPy.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from refuel_ampc_node.linear_model import ModelStack

FloatArray = npt.NDArray[np.float64]


class BuildStatus(enum.Enum):
    """Outcome of building one QP."""

    OK = "ok"
    #: A model matrix, the state, the reference or the result contained NaN or Inf.
    NON_FINITE = "non_finite"


@dataclass(frozen=True)
class QpProblem:
    """One condensed QP, in the form every backend accepts.

    ``p`` (nz, nz) symmetric positive definite Hessian, ``q`` (nz,) gradient;
    box on the increments ``du_lower <= dU <= du_upper`` (nz,);
    box on the absolute inputs ``u_lower <= u_prev_tiled + L dU <= u_upper`` (nz,) where
    ``cumulative`` is L (nz, nz). ``y_free`` (Np, ny) is the free response, ``theta``
    (Np*ny, nz) the prediction matrix, ``error_weight_const`` = ||y_free - y_ref||^2_Q.
    """

    p: FloatArray
    q: FloatArray
    du_lower: FloatArray
    du_upper: FloatArray
    u_lower: FloatArray
    u_upper: FloatArray
    cumulative: FloatArray
    y_free: FloatArray
    theta: FloatArray
    error_weight_const: float

    @property
    def n_vars(self) -> int:
        """Number of decision variables Nc * nu."""
        return int(self.q.shape[0])

    def g_matrix(self) -> FloatArray:
        """Inequality matrix (2 nz, nz) of the absolute-input box, G dU <= h form: [L; -L]."""
        return np.vstack([self.cumulative, -self.cumulative])

    def h_vector(self) -> FloatArray:
        """Right-hand side (2 nz,) matching :meth:`g_matrix`."""
        return np.concatenate([self.u_upper, -self.u_lower])

    def cost(self, du: FloatArray) -> float:
        """The paper's J for a given increment stack ``du`` (nz,)."""
        return float(du @ self.p @ du + 2.0 * self.q @ du + self.error_weight_const)

    def is_feasible(self, du: FloatArray, tol: float) -> bool:
        """True when ``du`` satisfies both boxes within ``tol`` (absolute)."""
        u_rows = self.cumulative @ du
        return bool(
            np.all(du >= self.du_lower - tol)
            and np.all(du <= self.du_upper + tol)
            and np.all(u_rows >= self.u_lower - tol)
            and np.all(u_rows <= self.u_upper + tol)
        )


@dataclass(frozen=True)
class BuildResult:
    """Status and, when OK, the problem. ``reason`` names the offending input otherwise."""

    status: BuildStatus
    problem: QpProblem | None
    reason: str = ""


class CondensedQpBuilder:
    """Builds :class:`QpProblem` each cycle for fixed dimensions, weights and limits.

    ``np_steps`` = Np, ``nc_steps`` = Nc (1 <= Nc <= Np); ``q_diag`` (ny,) output weights,
    ``r_diag`` (nu,) increment weights (all > 0 so that P is positive definite);
    ``u_min``, ``u_max`` (nu,) absolute input limits and ``du_max`` (nu,) > 0 increment limits, in
    the same (deviation) coordinates as the model's input.
    """

    def __init__(
        self,
        *,
        np_steps: int,
        nc_steps: int,
        q_diag: npt.ArrayLike,
        r_diag: npt.ArrayLike,
        u_min: npt.ArrayLike,
        u_max: npt.ArrayLike,
        du_max: npt.ArrayLike,
    ) -> None:
        if np_steps < 1:
            raise ValueError(f"prediction horizon np_steps must be >= 1, got {np_steps}")
        if not 1 <= nc_steps <= np_steps:
            raise ValueError(f"control horizon nc_steps must be in 1..{np_steps}, got {nc_steps}")
        q_arr = np.asarray(q_diag, dtype=float).reshape(-1)
        r_arr = np.asarray(r_diag, dtype=float).reshape(-1)
        if not (np.all(np.isfinite(q_arr)) and np.all(q_arr >= 0.0)):
            raise ValueError("q_diag must be finite and >= 0")
        if not (np.all(np.isfinite(r_arr)) and np.all(r_arr > 0.0)):
            raise ValueError("r_diag must be finite and > 0 (P must be positive definite)")
        nu = r_arr.size
        u_lo = np.asarray(u_min, dtype=float).reshape(-1)
        u_hi = np.asarray(u_max, dtype=float).reshape(-1)
        du = np.asarray(du_max, dtype=float).reshape(-1)
        for name, arr in (("u_min", u_lo), ("u_max", u_hi), ("du_max", du)):
            if arr.size != nu:
                raise ValueError(f"{name} must have {nu} elements (one per input), got {arr.size}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
        if not np.all(u_lo < u_hi):
            raise ValueError("u_min must be below u_max for every input")
        if not np.all(du > 0.0):
            raise ValueError("du_max must be > 0 for every input")

        self.np_steps = np_steps
        self.nc_steps = nc_steps
        self.ny = q_arr.size
        self.nu = nu
        self.nz = nc_steps * nu
        self.u_min = u_lo
        self.u_max = u_hi
        self.du_max = du
        # Output weights for the stacked outputs (Np*ny,), increment weights (Nc*nu,).
        self._q_bar = np.tile(q_arr, np_steps)
        self._r_bar = np.tile(r_arr, nc_steps)
        # Toeplitz index: prediction step i+1 (row block i) and increment j use S_{i+1-j},
        # with S_0 = 0 standing in for "no effect yet" (i+1 <= j).
        rows = np.arange(np_steps)[:, None] + 1
        cols = np.arange(nc_steps)[None, :]
        self._toeplitz = np.clip(rows - cols, 0, None)
        # Cumulative-sum matrix L (nz, nz): u(k+j) - u(k-1) = sum_{l<=j} du(k+l).
        self.cumulative: FloatArray = np.asarray(
            np.kron(np.tril(np.ones((nc_steps, nc_steps))), np.eye(nu)), dtype=np.float64)
        self._du_lower = -np.tile(du, nc_steps)
        self._du_upper = np.tile(du, nc_steps)
        self._u_min_tiled = np.tile(u_lo, nc_steps)
        self._u_max_tiled = np.tile(u_hi, nc_steps)
        self._gamma: FloatArray | None = None
        self._apow: FloatArray | None = None
        # Time-varying form (build_ltv): u(k+i) - u(k-1) = held[i] @ dU and du(k+i) = step[i] @ dU.
        self._held_selector = np.zeros((np_steps, nu, self.nz))
        self._step_selector = np.zeros((np_steps, nu, self.nz))
        for i in range(np_steps):
            for j in range(min(i, nc_steps - 1) + 1):
                self._held_selector[i, :, j * nu:(j + 1) * nu] = np.eye(nu)
            if i < nc_steps:
                self._step_selector[i, :, i * nu:(i + 1) * nu] = np.eye(nu)
        self.terminal_weight: FloatArray | None = None

    def set_terminal_weight(self, weight: FloatArray | None) -> None:
        """Terminal weight P_f (n+nu, n+nu) on xi(k+Np) = [x(k+Np) - x_T; u(k+Np-1)] (see
        :func:`~refuel_ampc_node.linear_model.increment_lqr_terminal_weight`), or None for the
        paper's cost without one. Raises ValueError for a non-finite or asymmetric weight."""
        if weight is None:
            self.terminal_weight = None
            return
        pf = np.asarray(weight, dtype=float)
        if pf.ndim != 2 or pf.shape[0] != pf.shape[1] or pf.shape[0] <= self.nu:
            raise ValueError(f"terminal weight must be square (n+nu, n+nu), got {pf.shape}")
        if not np.all(np.isfinite(pf)) or not np.allclose(pf, pf.T, atol=1e-9 * np.abs(pf).max()):
            raise ValueError("terminal weight must be finite and symmetric")
        self.terminal_weight = pf

    def build(
        self,
        a: FloatArray,
        b: FloatArray,
        c: FloatArray,
        w: FloatArray,
        x0: FloatArray,
        u_prev: FloatArray,
        y_ref: FloatArray,
        b_delta: FloatArray | None = None,
        y_offset: FloatArray | None = None,
        x_terminal: FloatArray | None = None,
    ) -> BuildResult:
        """Condense the QP for model (A (n,n), B (n,nu), C (ny,n), w (n,), B_delta (n,nu) or
        None for zero, output offset (ny,) or None), state x0 (n,), previous input u_prev (nu,)
        and reference y_ref (Np, ny); ``x_terminal`` (n,) is the terminal weight's target state
        x_T (zero when None; unused without a terminal weight). Never raises for bad numbers:
        non-finite data gives ``BuildStatus.NON_FINITE``."""
        n = a.shape[0]
        if a.shape != (n, n) or b.shape != (n, self.nu) or c.shape != (self.ny, n):
            raise ValueError(
                f"model shapes A{a.shape} B{b.shape} C{c.shape} do not match n={n}, "
                f"nu={self.nu}, ny={self.ny}"
            )
        if y_ref.shape != (self.np_steps, self.ny):
            raise ValueError(
                f"y_ref must have shape ({self.np_steps}, {self.ny}), got {y_ref.shape}")
        if b_delta is not None and b_delta.shape != b.shape:
            raise ValueError(f"B_delta must have the shape of B {b.shape}, got {b_delta.shape}")
        inputs = (("A", a), ("B", b), ("C", c), ("w", w), ("x0", x0), ("u_prev", u_prev),
                  ("y_ref", y_ref), ("B_delta", b if b_delta is None else b_delta),
                  ("y_offset", y_ref[0] if y_offset is None else y_offset))
        # One finiteness test over all inputs (a NaN or Inf anywhere makes the sum non-finite;
        # so may an overflow of huge values, which are as unusable); only then the per-array
        # scan that names the field at fault.
        with np.errstate(all="ignore"):
            total = sum(float(np.sum(arr)) for _, arr in inputs)
        if not math.isfinite(total):
            for name, arr in inputs:
                if not np.all(np.isfinite(arr)):
                    return BuildResult(BuildStatus.NON_FINITE, None, f"{name} is not finite")
            return BuildResult(BuildStatus.NON_FINITE, None, "inputs too large (sum overflows)")

        # Gamma_m = C A^m, m = 0..Np, by repeated right-multiplication (Np small products).
        gamma = self._gamma
        if gamma is None or gamma.shape != (self.np_steps + 1, self.ny, n):
            gamma = np.empty((self.np_steps + 1, self.ny, n))
            self._gamma = gamma
        gamma[0] = c
        with np.errstate(all="ignore"):
            for m in range(1, self.np_steps + 1):
                np.matmul(gamma[m - 1], a, out=gamma[m])
            # Prefix sums: gsum[i-1] = sum_{m<i} Gamma_m for i = 1..Np.
            gsum = np.cumsum(gamma[:-1], axis=0)
            step = gsum @ b  # (Np, ny, nu): S_i
            if b_delta is not None:
                step += gamma[:-1] @ b_delta
            drift = b @ u_prev + w
            y_free = gamma[1:] @ x0 + gsum @ drift  # (Np, ny)
            if y_offset is not None:
                y_free += y_offset
            s_pad = np.concatenate([np.zeros((1, self.ny, self.nu)), step], axis=0)
            theta = (
                s_pad[self._toeplitz]  # (Np, Nc, ny, nu)
                .transpose(0, 2, 1, 3)
                .reshape(self.np_steps * self.ny, self.nz)
            )
            p, q, const = self._cost_terms(y_free, theta, y_ref)
            if self.terminal_weight is not None:
                p, q, const = self._add_terminal(p, q, const, a, b, b_delta, x0, drift, u_prev,
                                                 x_terminal)
        return self._problem(p, q, const, u_prev, y_free, theta)

    def build_ltv(
        self,
        horizon: ModelStack,
        x0: FloatArray,
        u_prev: FloatArray,
        y_ref: FloatArray,
    ) -> BuildResult:
        """Condense the QP for a model that varies over the horizon: step i of ``horizon`` (Np
        steps, disturbance estimate included in w) gives
        x(k+i+1) = A_i x(k+i) + B_i u(k+i) + B_delta_i du(k+i) + w_i and
        y(k+i+1) = C_i x(k+i+1) + y_offset_i (successive linearisation along a predicted
        trajectory: Diehl, Bock and Schloeder, SIAM J. Control Optim. 43(5), 2005, the
        real-time iteration). The prediction is the same recursion as :meth:`build`'s, carried
        as free response plus sensitivity G_i = dx(k+i)/dU:

            x_free(i+1) = A_i x_free(i) + B_i u(k-1) + w_i,
            G(i+1) = A_i G(i) + B_i H_i + B_delta_i E_i,

        with H_i, E_i the selectors of the held input and of the increment at step i; with
        every model equal it gives :meth:`build`'s problem (tested). No terminal weight. Never
        raises for bad numbers: non-finite data gives ``BuildStatus.NON_FINITE``."""
        if len(horizon) != self.np_steps:
            raise ValueError(f"need {self.np_steps} step models, got {len(horizon)}")
        if y_ref.shape != (self.np_steps, self.ny):
            raise ValueError(
                f"y_ref must have shape ({self.np_steps}, {self.ny}), got {y_ref.shape}")
        n = x0.shape[0]
        a, b, c = horizon.a, horizon.b, horizon.c
        if (a.shape[1:] != (n, n) or b.shape[1:] != (n, self.nu) or c.shape[1:] != (self.ny, n)
                or horizon.b_delta.shape != b.shape):
            raise ValueError("step model shapes do not match the builder")
        with np.errstate(all="ignore"):
            # Everything that does not depend on the recursion, for all steps at once: the
            # free response's input (Np, n) and the sensitivity's (Np, n, nz).
            rhs = np.empty((self.np_steps, n, 1 + self.nz))
            rhs[:, :, 0] = b @ u_prev + horizon.w
            rhs[:, :, 1:] = b @ self._held_selector + horizon.b_delta @ self._step_selector
            # One product per step carries [x_free | G] together.
            states = np.empty((self.np_steps, n, 1 + self.nz))
            z = np.zeros((n, 1 + self.nz))
            z[:, 0] = x0
            for i in range(self.np_steps):
                z = a[i] @ z + rhs[i]
                states[i] = z
            outputs = c @ states  # (Np, ny, 1 + nz)
            y_free = outputs[:, :, 0] + horizon.y_offset
            theta = outputs[:, :, 1:]
            theta_flat = theta.reshape(self.np_steps * self.ny, self.nz)
            if not (np.all(np.isfinite(y_free)) and np.all(np.isfinite(theta_flat))
                    and np.all(np.isfinite(y_ref)) and np.all(np.isfinite(u_prev))):
                return BuildResult(BuildStatus.NON_FINITE, None,
                                   "time-varying prediction or reference is not finite")
            p, q, const = self._cost_terms(y_free, theta_flat, y_ref)
        return self._problem(p, q, const, u_prev, y_free, theta_flat)

    def _cost_terms(self, y_free: FloatArray, theta: FloatArray,
                    y_ref: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """P (nz, nz), q (nz,) and the constant of the paper's cost for a prediction."""
        err = (y_free - y_ref).reshape(-1)
        q_theta = self._q_bar[:, None] * theta
        p = theta.T @ q_theta
        p = 0.5 * (p + p.T)
        p.flat[:: self.nz + 1] += self._r_bar
        q = q_theta.T @ err
        return p, q, float(err @ (self._q_bar * err))

    def _problem(self, p: FloatArray, q: FloatArray, const: float, u_prev: FloatArray,
                 y_free: FloatArray, theta: FloatArray) -> BuildResult:
        """The :class:`QpProblem` (or NON_FINITE) of assembled cost terms."""
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q)) and np.isfinite(const)):
            return BuildResult(BuildStatus.NON_FINITE, None, "condensed P or q is not finite")
        u_prev_tiled = np.concatenate([u_prev] * self.nc_steps)
        problem = QpProblem(
            p=p,
            q=q,
            du_lower=self._du_lower,
            du_upper=self._du_upper,
            u_lower=self._u_min_tiled - u_prev_tiled,
            u_upper=self._u_max_tiled - u_prev_tiled,
            cumulative=self.cumulative,
            y_free=y_free,
            theta=theta,
            error_weight_const=const,
        )
        return BuildResult(BuildStatus.OK, problem)

    def _add_terminal(self, p: FloatArray, q: FloatArray, const: float, a: FloatArray,
                      b: FloatArray, b_delta: FloatArray | None, x0: FloatArray,
                      drift: FloatArray, u_prev: FloatArray, x_terminal: FloatArray | None
                      ) -> tuple[FloatArray, FloatArray, float]:
        """P, q and the constant with the terminal term ||xi(k+Np) - xi_T||^2_{P_f} added:
        xi(k+Np) = xi_free + Theta_xi dU with x(k+Np) from the same state recursion as the
        outputs (A^m, m = 0..Np) and u(k+Np-1) = u(k-1) + sum_j du(k+j)."""
        assert self.terminal_weight is not None
        n = a.shape[0]
        npk, nc, nu = self.np_steps, self.nc_steps, self.nu
        apow = self._apow
        if apow is None or apow.shape != (npk + 1, n, n):
            apow = np.empty((npk + 1, n, n))
            self._apow = apow
        apow[0] = np.eye(n)
        for m in range(1, npk + 1):
            np.matmul(apow[m - 1], a, out=apow[m])
        asum = np.cumsum(apow[:-1], axis=0)  # asum[l-1] = sum_{m<l} A^m
        x_free = apow[npk] @ x0 + asum[npk - 1] @ drift
        theta_xi = np.zeros((n + nu, self.nz))
        for j in range(nc):
            steps = npk - j  # an increment at step j acts for Np - j steps
            s_l = asum[steps - 1] @ b
            if b_delta is not None:
                s_l = s_l + apow[steps - 1] @ b_delta
            theta_xi[:n, j * nu:(j + 1) * nu] = s_l
            theta_xi[n:, j * nu:(j + 1) * nu] = np.eye(nu)
        xi_free = np.concatenate([x_free - (np.zeros(n) if x_terminal is None else x_terminal),
                                  u_prev])
        pf = self.terminal_weight
        pf_theta = pf @ theta_xi
        p = p + theta_xi.T @ pf_theta
        p = 0.5 * (p + p.T)
        q = q + pf_theta.T @ xi_free
        return p, q, const + float(xi_free @ pf @ xi_free)

    def clip_previous_input(self, u_prev: FloatArray) -> FloatArray:
        """Project u(k-1) into [u_min, u_max] so that dU = 0 is always feasible."""
        return np.clip(u_prev, self.u_min, self.u_max)
