"""QP backends for the condensed MPC problem: Clarabel (persistent, the paper's interior-point
method) and any solver qpsolvers knows by name (``daqp``, ``osqp``, ...) for comparison.

Every backend answers with a :class:`QpSolution` value; a solver that fails, stops early, runs
past its time limit or returns NaN never raises out of :meth:`QpBackend.solve`.

Clarabel's form is  min 1/2 x'Px + q'x  s.t.  Ax + s = b,  s in K  (Goulart and Chen, "Clarabel:
An interior-point solver for conic programs with quadratic objectives", arXiv:2405.12762). The
two boxes of :class:`~refuel_ampc_node.qp.QpProblem` become one non-negative cone of 4 nz rows

    [ I; -I; L; -L ] dU + s = [ du_upper; -du_lower; u_upper; -u_lower ],   s >= 0,

whose matrix never changes, so the persistent solver only receives new P values, q and b each
cycle through ``DefaultSolver.update`` (allowed with presolve off and structural zeros kept).
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import clarabel
import numpy as np
import numpy.typing as npt
import qpsolvers
import scipy.sparse as sp

from refuel_ampc_node.qp import QpProblem

FloatArray = npt.NDArray[np.float64]

#: Default iteration cap of the interior-point method (AmpcParams.solver_max_iterations).
DEFAULT_MAX_ITERATIONS = 50
#: Name under which the persistent Clarabel backend is selected.
CLARABEL = "clarabel"


class SolveStatus(enum.Enum):
    """What a backend made of one QP."""

    SOLVED = "solved"
    #: Clarabel's AlmostSolved: reduced tolerances met (usable, then projected onto the limits).
    INACCURATE = "inaccurate"
    TIME_LIMIT = "time_limit"
    MAX_ITERATIONS = "max_iterations"
    INFEASIBLE = "infeasible"
    NUMERICAL_ERROR = "numerical_error"
    #: The solver returned a vector with NaN or Inf.
    NON_FINITE = "non_finite"
    #: The call returned a solution but took longer than the time limit (wall clock).
    SLOW = "slow"

    @property
    def usable(self) -> bool:
        """True when the solution may be applied."""
        return self in (SolveStatus.SOLVED, SolveStatus.INACCURATE)


@dataclass(frozen=True)
class QpSolution:
    """Result of one solve: increments ``du`` (nz,) or None, wall time of the solver call [s],
    iterations (0 when the solver does not report them), backend name and a short note."""

    status: SolveStatus
    du: FloatArray | None
    solve_time_s: float
    iterations: int
    solver: str
    detail: str = ""


class QpBackend(Protocol):
    """A QP solver for problems of one fixed size."""

    name: str
    time_limit_s: float

    def solve(self, problem: QpProblem) -> QpSolution:
        """Solve ``problem``; never raises for numerical trouble."""
        ...


_CLARABEL_STATUS = {
    "Solved": SolveStatus.SOLVED,
    "AlmostSolved": SolveStatus.INACCURATE,
    "MaxTime": SolveStatus.TIME_LIMIT,
    "MaxIterations": SolveStatus.MAX_ITERATIONS,
    "PrimalInfeasible": SolveStatus.INFEASIBLE,
    "AlmostPrimalInfeasible": SolveStatus.INFEASIBLE,
    "DualInfeasible": SolveStatus.INFEASIBLE,
    "AlmostDualInfeasible": SolveStatus.INFEASIBLE,
}


def _upper_triangle_pattern(n: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64],
                                             npt.NDArray[np.int64]]:
    """CSC index arrays of a dense upper triangle (n, n): indptr (n+1,), row indices, columns."""
    rows = np.concatenate([np.arange(j + 1) for j in range(n)])
    cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
    indptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])
    return indptr.astype(np.int64), rows.astype(np.int64), cols.astype(np.int64)


@dataclass
class ClarabelBackend:
    """Persistent Clarabel solver for QPs with ``n_vars`` variables and cumulative matrix L.

    ``max_iter`` is the primary limit (deterministic: the same problem gives the same answer on
    a loaded machine); ``time_limit_s`` is a wall-clock safety net that goes to Clarabel's
    ``settings.time_limit`` and is also checked against the wall time of the call (a solve that
    returns late is reported ``SLOW``); set it generously so that it never decides a result.
    ``tol`` sets the gap and feasibility tolerances: at Clarabel's default 1e-8 the increments
    next to an active bound still differ from an active-set solver's by up to 5e-5 (measured on
    random condensed MPC problems); 1e-10 brings that below 2e-6 for about one more iteration.
    ``equilibrate`` and ``iterative_refinement`` are Clarabel's Ruiz equilibration and KKT
    refinement, both off by default: on 300 QPs of the shipped closed loop
    (``python -m refuel_ampc_node.benchmarks`` loop) the solve took 0.12 ms at the median with
    both off against 0.26 ms with both on (7 iterations instead of 10), and its increments came
    closer to DAQP's active-set solution (largest difference 1.9e-5 against 1.2e-4 rad, median
    2e-11 against 6e-9): the condensed problems are already well scaled (box rows of 0 and 1,
    P from weighted predictions), and equilibrating them only moved the tolerances.
    """

    n_vars: int
    cumulative: FloatArray
    time_limit_s: float
    max_iter: int = DEFAULT_MAX_ITERATIONS
    tol: float = 1e-10
    equilibrate: bool = False
    iterative_refinement: bool = False
    name: str = CLARABEL
    _solver: Any = field(init=False, default=None, repr=False)
    _p_rows: npt.NDArray[np.int64] = field(init=False, repr=False)
    _p_cols: npt.NDArray[np.int64] = field(init=False, repr=False)
    _p_indptr: npt.NDArray[np.int64] = field(init=False, repr=False)
    _a_con: sp.csc_matrix = field(init=False, repr=False)
    _b: FloatArray = field(init=False, repr=False)
    _settings: Any = field(init=False, repr=False)
    rebuilds: int = field(init=False, default=0)

    def __post_init__(self) -> None:
        if self.n_vars < 1:
            raise ValueError(f"n_vars must be >= 1, got {self.n_vars}")
        if self.cumulative.shape != (self.n_vars, self.n_vars):
            raise ValueError("cumulative must be (n_vars, n_vars)")
        if not (math.isfinite(self.time_limit_s) and self.time_limit_s > 0.0):
            raise ValueError(f"time_limit_s must be positive and finite, got {self.time_limit_s}")
        n = self.n_vars
        self._p_indptr, self._p_rows, self._p_cols = _upper_triangle_pattern(n)
        eye = np.eye(n)
        a_dense = np.vstack([eye, -eye, self.cumulative, -self.cumulative])
        # Keep every structural entry of the (constant) constraint matrix as given.
        self._a_con = sp.csc_matrix(a_dense)
        self._b = np.zeros(4 * n)
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        # Data updates need presolve off and structural zeros kept (Clarabel docs, "Data
        # updating"); one thread because the machines have two cores and other work to do.
        settings.presolve_enable = False
        settings.input_sparse_dropzeros = False
        settings.max_threads = 1
        settings.time_limit = self.time_limit_s
        settings.max_iter = self.max_iter
        settings.tol_gap_abs = self.tol
        settings.tol_gap_rel = self.tol
        settings.tol_feas = self.tol
        settings.equilibrate_enable = self.equilibrate
        settings.iterative_refinement_enable = self.iterative_refinement
        self._settings = settings

    def _p_values(self, p: FloatArray) -> FloatArray:
        return np.ascontiguousarray(p[self._p_rows, self._p_cols])

    def _fill_b(self, problem: QpProblem) -> FloatArray:
        n = self.n_vars
        b = self._b
        b[:n] = problem.du_upper
        b[n : 2 * n] = -problem.du_lower
        b[2 * n : 3 * n] = problem.u_upper
        b[3 * n :] = -problem.u_lower
        return b

    def _new_solver(self, p_vals: FloatArray, q: FloatArray, b: FloatArray) -> Any:
        n = self.n_vars
        p_csc = sp.csc_matrix((p_vals, self._p_rows, self._p_indptr), shape=(n, n))
        self.rebuilds += 1
        return clarabel.DefaultSolver(
            p_csc, q, self._a_con, b.copy(), [clarabel.NonnegativeConeT(4 * n)], self._settings
        )

    def solve(self, problem: QpProblem) -> QpSolution:
        """Update the persistent solver with this problem's P, q, b and solve it."""
        if problem.n_vars != self.n_vars:
            raise ValueError(f"problem has {problem.n_vars} variables, backend {self.n_vars}")
        start = time.perf_counter()
        try:
            p_vals = self._p_values(problem.p)
            q = np.ascontiguousarray(problem.q)
            b = self._fill_b(problem)
            if self._solver is None:
                self._solver = self._new_solver(p_vals, q, b)
            else:
                self._solver.update(P=p_vals, q=q, b=b)
            sol = self._solver.solve()
        except (ValueError, RuntimeError, TypeError) as exc:
            # A failed update leaves the persistent object in an unknown state: start afresh
            # next cycle.
            self._solver = None
            elapsed = time.perf_counter() - start
            return QpSolution(SolveStatus.NUMERICAL_ERROR, None, elapsed, 0, self.name, str(exc))
        elapsed = time.perf_counter() - start
        status = _CLARABEL_STATUS.get(str(sol.status), SolveStatus.NUMERICAL_ERROR)
        x = np.asarray(sol.x, dtype=float)
        iterations = int(sol.iterations)
        if status.usable and not np.all(np.isfinite(x)):
            return QpSolution(SolveStatus.NON_FINITE, None, elapsed, iterations, self.name,
                              "solution has NaN/Inf")
        if status.usable and elapsed > self.time_limit_s:
            return QpSolution(SolveStatus.SLOW, None, elapsed, iterations, self.name,
                              f"took {elapsed * 1e3:.3f} ms > limit")
        return QpSolution(status, x if status.usable else None, elapsed, iterations, self.name,
                          str(sol.status))


@dataclass
class QpsolversBackend:
    """Any solver qpsolvers can call by name (dense form: P, q, G = [L; -L], h, lb, ub).

    ``settings`` are forwarded to the solver (e.g. OSQP ``eps_abs``). Solvers that take no time
    limit are still held to ``time_limit_s`` by the wall-clock check.
    """

    name: str
    time_limit_s: float
    settings: Mapping[str, Any] = field(default_factory=dict)
    _sparse: bool = field(init=False, default=False, repr=False)

    def __post_init__(self) -> None:
        # Solvers that only take sparse matrices get CSC (qpsolvers would convert and warn).
        self._sparse = self.name not in qpsolvers.dense_solvers
        if self.name not in qpsolvers.available_solvers:
            raise ValueError(
                f"QP solver {self.name!r} is not available; installed: "
                f"{qpsolvers.available_solvers}"
            )
        if not (math.isfinite(self.time_limit_s) and self.time_limit_s > 0.0):
            raise ValueError(f"time_limit_s must be positive and finite, got {self.time_limit_s}")

    def solve(self, problem: QpProblem) -> QpSolution:
        """Solve through ``qpsolvers.solve_problem``."""
        start = time.perf_counter()
        try:
            p_mat: FloatArray | sp.csc_matrix = problem.p
            g_mat: FloatArray | sp.csc_matrix = problem.g_matrix()
            if self._sparse:
                p_mat, g_mat = sp.csc_matrix(p_mat), sp.csc_matrix(g_mat)
            qp = qpsolvers.Problem(
                p_mat, problem.q, g_mat, problem.h_vector(),
                lb=problem.du_lower, ub=problem.du_upper,
            )
            sol = qpsolvers.solve_problem(qp, solver=self.name, **dict(self.settings))
        except (qpsolvers.QPError, ValueError, ArithmeticError) as exc:
            return QpSolution(SolveStatus.NUMERICAL_ERROR, None, time.perf_counter() - start, 0,
                              self.name, str(exc))
        elapsed = time.perf_counter() - start
        iterations = _iterations_of(sol.extras)
        if not sol.found or sol.x is None:
            return QpSolution(SolveStatus.NUMERICAL_ERROR, None, elapsed, iterations, self.name,
                              "solver found no solution")
        x = np.asarray(sol.x, dtype=float)
        if not np.all(np.isfinite(x)):
            return QpSolution(SolveStatus.NON_FINITE, None, elapsed, iterations, self.name,
                              "solution has NaN/Inf")
        if elapsed > self.time_limit_s:
            return QpSolution(SolveStatus.SLOW, None, elapsed, iterations, self.name,
                              f"took {elapsed * 1e3:.3f} ms > limit")
        return QpSolution(SolveStatus.SOLVED, x, elapsed, iterations, self.name)


def _iterations_of(extras: Mapping[str, Any]) -> int:
    """Best-effort iteration count from a qpsolvers ``Solution.extras`` mapping."""
    info = extras.get("info")
    for candidate in (extras.get("iter"), getattr(info, "iter", None),
                      extras.get("iterations")):
        if isinstance(candidate, int | np.integer):
            return int(candidate)
    if isinstance(info, Mapping):
        for key in ("iterations", "iter"):
            if isinstance(info.get(key), int | np.integer):
                return int(info[key])
    return 0


def make_backend(
    name: str,
    *,
    n_vars: int,
    cumulative: FloatArray,
    time_limit_s: float,
    settings: Mapping[str, Any] | None = None,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
) -> QpBackend:
    """Backend by name: ``"clarabel"`` is the persistent Clarabel solver, anything else goes
    through qpsolvers (``"daqp"``, ``"osqp"``, ...). Raises ValueError for an unknown name.
    ``max_iterations`` caps Clarabel's iterations (the deterministic limit); ``time_limit_s`` is
    the wall-clock safety net of every backend."""
    if name == CLARABEL:
        return ClarabelBackend(n_vars=n_vars, cumulative=cumulative, time_limit_s=time_limit_s,
                               max_iter=max_iterations)
    return QpsolversBackend(name=name, time_limit_s=time_limit_s, settings=dict(settings or {}))
