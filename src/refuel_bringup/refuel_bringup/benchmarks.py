"""Lockstep node-graph benchmark for ``refuel bench`` (see refuel_bringup.bench): issue 19's
``graph_rtf``.

One ``refuel mission`` of the ``paper`` scenario (the docking phase from the 10 m handover point,
AMPC, full hose, recorded) in its own processes, as a user runs it; the figure comes from its
bag: the simulated time between the first and the last ``/clock`` message over the wall time
between their arrivals at the recorder, so start-up, discovery and readiness are left out (the
issue's "from graph-ready to the end") and the lockstep hops, serialisation and recording are
in. The graph runs on a private ROS domain (:func:`refuel_graph.testing.pick_domain_id`).

Metrics (full mode only; the quick set launches nothing):

* ``graph_rtf``: simulated seconds per wall-clock second of that run (target >= 5, goal >= 10);
* ``graph_step_ms``: wall time per control period [ms];
* ``graph_launch_s``: wall time of the whole command, start-up and evaluation included [s].
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from refuel_graph.testing import pick_domain_id
from refuel_recording.bag_reader import open_bag

#: Scenario and seed of the run (issue 19 measured the default docking scenario on 5000).
SCENARIO = "paper"
SEED = 5000
#: Longest the run may take [s] (a stall ends it after 20 s without a step anyway).
RUN_TIMEOUT_S = 600.0
#: The topic whose stamps and arrivals time the run.
CLOCK_TOPIC = "/clock"


def clock_span(bag_dir: Path) -> tuple[float, float, int]:
    """(simulated [s], wall [s], messages) between the first and the last ``/clock`` message of
    a bag: their stamps, and their arrival (log) times at the recorder."""
    stamps: list[float] = []
    arrivals: list[int] = []
    with open_bag(bag_dir) as bag:
        for m in bag.messages(topics=[CLOCK_TOPIC]):
            clock = m.message.clock
            stamps.append(clock.sec + 1e-9 * clock.nanosec)
            arrivals.append(m.log_time_ns)
    if len(stamps) < 2:
        raise RuntimeError(f"{bag_dir}: fewer than two {CLOCK_TOPIC} messages")
    return max(stamps) - min(stamps), 1e-9 * (max(arrivals) - min(arrivals)), len(stamps)


def run_benchmarks(quick: bool) -> dict[str, float]:
    """Metric name -> value (empty when ``quick``); the full run takes about half a minute."""
    if quick:
        return {}
    with tempfile.TemporaryDirectory(prefix="refuel_bench_") as tmp:
        bag_dir = Path(tmp) / "bag"
        command = [sys.executable, "-m", "refuel_bringup", "mission", SCENARIO,
                   "--seed", str(SEED), "--json", "--out", str(bag_dir)]
        start = time.perf_counter()
        # A private domain, so that no other graph on this host (another engineer's, a test's)
        # meets this one.
        env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
        done = subprocess.run(command, capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                              check=False, env=env)
        launch_s = time.perf_counter() - start
        if done.returncode != 0:
            tail = (done.stderr or "").strip().splitlines()[-3:]
            raise RuntimeError(f"refuel mission exited {done.returncode}: {' | '.join(tail)}")
        sim_s, wall_s, messages = clock_span(bag_dir)
    return {
        "graph_rtf": sim_s / wall_s,
        "graph_step_ms": 1e3 * wall_s / (messages - 1),
        "graph_launch_s": launch_s,
    }
