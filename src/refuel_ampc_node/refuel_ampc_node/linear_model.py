"""Generic linear-model tools the prediction model is built from: numerical Jacobians of any
``f(x, u)``, discretisation (forward Euler, as paper §4.1, or zero-order hold), the discrete
model record, and the discrete LQR used as the last fallback.

Shapes: x (n,), u (m,), A (n, n), B (n, m).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg

FloatArray = npt.NDArray[np.float64]

#: Scaling-and-squaring target for :func:`expm_small`: the scaled matrix has 1-norm <= 0.5, where
#: the Taylor series to order EXPM_TAYLOR_ORDER has a relative truncation error below
#: 0.5^13 / 13! ≈ 2e-14 (Moler and Van Loan, "Nineteen dubious ways to compute the exponential of
#: a matrix, twenty-five years later", SIAM Review 45(1), 2003, §3 and §8).
EXPM_SCALED_NORM = 0.5
EXPM_TAYLOR_ORDER = 12
#: Paterson-Stockmeyer block size for the order-12 polynomial: powers A^1..A^4 and three Horner
#: steps in A^4, five matrix products instead of twelve (Higham, *Functions of Matrices*, SIAM
#: 2008, §4.2).
EXPM_PS_BLOCK = 4
_EXPM_TAYLOR = np.array([1.0 / math.factorial(j) for j in range(EXPM_TAYLOR_ORDER + 1)])
#: Row i: the coefficients c_{4i}..c_{4i+3} of block B_i.
_EXPM_PS_TABLE = _EXPM_TAYLOR[:EXPM_TAYLOR_ORDER].reshape(-1, EXPM_PS_BLOCK)

#: Central-difference step relative to max(1, |x_i|): the cube root of float64 epsilon
#: balances truncation (O(h^2)) against round-off (O(eps/h)) (Nocedal and Wright, *Numerical
#: Optimization*, 2nd ed., §8.1).
CENTRAL_DIFFERENCE_REL_STEP = float(np.finfo(float).eps ** (1.0 / 3.0))


class Discretisation(enum.Enum):
    """How the continuous Jacobians become the discrete model."""

    #: Forward Euler, x+ = x + dt f (paper §4.1).
    EULER = "euler"
    #: Zero-order hold on u: [A B; 0 I] = expm([Ac Bc; 0 0] dt) (Franklin, Powell and Workman,
    #: *Digital Control of Dynamic Systems*, 3rd ed., §4.3.3).
    ZOH = "zoh"


class InputHold(enum.Enum):
    """How the input moves during one period from u(k-1) to u(k)."""

    #: u(k) applied as a step at the start of the period and held (paper §4.1).
    STEP = "step"
    #: u ramps linearly from u(k-1) to u(k) over the period (first-order hold), which is what a
    #: rate-respecting command stream looks like to the plant (see controller.py).
    RAMP = "ramp"


@dataclass(frozen=True)
class DiscreteLinearModel:
    """x(k+1) = A x(k) + B u(k) + B_delta du(k) + w,  y(k) = C x(k) + y_offset,
    du(k) = u(k) - u(k-1).

    ``a`` (n, n), ``b`` (n, m), ``c`` (ny, n); ``b_delta`` (n, m) is zero for a held (step)
    input and corrects B for a ramp; ``w`` (n,) holds everything constant over the horizon that is
    not B_d d_hat (known exogenous terms; zero in the paper's form); ``y_offset`` (ny,) the
    output's value at x = 0 of a linearised nonlinear output (zero for outputs that are states);
    ``dt_s`` [s].
    """

    a: FloatArray
    b: FloatArray
    c: FloatArray
    w: FloatArray
    dt_s: float
    b_delta: FloatArray
    y_offset: FloatArray | None = None

    def output_offset(self) -> FloatArray:
        """``y_offset`` or zeros (ny,)."""
        return np.zeros(self.c.shape[0]) if self.y_offset is None else self.y_offset

    def one_step(self, x: FloatArray, u: FloatArray, du: FloatArray) -> FloatArray:
        """Prediction without disturbance A x + B u + B_delta du + w, shape (n,)."""
        return self.a @ x + self.b @ u + self.b_delta @ du + self.w

    @property
    def n_states(self) -> int:
        """n."""
        return int(self.a.shape[0])

    def is_finite(self) -> bool:
        """True when every matrix entry is finite."""
        return bool(
            np.all(np.isfinite(self.a)) and np.all(np.isfinite(self.b))
            and np.all(np.isfinite(self.c)) and np.all(np.isfinite(self.w))
            and np.all(np.isfinite(self.b_delta))
            and (self.y_offset is None or bool(np.all(np.isfinite(self.y_offset))))
        )


@dataclass(frozen=True)
class ModelStack:
    """k discrete models stacked along a first axis: the steps of a time-varying prediction
    (step i: x(k+i+1) = A_i x(k+i) + B_i u(k+i) + B_delta_i du(k+i) + w_i and
    y(k+i+1) = C_i x(k+i+1) + y_offset_i) or the points of one batched linearisation.

    ``a`` (k, n, n), ``b`` (k, n, m), ``b_delta`` (k, n, m), ``w`` (k, n), ``c`` (k, ny, n),
    ``y_offset`` (k, ny), ``dt_s`` [s]. Arrays, not a list of records, because every user (the
    condensing, the rollout of the shifted plan) works on all steps at once or indexes them.
    """

    a: FloatArray
    b: FloatArray
    b_delta: FloatArray
    w: FloatArray
    c: FloatArray
    y_offset: FloatArray
    dt_s: float

    @classmethod
    def of_models(cls, models: Sequence[DiscreteLinearModel]) -> ModelStack:
        """The stack of ``models`` (at least one; all of one size)."""
        if not models:
            raise ValueError("a model stack needs at least one model")
        return cls(np.stack([m.a for m in models]), np.stack([m.b for m in models]),
                   np.stack([m.b_delta for m in models]), np.stack([m.w for m in models]),
                   np.stack([m.c for m in models]),
                   np.stack([m.output_offset() for m in models]), models[0].dt_s)

    @classmethod
    def repeated(cls, model: DiscreteLinearModel, k: int) -> ModelStack:
        """``model`` for each of ``k`` steps (a time-invariant horizon)."""
        return cls.of_models([model] * k)

    def __len__(self) -> int:
        return int(self.a.shape[0])

    def take(self, indices: npt.NDArray[np.intp]) -> ModelStack:
        """The models at ``indices`` (j,), in that order (repeats allowed)."""
        return ModelStack(self.a[indices], self.b[indices], self.b_delta[indices],
                          self.w[indices], self.c[indices], self.y_offset[indices], self.dt_s)

    def with_disturbance(self, d: FloatArray) -> ModelStack:
        """The same models with ``d`` (n,) added to every w (B_d = I: the observer's d_hat)."""
        return ModelStack(self.a, self.b, self.b_delta, self.w + d, self.c, self.y_offset,
                          self.dt_s)

    def model(self, i: int) -> DiscreteLinearModel:
        """Model i as a record."""
        return DiscreteLinearModel(self.a[i], self.b[i], self.c[i], self.w[i], self.dt_s,
                                   self.b_delta[i], self.y_offset[i])

    def finite(self) -> npt.NDArray[np.bool_]:
        """Per model (k,): whether all its entries are finite."""
        return np.asarray(
            np.isfinite(self.a).all(axis=(1, 2)) & np.isfinite(self.b).all(axis=(1, 2))
            & np.isfinite(self.b_delta).all(axis=(1, 2)) & np.isfinite(self.w).all(axis=1)
            & np.isfinite(self.c).all(axis=(1, 2)) & np.isfinite(self.y_offset).all(axis=1),
            dtype=bool)


def finite_difference_jacobians(
    f: Callable[[FloatArray, FloatArray], FloatArray],
    x: FloatArray,
    u: FloatArray,
    rel_step: float = CENTRAL_DIFFERENCE_REL_STEP,
) -> tuple[FloatArray, FloatArray]:
    """Central-difference Jacobians (df/dx (n, n), df/du (n, m)) of ``f(x, u) -> (n,)``."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    n, m = x.size, u.size
    a = np.empty((n, n))
    b = np.empty((n, m))
    for i in range(n):
        h = rel_step * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        a[:, i] = (f(xp, u) - f(xm, u)) / (2.0 * h)
    for j in range(m):
        h = rel_step * max(1.0, abs(u[j]))
        up, um = u.copy(), u.copy()
        up[j] += h
        um[j] -= h
        b[:, j] = (f(x, up) - f(x, um)) / (2.0 * h)
    return a, b


def expm_small(m: FloatArray) -> FloatArray:
    """Matrix exponential of a small square matrix (n, n) by scaling and squaring with a Taylor
    series (:func:`expm_small_many` of one matrix).

    Used instead of ``scipy.linalg.expm`` because, on these 2-core machines, SciPy's bundled
    multithreaded OpenBLAS turns each 21 x 21 exponential into about 8 ms of thread hand-over
    (measured; 0.04 ms single-threaded), which alone would break the 2 ms cycle budget. Accuracy:
    see :data:`EXPM_SCALED_NORM`; ``tests/test_ampc_linearisation.py`` checks it against SciPy.
    """
    return expm_small_many(np.asarray(m, dtype=float)[None])[0]


def expm_small_many(m: FloatArray) -> FloatArray:
    """Matrix exponentials (k, n, n) of a stack of k small square matrices (k, n, n).

    Each matrix gets its own number of squarings (those of one matrix alone, so a stack gives
    the same values as one call per matrix); the Taylor terms and squarings run as stacked
    matrix products, one interpreter round trip for the whole stack."""
    k, n = m.shape[0], m.shape[-1]
    if n == 0 or k == 0:
        return np.broadcast_to(np.eye(n), m.shape).copy()
    norms = np.abs(m).sum(axis=1).max(axis=1)
    squarings = np.zeros(k, dtype=int)
    positive = norms > EXPM_SCALED_NORM
    squarings[positive] = np.ceil(np.log2(norms[positive] / EXPM_SCALED_NORM))
    scaled = m / (2.0 ** squarings)[:, None, None]
    a2 = scaled @ scaled
    powers = np.stack([np.broadcast_to(np.eye(n), m.shape), scaled, a2, a2 @ scaled])
    a4 = a2 @ a2
    # sum_j c_j A^j = B_0 + A^4 (B_1 + A^4 (B_2 + A^4 c_12 I)), B_i = sum_{l<4} c_{4i+l} A^l:
    # all B_i in one product of the coefficient table with the stacked powers.
    blocks = (_EXPM_PS_TABLE @ powers.reshape(EXPM_PS_BLOCK, -1)).reshape(
        (-1,) + m.shape)
    result = blocks[-1] + _EXPM_TAYLOR[EXPM_TAYLOR_ORDER] * a4
    for block in blocks[-2::-1]:
        result = block + a4 @ result
    most = int(squarings.max())
    if int(squarings.min()) == most:
        for _ in range(most):
            result = result @ result
        return result
    for done in range(most):
        result = np.where((squarings > done)[:, None, None], result @ result, result)
    return result


def discretise(
    a_c: FloatArray, b_c: FloatArray, dt_s: float, method: Discretisation,
    hold: InputHold = InputHold.STEP, offset: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Discrete (A, B, B_delta, w) of x' = Ac x + Bc u (+ offset) for step ``dt_s`` [s].

    ``offset`` (n,) is a constant term held over the step (w is zero without it).
    EULER: A = I + dt Ac, B = dt Bc, w = dt offset; with a ramp the period's mean input
    u(k-1) + du/2 is used, i.e. B_delta = -B/2. ZOH: exact for the hold. For the ramp
    u(t) = u(k-1) + du t/dt the exponential of [[Ac, Bc, 0], [0, 0, I], [0, 0, 0]] dt has
    Gamma_0 (the ZOH B) in block (0, 1) and Gamma_2 in block (0, 2), and
    x(k+1) = A x + Gamma_0 u(k-1) + (Gamma_2 / dt) du, so B_delta = Gamma_2 / dt - Gamma_0
    (Franklin, Powell and Workman, §6.3.2, triangle hold); the offset rides along as one more
    held column of the same exponential.
    """
    n = b_c.shape[0]
    w_col = np.zeros(n) if offset is None else np.asarray(offset, dtype=float)
    a, b, b_delta, w = discretise_many(
        np.asarray(a_c, dtype=float)[None], np.asarray(b_c, dtype=float)[None], dt_s, method,
        hold, w_col[None])
    return a[0], b[0], b_delta[0], w[0]


def discretise_many(
    a_c: FloatArray, b_c: FloatArray, dt_s: float, method: Discretisation,
    hold: InputHold, offset: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """:func:`discretise` of k models at once: a_c (k, n, n), b_c (k, n, m), offset (k, n);
    returns A (k, n, n), B (k, n, m), B_delta (k, n, m), w (k, n)."""
    k, n, m = b_c.shape
    if method is Discretisation.EULER:
        b = dt_s * b_c
        b_delta = -0.5 * b if hold is InputHold.RAMP else np.zeros((k, n, m))
        return np.eye(n)[None] + dt_s * a_c, b, b_delta, dt_s * offset
    ramp = hold is InputHold.RAMP
    size = n + m + (m if ramp else 0) + 1
    block = np.zeros((k, size, size))
    block[:, :n, :n] = a_c * dt_s
    block[:, :n, n:n + m] = b_c * dt_s
    if ramp:
        block[:, n:n + m, n + m:n + 2 * m] = np.eye(m) * dt_s
    block[:, :n, -1] = offset * dt_s
    phi = expm_small_many(block)
    gamma0 = phi[:, :n, n:n + m]
    b_delta = (phi[:, :n, n + m:n + 2 * m] / dt_s - gamma0 if ramp
               else np.zeros((k, n, m)))
    return phi[:, :n, :n], gamma0, b_delta, phi[:, :n, -1]


def discrete_lqr_gain(
    a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray
) -> FloatArray | None:
    """Infinite-horizon discrete LQR gain K (m, n), u = -K x, from the discrete algebraic Riccati
    equation (Franklin, Powell and Workman, §9.3); None when the equation has no stabilising
    solution or the result is not finite (the caller keeps its previous gain)."""
    try:
        p = scipy.linalg.solve_discrete_are(a, b, q, r)
        k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(k)):
        return None
    # A gain that does not stabilise the design model is no fallback.
    if np.max(np.abs(np.linalg.eigvals(a - b @ k))) >= 1.0:
        return None
    return np.asarray(k, dtype=float)


def increment_lqr_terminal_weight(
    a: FloatArray, b: FloatArray, q: FloatArray, r: FloatArray
) -> FloatArray | None:
    """Infinite-horizon cost-to-go P (n+m, n+m) of the increment-weighted LQ problem, the MPC's
    terminal weight; None when the Riccati equation has no stabilising solution.

    The MPC penalises increments, not inputs, so its tail is an LQ problem on the velocity-form
    state xi = [x; u(k-1)] with input du (Maciejowski, *Predictive Control with Constraints*,
    2002, §2.4 and §6.2; Rawlings, Mayne and Diehl, *Model Predictive Control*, 2nd ed., 2017,
    §2.5: a terminal cost equal to the unconstrained infinite-horizon cost makes the finite
    horizon cost a Lyapunov function of the nominal closed loop)::

        xi(k+1) = [[A, B], [0, I]] xi(k) + [[B], [I]] du(k),   stage cost x'Qx + du'R du.

    The MPC's cost already weights the horizon's last output, so the weight returned is the
    Riccati solution P less that stage's own weight, P - blockdiag(Q, 0) = (A - BK)'P(A - BK) +
    K'RK (positive semidefinite): the cost of every step after the horizon. ``a`` (n, n), ``b``
    (n, m), ``q`` (n, n) positive semidefinite, ``r`` (m, m) positive definite."""
    n, m = b.shape
    a_aug = np.block([[a, b], [np.zeros((m, n)), np.eye(m)]])
    b_aug = np.vstack([b, np.eye(m)])
    q_aug = np.zeros((n + m, n + m))
    q_aug[:n, :n] = q
    try:
        p = scipy.linalg.solve_discrete_are(a_aug, b_aug, q_aug, r)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(p)):
        return None
    tail = p - q_aug
    return np.asarray(0.5 * (tail + tail.T), dtype=float)
