"""Benchmarks of the shared wind field for ``refuel bench`` (see refuel_bringup.bench).

Metrics (median over repeated timed batches, so one slow batch on a shared machine does not
dominate):

* ``wind_eval_us_25pts`` / ``wind_eval_us_10pts``: the composite field (wake + paper-level
  Dryden turbulence), validated, at 25 points (a hose) and 10 points (plant CG + span) [us];
* ``wake_eval_us_25pts``, ``dryden_eval_us_25pts``: one source alone, validated [us];
* ``dryden_build_ms``: synthesising the default 131 km turbulence field [ms];
* ``wind_field_build_ms``: building the default field (wake + turbulence) [ms];
* ``wind_kernels_load_ms``: loading the compiled evaluation kernels from Numba's cache (or
  compiling them when there is none), once per process, before the first field [ms].
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from refuel_core.tanker import TankerTrack
from refuel_core.wind import kernels
from refuel_core.wind.dryden import DrydenParams, DrydenTurbulence
from refuel_core.wind.field import WindFieldParams, build_wind_field
from refuel_core.wind.wake import BurnhamHallockWake

#: Where the sample points sit: a hose-and-receiver region 20-60 m behind the wing and 2-8 m
#: below it, as in a docking run (paper §5: approach from behind and below).
_REGION_BEHIND_M = (20.0, 60.0)
_REGION_BELOW_M = (2.0, 8.0)
_REGION_LATERAL_M = 3.0
#: Fixed seed of the benchmark's own point generator.
_POINTS_SEED = 12345


def _points(tanker: TankerTrack, n: int, t_s: float) -> np.ndarray:
    rng = np.random.default_rng(_POINTS_SEED)
    offsets = np.column_stack(
        [
            -rng.uniform(*_REGION_BEHIND_M, n),
            rng.uniform(-_REGION_LATERAL_M, _REGION_LATERAL_M, n),
            -rng.uniform(*_REGION_BELOW_M, n),
        ]
    )
    return np.array([tanker.point_ned_m(o, t_s) for o in offsets])


def _median_us(fn: Callable[[], object], calls_per_batch: int, batches: int) -> float:
    fn()
    per_call_us = []
    for _ in range(batches):
        start = time.perf_counter()
        for _ in range(calls_per_batch):
            fn()
        per_call_us.append((time.perf_counter() - start) / calls_per_batch * 1e6)
    return statistics.median(per_call_us)


def run_benchmarks(quick: bool) -> dict[str, float]:
    """Metric name -> value; ``quick`` runs about 0.3 s, the full set about 3 s."""
    calls, batches = (500, 5) if quick else (2000, 25)
    tanker = TankerTrack()
    start = time.perf_counter()
    kernels.compile_kernels()
    kernels_ms = (time.perf_counter() - start) * 1e3
    start = time.perf_counter()
    field = build_wind_field(WindFieldParams(), tanker)
    build_ms = (time.perf_counter() - start) * 1e3
    wake = field.find_source(BurnhamHallockWake)
    turbulence = field.find_source(DrydenTurbulence)
    if wake is None or turbulence is None:
        raise RuntimeError("default wind field lacks the wake or the turbulence")
    t_s = 10.0
    pts25 = _points(tanker, 25, t_s)
    pts10 = pts25[:10].copy()
    start = time.perf_counter()
    DrydenTurbulence(DrydenParams(seed=1), tanker)
    dryden_build_ms = (time.perf_counter() - start) * 1e3
    return {
        "wind_eval_us_25pts": _median_us(
            lambda: field.velocity_ned_mps(pts25, t_s), calls, batches
        ),
        "wind_eval_us_10pts": _median_us(
            lambda: field.velocity_ned_mps(pts10, t_s), calls, batches
        ),
        "wake_eval_us_25pts": _median_us(lambda: wake.velocity_ned_mps(pts25, t_s), calls, batches),
        "dryden_eval_us_25pts": _median_us(
            lambda: turbulence.velocity_ned_mps(pts25, t_s), calls, batches
        ),
        "dryden_build_ms": dryden_build_ms,
        "wind_field_build_ms": build_ms,
        "wind_kernels_load_ms": kernels_ms,
    }
