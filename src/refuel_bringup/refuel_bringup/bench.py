"""``refuel bench``: one benchmark command that every package extends.

A package takes part by providing a module with::

    def run_benchmarks(quick: bool) -> dict[str, float]:
        '''Metric name (with its unit as suffix: _us, _ms, _per_s, ...) -> value.'''

and by being listed in :data:`BENCHMARK_MODULES`. A listed module that does not exist yet is
"not available" (reported, not an error); a module that exists but fails to import, raises, or
returns anything but finite numbers is an error (``refuel bench`` exits 1). ``quick=True`` must
finish in seconds (CI smoke runs); metric names must be unique across modules. The machine's
load at the start and the end of the benchmarks comes with them (:func:`machine_load`).
"""

from __future__ import annotations

import enum
import importlib
import math
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TextIO

#: Modules asked for benchmarks, in order.
BENCHMARK_MODULES: tuple[str, ...] = (
    "refuel_graph.benchmarks",
    "refuel_recording.benchmarks",
    "refuel_core.benchmarks_wind",
    "refuel_sim_node.benchmarks",
    "refuel_drogue_node.benchmarks",
    "refuel_ampc_node.benchmarks",
    "refuel_sac_training.benchmarks",
    "refuel_evaluation.benchmarks",
    "refuel_bringup.benchmarks",
)


class BenchStatus(enum.Enum):
    OK = "ok"
    NOT_AVAILABLE = "not available"
    FAILED = "failed"


@dataclass(frozen=True)
class BenchOutcome:
    """Result of one benchmark module; ``elapsed_s`` is its wall time [s]."""

    module: str
    status: BenchStatus
    metrics: dict[str, float] = field(default_factory=dict)
    error: str = ""
    elapsed_s: float = 0.0


def _missing_module(exc: ModuleNotFoundError, module: str) -> bool:
    """True when ``module`` itself (or a package on its path) does not exist."""
    missing = exc.name or ""
    return bool(missing) and (module == missing or module.startswith(missing + "."))


def run_module(module: str, quick: bool) -> BenchOutcome:
    """Import ``module`` and run its ``run_benchmarks(quick)``, catching every failure."""
    start = time.perf_counter()

    def failed(message: str) -> BenchOutcome:
        return BenchOutcome(
            module, BenchStatus.FAILED, error=message, elapsed_s=time.perf_counter() - start
        )

    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if _missing_module(exc, module):
            return BenchOutcome(module, BenchStatus.NOT_AVAILABLE)
        return failed(f"import failed: {exc}")
    except Exception as exc:
        return failed(f"import failed: {type(exc).__name__}: {exc}")
    fn: Callable[[bool], object] | None = getattr(mod, "run_benchmarks", None)
    if not callable(fn):
        return failed("module has no run_benchmarks(quick)")
    try:
        raw = fn(quick)
    except Exception as exc:
        detail = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return failed(detail)
    if not isinstance(raw, dict):
        return failed(f"run_benchmarks returned {type(raw).__name__}, not a dict")
    metrics: dict[str, float] = {}
    for name, value in raw.items():
        if not isinstance(name, str) or not name:
            return failed(f"metric name {name!r} is not a non-empty string")
        if isinstance(value, bool) or not isinstance(value, int | float):
            return failed(f"metric {name} = {value!r} is not a number")
        if not math.isfinite(value):
            return failed(f"metric {name} = {value!r} is not finite")
        metrics[name] = float(value)
    return BenchOutcome(module, BenchStatus.OK, metrics, elapsed_s=time.perf_counter() - start)


def collect(
    quick: bool,
    modules: Sequence[str] = BENCHMARK_MODULES,
    progress: TextIO | None = sys.stderr,
) -> list[BenchOutcome]:
    """Run every module's benchmarks in order; progress lines go to ``progress``.

    A metric name already produced by an earlier module turns the later module into a failure.
    """
    outcomes: list[BenchOutcome] = []
    seen: dict[str, str] = {}
    for module in modules:
        if progress is not None:
            print(f"[bench] {module} ...", file=progress, flush=True)
        outcome = run_module(module, quick)
        clash = sorted(n for n in outcome.metrics if n in seen)
        if clash:
            outcome = BenchOutcome(
                module,
                BenchStatus.FAILED,
                error=f"metric names already used by {seen[clash[0]]}: {clash}",
                elapsed_s=outcome.elapsed_s,
            )
        for name in outcome.metrics:
            seen[name] = module
        if progress is not None:
            tail = f" ({outcome.elapsed_s:.1f} s)" if outcome.status is BenchStatus.OK else ""
            err = f": {outcome.error}" if outcome.error else ""
            print(f"[bench] {module}: {outcome.status.value}{tail}{err}", file=progress, flush=True)
        outcomes.append(outcome)
    return outcomes


def merged_metrics(outcomes: Sequence[BenchOutcome]) -> dict[str, float]:
    """All metrics of the successful modules, sorted by name."""
    out: dict[str, float] = {}
    for o in outcomes:
        if o.status is BenchStatus.OK:
            out.update(o.metrics)
    return dict(sorted(out.items()))


def machine_load(when: str) -> dict[str, float]:
    """The machine's load when the benchmarks ran, as metrics: ``machine_load_1min_<when>`` and
    ``machine_load_5min_<when>`` (``os.getloadavg``: runnable processes averaged over 1 and 5
    minutes) and ``machine_cpu_count`` (logical CPUs). On a shared machine a load above the CPU
    count means the wall-clock figures include waiting for a core."""
    one, five, _ = os.getloadavg()
    return {
        f"machine_load_1min_{when}": one,
        f"machine_load_5min_{when}": five,
        "machine_cpu_count": float(os.cpu_count() or 0),
    }


def format_table(outcomes: Sequence[BenchOutcome]) -> str:
    """Human-readable report: one line per metric, one per unavailable or failed module."""
    lines: list[str] = []
    width = max((len(n) for o in outcomes for n in o.metrics), default=10)
    for o in outcomes:
        if o.status is BenchStatus.OK:
            lines.append(f"{o.module}:")
            for name, value in sorted(o.metrics.items()):
                lines.append(f"  {name:<{width}}  {value:.6g}")
        elif o.status is BenchStatus.NOT_AVAILABLE:
            lines.append(f"{o.module}: not available")
        else:
            lines.append(f"{o.module}: FAILED: {o.error}")
    return "\n".join(lines)
