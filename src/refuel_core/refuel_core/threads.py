"""One math thread per process.

NumPy and SciPy bring OpenBLAS, which starts one worker thread per core in every process that
loads it. The node graph runs half a dozen processes and a campaign one worker process per core,
so on these 2-core machines each process's matrix products would hand work to threads the other
processes need: the AMPC's per-run cycle p99 in a two-worker campaign read 7.0-9.8 ms with the
default threads against 3.3-4.7 ms with one (paper scenario, seeds 0-9, measured), for the same
results to the last bit (the project's matrices are small: BLAS splits none of them). One
process alone is as fast either way (AMPC benchmark cycle p50 1.09-1.10 against 1.10-1.12 ms).

An explicit setting in the caller's environment wins: these are defaults.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

#: Thread counts of the math libraries a process may load (OpenBLAS, OpenMP, MKL) [-].
SINGLE_THREAD_ENV: Mapping[str, str] = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}


def single_thread_environment(base: Mapping[str, str]) -> dict[str, str]:
    """A copy of the environment ``base`` with :data:`SINGLE_THREAD_ENV` added where ``base``
    sets nothing (for a process about to start)."""
    env = dict(base)
    for name, value in SINGLE_THREAD_ENV.items():
        env.setdefault(name, value)
    return env


def limit_math_threads() -> None:
    """Limit this running process to one math thread: the libraries it has loaded (through
    threadpoolctl) and, by the environment, those it loads later. For a pool worker forked from
    a parent that has loaded them already; an explicit environment setting is kept."""
    from threadpoolctl import threadpool_limits

    explicit = any(name in os.environ for name in SINGLE_THREAD_ENV)
    os.environ.update(single_thread_environment(os.environ))
    if not explicit:
        threadpool_limits(limits=1)
