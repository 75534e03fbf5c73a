"""One math thread per process: the campaign pool's workers run single-threaded BLAS, the node
processes the orchestrator starts get the same environment, and an explicit setting wins."""

from __future__ import annotations

import os
from pathlib import Path

from refuel_core.threads import SINGLE_THREAD_ENV, single_thread_environment
from refuel_evaluation.campaign import map_with_progress

#: Pool size of the test (the machines have two cores).
WORKERS = 2


def _blas_threads(_: int) -> list[int]:
    """Thread counts of the math libraries loaded in this (worker) process."""
    import numpy as np
    from threadpoolctl import threadpool_info

    np.ones((4, 4)) @ np.ones((4, 4))
    return [int(info["num_threads"]) for info in threadpool_info()]


def test_pool_workers_run_one_math_thread() -> None:
    results = map_with_progress(_blas_threads, list(range(2 * WORKERS)), WORKERS, "threads",
                                progress=False)
    assert all(counts and all(n == 1 for n in counts) for counts in results)


def test_node_environment_defaults_to_one_thread_and_keeps_an_explicit_setting(
        tmp_path: Path) -> None:
    from refuel_bringup.orchestration.launch_file import load
    from refuel_bringup.orchestration.process_manager import ProcessManager

    env = single_thread_environment({"PATH": "/bin", "OMP_NUM_THREADS": "3"})
    assert env["OPENBLAS_NUM_THREADS"] == "1" and env["MKL_NUM_THREADS"] == "1"
    assert env["OMP_NUM_THREADS"] == "3" and env["PATH"] == "/bin"
    launch = tmp_path / "one.yaml"
    launch.write_text("launch:\n  name: one\n  env: {MKL_NUM_THREADS: '2'}\n  nodes:\n"
                      "    - name: a\n      module: refuel_graph.demo\n",
                      encoding="utf-8")
    manager = ProcessManager(load(launch))
    spec = manager.description.nodes[0]
    node_env = manager._environment(spec)
    assert node_env["OPENBLAS_NUM_THREADS"] == os.environ.get(
        "OPENBLAS_NUM_THREADS", SINGLE_THREAD_ENV["OPENBLAS_NUM_THREADS"])
    assert node_env["MKL_NUM_THREADS"] == "2"  # the launch file's own setting
