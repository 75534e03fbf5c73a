"""Fuzzy PID: the cascaded PID of :mod:`refuel_baseline_node.pid` with its outer (position) gains
scheduled each tick by a Mamdani fuzzy system of the error and the error rate (the paper's
"Fuzzy PID" baseline, §1 ref. [1] and §5.3), built with scikit-fuzzy's ``skfuzzy.control``.

Inputs and outputs (per axis X, Y, Z of the tanker frame, one shared rule base)
-------------------------------------------------------------------------------
E  = clip(e / e_scale, -1, 1),   EC = clip(de/dt / ec_scale, -1, 1)       (normalised, [-1, 1])

outputs dKp, dKi, dKd in [-1, 1], applied as multipliers of the tuned PID gains::

    kp = kp0 (1 + span_kp dKp),   ki = ki0 (1 + span_ki dKi),   kd = kd0 (1 + span_kd dKd)

Membership functions (all seven terms on every universe, uniform spacing h = 1/3)
-------------------------------------------------------------------------------
=====  ==============================  =========================================
term   inputs E, EC                     outputs dKp, dKi, dKd
=====  ==============================  =========================================
NB     trapezoid (-1, -1, -1, -2/3)...  triangle (-1, -1, -2/3)
       i.e. 1 for x <= -1, falls to 0
       at -2/3
NM     triangle (-1, -2/3, -1/3)        triangle (-1, -2/3, -1/3)
NS     triangle (-2/3, -1/3, 0)         triangle (-2/3, -1/3, 0)
ZO     triangle (-1/3, 0, 1/3)          triangle (-1/3, 0, 1/3)
PS     triangle (0, 1/3, 2/3)           triangle (0, 1/3, 2/3)
PM     triangle (1/3, 2/3, 1)           triangle (1/3, 2/3, 1)
PB     trapezoid (2/3, 1, 1, 1)         triangle (2/3, 1, 1)
=====  ==============================  =========================================

(the inputs are clipped to [-1, 1] first, so the outer shoulders hold full membership for any
larger error). Inference: min for AND, max aggregation, centroid defuzzification (skfuzzy's
defaults), sampled on ``universe_points`` points.

Rule base (49 rules, each "IF E is row AND EC is column THEN dKp, dKi, dKd")
---------------------------------------------------------------------------
The rules are this project's, written from the usual heuristics for fuzzy gain scheduling
(Zhao, Tomizuka and Isaka, "Fuzzy gain scheduling of PID controllers", IEEE Trans. SMC 23(5),
1993): a large error that is still growing (E EC > 0) wants a large kp and a small kd; a large
error that is already shrinking fast wants kp back to nominal and more kd to brake before the
overshoot; ki is small while the error is large (less windup) and largest near the set point at
a low rate (to remove the wake's steady offset); a small error with a large rate (the drogue
whipping) wants damping (kd up). The table is odd-symmetric: row -E read right to left equals
row E.

dKp::

    E \\ EC  NB  NM  NS  ZO  PS  PM  PB
    NB       PB  PB  PB  PB  PM  PS  ZO
    NM       PB  PB  PM  PM  PS  ZO  NS
    NS       PM  PM  PS  PS  ZO  NS  NM
    ZO       ZO  ZO  ZO  ZO  ZO  ZO  ZO
    PS       NM  NS  ZO  PS  PS  PM  PM
    PM       NS  ZO  PS  PM  PM  PB  PB
    PB       ZO  PS  PM  PB  PB  PB  PB

dKi::

    E \\ EC  NB  NM  NS  ZO  PS  PM  PB
    NB       NB  NB  NB  NB  NB  NB  NB
    NM       NB  NB  NM  NM  NM  NM  NM
    NS       NB  NM  NM  NS  NS  ZO  ZO
    ZO       ZO  PS  PM  PB  PM  PS  ZO
    PS       ZO  ZO  NS  NS  NM  NM  NB
    PM       NM  NM  NM  NM  NM  NB  NB
    PB       NB  NB  NB  NB  NB  NB  NB

dKd::

    E \\ EC  NB  NM  NS  ZO  PS  PM  PB
    NB       NB  NB  NM  NS  ZO  PS  PM
    NM       NM  NM  NS  ZO  PS  PM  PB
    NS       NS  NS  ZO  PS  PM  PB  PB
    ZO       PB  PM  PS  ZO  PS  PM  PB
    PS       PB  PB  PM  PS  ZO  NS  NS
    PM       PB  PM  PS  ZO  NS  NM  NM
    PB       PM  PS  ZO  NS  NM  NB  NB

Lookup tables
-------------
skfuzzy's inference costs about 30 ms per evaluation on these machines (three axes per 20 ms
tick would not keep up), so the three control surfaces are evaluated once at construction, on a
``table_points`` x ``table_points`` grid of (E, EC) (one vectorised skfuzzy call, under a second),
and interpolated bilinearly each tick (:class:`FuzzySurface`). The test suite checks the table
against skfuzzy at the grid nodes (equal to round-off) and between them (within the stated
interpolation tolerance). Tables are cached per process by their parameters, and between
processes in a file beside this module (building skfuzzy's rule graph takes seconds, which every
campaign worker and every node start paid; :func:`table_cache_path`).
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
import skfuzzy as fuzz
from refuel_core.params import ParameterError, param
from skfuzzy import control as ctrl

from refuel_baseline_node.pid import PidController, PidParams
from refuel_baseline_node.reference import TrackingError

FloatArray = npt.NDArray[np.float64]

#: Linguistic terms, negative big .. positive big.
TERMS = ("NB", "NM", "NS", "ZO", "PS", "PM", "PB")
#: The three scheduled outputs, in the column order of a gain-scale array.
OUTPUTS = ("dkp", "dki", "dkd")

# Rule tables as documented above: RULES[output][row E][column EC].
_RULE_TEXT = {
    "dkp": (
        "PB PB PB PB PM PS ZO",
        "PB PB PM PM PS ZO NS",
        "PM PM PS PS ZO NS NM",
        "ZO ZO ZO ZO ZO ZO ZO",
        "NM NS ZO PS PS PM PM",
        "NS ZO PS PM PM PB PB",
        "ZO PS PM PB PB PB PB",
    ),
    "dki": (
        "NB NB NB NB NB NB NB",
        "NB NB NM NM NM NM NM",
        "NB NM NM NS NS ZO ZO",
        "ZO PS PM PB PM PS ZO",
        "ZO ZO NS NS NM NM NB",
        "NM NM NM NM NM NB NB",
        "NB NB NB NB NB NB NB",
    ),
    "dkd": (
        "NB NB NM NS ZO PS PM",
        "NM NM NS ZO PS PM PB",
        "NS NS ZO PS PM PB PB",
        "PB PM PS ZO PS PM PB",
        "PB PB PM PS ZO NS NS",
        "PB PM PS ZO NS NM NM",
        "PM PS ZO NS NM NB NB",
    ),
}
RULES: dict[str, tuple[tuple[str, ...], ...]] = {
    name: tuple(tuple(row.split()) for row in rows) for name, rows in _RULE_TEXT.items()
}


@dataclass(frozen=True)
class FuzzyParams:
    """Fuzzy scheduler (YAML group ``fuzzy_pid``: ``fuzzy``)."""

    error_scale_m: tuple[float, ...] = param(
        [3.0, 1.0, 1.0], "error at which E saturates (X, Y, Z) [m]", low=1e-3, high=100.0)
    rate_scale_mps: tuple[float, ...] = param(
        [1.5, 1.0, 1.0], "error rate at which EC saturates (X, Y, Z) [m/s]", low=1e-3, high=100.0)
    span_kp: float = param(0.5, "kp varies in kp0 (1 +- span_kp)", low=0.0, high=0.95)
    span_ki: float = param(0.8, "ki varies in ki0 (1 +- span_ki)", low=0.0, high=0.95)
    span_kd: float = param(0.5, "kd varies in kd0 (1 +- span_kd)", low=0.0, high=0.95)
    universe_points: int = param(101, "samples of each universe for skfuzzy's inference",
                                 low=21, high=2001)
    table_points: int = param(41, "grid points per axis of the precomputed surfaces",
                              low=5, high=401)

    def __post_init__(self) -> None:
        for name in ("error_scale_m", "rate_scale_mps"):
            values = getattr(self, name)
            if len(values) != 3:
                raise ParameterError(name, f"needs 3 values (X, Y, Z), got {len(values)}")
            if not all(math.isfinite(v) and v > 0.0 for v in values):
                raise ParameterError(name, "values must be positive and finite")
        for name in ("span_kp", "span_ki", "span_kd"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value < 1.0):
                raise ParameterError(name, f"must lie in [0, 1), got {value!r}")

    @property
    def spans(self) -> FloatArray:
        """(3,) [span_kp, span_ki, span_kd]."""
        return np.array([self.span_kp, self.span_ki, self.span_kd])


def _term_functions(universe: FloatArray, shoulders: bool) -> dict[str, FloatArray]:
    """Seven uniformly spaced terms on [-1, 1] (trapezoid shoulders on inputs)."""
    h = 2.0 / (len(TERMS) - 1)
    centres = [-1.0 + k * h for k in range(len(TERMS))]
    mfs: dict[str, FloatArray] = {}
    for k, (name, c) in enumerate(zip(TERMS, centres, strict=True)):
        if shoulders and k == 0:
            mfs[name] = fuzz.trapmf(universe, [-1.0, -1.0, -1.0, c + h])
        elif shoulders and k == len(TERMS) - 1:
            mfs[name] = fuzz.trapmf(universe, [c - h, 1.0, 1.0, 1.0])
        else:
            mfs[name] = fuzz.trimf(universe, [max(c - h, -1.0), c, min(c + h, 1.0)])
    return mfs


def build_control_system(universe_points: int) -> ctrl.ControlSystem:
    """The Mamdani system of the module docstring as a ``skfuzzy.control.ControlSystem``."""
    universe = np.linspace(-1.0, 1.0, universe_points)
    e = ctrl.Antecedent(universe, "e")
    ec = ctrl.Antecedent(universe, "ec")
    outs = {name: ctrl.Consequent(universe, name) for name in OUTPUTS}
    for var in (e, ec):
        for term, mf in _term_functions(universe, shoulders=True).items():
            var[term] = mf
    for name, var in outs.items():
        # skfuzzy's vectorised inference fails on a consequent term that no rule fires; a term
        # no rule uses contributes nothing to the aggregate, so leaving it out changes nothing.
        used = {term for row in RULES[name] for term in row}
        for term, mf in _term_functions(universe, shoulders=False).items():
            if term in used:
                var[term] = mf
    rules = []
    for i, e_term in enumerate(TERMS):
        for j, ec_term in enumerate(TERMS):
            consequents = [outs[name][RULES[name][i][j]] for name in OUTPUTS]
            rules.append(ctrl.Rule(e[e_term] & ec[ec_term], consequents))
    return ctrl.ControlSystem(rules)


def skfuzzy_outputs(system: ctrl.ControlSystem, e_norm: npt.ArrayLike,
                    ec_norm: npt.ArrayLike) -> FloatArray:
    """skfuzzy's inference at points (shape (N,) each, already in [-1, 1]) -> (N, 3)."""
    e_arr = np.atleast_1d(np.asarray(e_norm, dtype=float))
    ec_arr = np.atleast_1d(np.asarray(ec_norm, dtype=float))
    sim = ctrl.ControlSystemSimulation(system)
    sim.input["e"] = e_arr
    sim.input["ec"] = ec_arr
    with warnings.catch_warnings():
        # skfuzzy 0.5.0 calls np.maximum(a, b, out) positionally, which NumPy 2 deprecates;
        # the result is unaffected and the warning is the library's, not ours.
        warnings.filterwarnings("ignore", category=DeprecationWarning, module="skfuzzy")
        sim.compute()
    return np.stack([np.asarray(sim.output[name], dtype=float).reshape(-1) for name in OUTPUTS],
                    axis=1)


class FuzzySurface:
    """The three control surfaces on a regular (E, EC) grid with bilinear interpolation.

    ``table`` has shape (n, n, 3): table[i, j] = outputs at (grid[i], grid[j]).
    """

    def __init__(self, grid: FloatArray, table: FloatArray) -> None:
        if grid.ndim != 1 or table.shape != (grid.size, grid.size, len(OUTPUTS)):
            raise ValueError("fuzzy table must have shape (n, n, 3) over a grid of n points")
        self.grid = grid
        self.table = table
        self._step = float(grid[1] - grid[0])

    def __call__(self, e_norm: float, ec_norm: float) -> FloatArray:
        """Outputs (3,) at one point; inputs are clipped to [-1, 1]."""
        n = self.grid.size
        fx = (min(max(e_norm, -1.0), 1.0) + 1.0) / self._step
        fy = (min(max(ec_norm, -1.0), 1.0) + 1.0) / self._step
        i = min(int(fx), n - 2)
        j = min(int(fy), n - 2)
        tx, ty = fx - i, fy - j
        t = self.table
        top = (1.0 - ty) * t[i, j] + ty * t[i, j + 1]
        bottom = (1.0 - ty) * t[i + 1, j] + ty * t[i + 1, j + 1]
        return np.asarray((1.0 - tx) * top + tx * bottom, dtype=float)


def _compute_table(universe_points: int, table_points: int) -> FloatArray:
    """The three surfaces (n, n, 3) by skfuzzy on the (E, EC) grid of ``table_points``."""
    system = build_control_system(universe_points)
    grid = np.linspace(-1.0, 1.0, table_points)
    e_grid, ec_grid = np.meshgrid(grid, grid, indexing="ij")
    out = skfuzzy_outputs(system, e_grid.ravel(), ec_grid.ravel())
    return out.reshape(table_points, table_points, len(OUTPUTS))


def table_cache_path(universe_points: int, table_points: int) -> Path:
    """Where a computed table is kept between processes: beside this module in
    ``__pycache__`` (as Numba keeps its machine code), named by the parameters and a digest of
    this module's source and skfuzzy's version, so that any change of the rules, the terms or
    the library computes a new one."""
    source = Path(__file__)
    digest = hashlib.sha256(source.read_bytes() + fuzz.__version__.encode()).hexdigest()[:16]
    name = f"fuzzy_table_u{universe_points}_t{table_points}_{digest}.npy"
    return source.parent / "__pycache__" / name


def _store_table(path: Path, table: FloatArray) -> None:
    """Keep ``table`` at ``path`` if the folder can be written (else nothing): written whole to
    a temporary file, then renamed, since campaign workers may race to store the same table."""
    temporary: Path | None = None
    try:
        path.parent.mkdir(exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, suffix=".npy", delete=False) as f:
            temporary = Path(f.name)
            np.save(f, table, allow_pickle=False)
        os.replace(temporary, path)
    except OSError:
        if temporary is not None:
            with contextlib.suppress(OSError):
                temporary.unlink(missing_ok=True)


@functools.lru_cache(maxsize=8)
def _cached_surface(universe_points: int, table_points: int) -> FuzzySurface:
    """Computed once per machine (skfuzzy builds its rule graph for seconds), then loaded from
    :func:`table_cache_path`; a cache that cannot be read or written is computed instead."""
    path = table_cache_path(universe_points, table_points)
    shape = (table_points, table_points, len(OUTPUTS))
    table: FloatArray | None = None
    try:
        loaded = np.load(path, allow_pickle=False)
        if loaded.shape == shape and loaded.dtype == np.float64:
            table = loaded
    except (OSError, ValueError):
        table = None
    if table is None:
        table = _compute_table(universe_points, table_points)
        _store_table(path, table)
    return FuzzySurface(np.linspace(-1.0, 1.0, table_points), table)


def fuzzy_surface(params: FuzzyParams) -> FuzzySurface:
    """The precomputed surface for these parameters (computed once per process)."""
    return _cached_surface(params.universe_points, params.table_points)


class FuzzyGainScheduler:
    """A :class:`refuel_baseline_node.pid.GainScheduler`: gain multipliers (3, 3) from the
    fuzzy surfaces at each axis' normalised error and error rate."""

    def __init__(self, params: FuzzyParams) -> None:
        self.params = params
        self.surface = fuzzy_surface(params)
        self._e_scale = np.asarray(params.error_scale_m, dtype=float)
        self._ec_scale = np.asarray(params.rate_scale_mps, dtype=float)
        self._spans = params.spans

    def reset(self) -> None:
        """Stateless: nothing to forget."""

    def normalised(self, err: TrackingError) -> tuple[FloatArray, FloatArray]:
        """(E, EC), each (3,), clipped to [-1, 1]."""
        e = np.clip(err.error_m / self._e_scale, -1.0, 1.0)
        ec = np.clip(err.error_rate_mps / self._ec_scale, -1.0, 1.0)
        return e, ec

    def scales(self, err: TrackingError) -> FloatArray:
        """Multipliers (3, 3): rows X, Y, Z; columns kp, ki, kd."""
        e, ec = self.normalised(err)
        out = np.empty((3, 3))
        for axis in range(3):
            out[axis] = 1.0 + self._spans * self.surface(float(e[axis]), float(ec[axis]))
        return out


@dataclass(frozen=True)
class FuzzyPidParams:
    """Fuzzy PID (YAML group ``fuzzy_pid``): the PID cascade plus the scheduler."""

    pid: PidParams = param(PidParams(), "the scheduled PID cascade (gains are the nominal kp0..)")
    fuzzy: FuzzyParams = param(FuzzyParams(), "membership scales and gain spans")


class FuzzyPidController(PidController):
    """Cascaded PID with fuzzy-scheduled outer gains; a :class:`refuel_core.records.Controller`."""

    def __init__(self, params: FuzzyPidParams, name: str = "fuzzy_pid") -> None:
        super().__init__(params.pid, FuzzyGainScheduler(params.fuzzy), name=name)
        self.fuzzy_params = params
