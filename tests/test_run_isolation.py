"""A hostile domain: foreign writers on our topics never fly the aircraft, and are counted.

A graph run (``refuel mission``, PID from the 10 m point) is flown while a foreign node on the
same domain answers every receiver state with its own commands on ``/receiver/actuator_cmd``
(a well-formed one naming a controller, NaN, 1e300; it copies the step, as a careless tool
would, but knows nothing of the run's identity), echoes foreign commands on the controllers'
topics and sends garbage on ``/drogue/state``. The run's trajectory equals the in-process run's
exactly, and the nodes' ``/diagnostics`` in the bag count the refusals.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from refuel_bringup.cli_errors import EXIT_DOMAIN_BUSY
from refuel_core.scenarios import load_scenario
from refuel_evaluation.faults.isolation import CONTROLLER as INTRUDER_CONTROLLER
from refuel_evaluation.faults.isolation import intruding
from refuel_evaluation.metrics import rejections_from_bag, trace_from_bag
from refuel_graph.testing import pick_domain_id
from refuel_mission.inprocess import run_docking, run_mission
from refuel_mission.registry import make_controller

SEED = 31337
TIME_LIMIT_S = 4.0
#: Graph and in-process runs may differ only by floating-point summation order [m].
SAME_TRAJECTORY_TOL_M = 1e-9


def test_foreign_writers_never_fly_the_receiver(tmp_path: Path) -> None:
    domain = pick_domain_id()
    # The fault suite's foreign node (well-formed, NaN and huge commands, forged PID commands,
    # garbage drogue states, answering every receiver state).
    assert INTRUDER_CONTROLLER == "pid"
    with intruding(domain) as intruder:
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        cmd = [sys.executable, "-m", "refuel_bringup.cli", "mission", "default", "--seed",
               str(SEED), "--controller", "pid", "-p", f"time_limit_s:={TIME_LIMIT_S}"]
        proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=240)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    sent = intruder.sent
    assert sent["command"] > 10, sent
    bag = sorted((tmp_path / "bags").glob(f"default_seed{SEED}_*"))[0]
    graph = trace_from_bag(bag)
    scenario = load_scenario(
        "default", (f"seed:={SEED}", "docking_controller:=pid", f"time_limit_s:={TIME_LIMIT_S}")
    )
    local = run_docking(scenario, make_controller("pid", scenario))
    assert local.trace.t_s.shape == graph.t_s.shape
    assert np.max(np.abs(local.trace.rel_tanker_m - graph.rel_tanker_m)) < SAME_TRAJECTORY_TOL_M
    flown = len(local.trace.surfaces_cmd_rad)
    assert np.max(np.abs(local.trace.surfaces_cmd_rad - graph.surfaces_cmd_rad[:flown])) < 1e-12
    rejected = rejections_from_bag(bag)
    # The sim refused the intruder's commands (another run), the mode switch its forged PID
    # commands and drogue states, the controller its drogue states.
    assert rejected["sim_node"]["foreign_run"] >= sent["command"] // 2
    assert rejected["mode_switch_node"]["foreign_run"] > 0
    assert rejected["baseline_node"]["foreign_run"] > 0
    # The run's summary shows them too, as printed.
    summary = json.loads((bag / "summary.json").read_text())
    assert summary["rejected_inputs"] == rejected
    assert "rejected inputs:" in proc.stdout


#: Simulated time of the first graph of the domain-busy test [s]: the SAC rendezvous from the
#: observation area, stopped by the time limit before any handover (about 15 s) so that it
#: cannot end early (a docking-phase run can end at its first crossing), and so that it still
#: flies while the second launch starts and looks at the domain (several seconds of wall time).
BUSY_FIRST_LIMIT_S = 12.0


def test_a_second_graph_on_the_domain_refuses_to_start(tmp_path: Path) -> None:
    """Two ``refuel mission`` runs on one domain, the second started once the first flies:
    the first flies on undisturbed (its trajectory is the in-process one), the second exits
    with EXIT_DOMAIN_BUSY naming the domain and records nothing."""
    domain = pick_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    first_limit = f"time_limit_s:={BUSY_FIRST_LIMIT_S}"
    first_cmd = [sys.executable, "-m", "refuel_bringup.cli", "mission", "full", "--seed",
                 str(SEED), "-p", first_limit, "--out", str(tmp_path / "first")]
    first = subprocess.Popen(first_cmd, cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    try:
        assert first.stdout is not None
        for line in first.stdout:
            if "graph ready" in line:
                break
        second = subprocess.run(
            [sys.executable, "-m", "refuel_bringup.cli", "mission", "default", "--seed", "3",
             "--controller", "pid", "-p", f"time_limit_s:={TIME_LIMIT_S}", "--out",
             str(tmp_path / "second")],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120,
        )
        rest, _ = first.communicate(timeout=240)
    finally:
        if first.poll() is None:
            first.kill()
    assert second.returncode == EXIT_DOMAIN_BUSY, second.stdout[-2000:] + second.stderr[-2000:]
    assert f"ROS_DOMAIN_ID={domain}" in second.stdout + second.stderr
    assert not (tmp_path / "second").exists()
    assert first.returncode == 0, rest[-3000:]
    graph = trace_from_bag(tmp_path / "first")
    scenario = load_scenario("full", (f"seed:={SEED}", first_limit))
    local = run_mission(scenario, make_controller("ampc", scenario),
                        make_controller("sac", scenario))
    assert not local.trace.crossed and local.trace.t_s[-1] >= BUSY_FIRST_LIMIT_S - 0.05
    assert np.max(np.abs(local.trace.rel_tanker_m - graph.rel_tanker_m)) < SAME_TRAJECTORY_TOL_M


def test_two_graphs_started_together_never_mix(tmp_path: Path) -> None:
    """Two ``refuel mission`` runs started at the same moment on one domain: neither hangs;
    each either flies its own run undisturbed (trajectory equal to its in-process run) or gives
    way with EXIT_DOMAIN_BUSY, and at least one flies."""
    domain = pick_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    limit = f"time_limit_s:={TIME_LIMIT_S}"
    seeds = (SEED, SEED + 1)
    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "refuel_bringup.cli", "mission", "default", "--seed",
             str(seed), "--controller", "pid", "-p", limit, "--out", str(tmp_path / str(seed))],
            cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )
        for seed in seeds
    ]
    outputs = [p.communicate(timeout=300)[0] for p in procs]
    flown = 0
    for seed, proc, output in zip(seeds, procs, outputs, strict=True):
        assert proc.returncode in (0, EXIT_DOMAIN_BUSY), output[-3000:]
        if proc.returncode != 0:
            continue
        flown += 1
        graph = trace_from_bag(tmp_path / str(seed))
        scenario = load_scenario("default", (f"seed:={seed}", "docking_controller:=pid", limit))
        local = run_docking(scenario, make_controller("pid", scenario))
        assert local.trace.t_s.shape == graph.t_s.shape
        assert np.max(np.abs(local.trace.rel_tanker_m - graph.rel_tanker_m)) < (
            SAME_TRAJECTORY_TOL_M)
    assert flown >= 1
