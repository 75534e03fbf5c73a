"""End to end: `refuel mission` flies the node graph (separate processes over DDS, lockstep),
records a bag, evaluates it; the in-process runner gives the same trajectory for the seed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from refuel_bringup.commands.evaluate import EXIT_PARTIAL_REFUSED
from refuel_core.scenarios import load_scenario
from refuel_evaluation.metrics import compute_metrics, trace_from_bag
from refuel_graph.testing import pick_domain_id
from refuel_mission.inprocess import run_docking
from refuel_mission.registry import make_controller

TIME_LIMIT_S = 3.0
CONTROL_PERIOD_S = 0.02
#: Graph and in-process runs may differ only by floating-point summation order [m].
SAME_TRAJECTORY_TOL_M = 1e-9


@pytest.fixture(scope="module")
def mission_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    workdir = tmp_path_factory.mktemp("mission")
    env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
    cmd = [
        sys.executable,
        "-m",
        "refuel_bringup.cli",
        "mission",
        "default",
        "--seed",
        "3",
        "--controller",
        "pid",
        "-p",
        f"time_limit_s:={TIME_LIMIT_S}",
    ]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "docking success:" in proc.stdout
    bags = sorted((workdir / "bags").glob("default_seed3_*"))
    assert len(bags) == 1
    return bags[0]


def test_mission_records_every_step(mission_bag: Path) -> None:
    trace = trace_from_bag(mission_bag)
    steps = round(TIME_LIMIT_S / CONTROL_PERIOD_S) + 1
    assert len(trace.t_s) == steps
    assert np.allclose(np.diff(trace.t_s), CONTROL_PERIOD_S, atol=1e-9)
    # One command per step (the last step's command is published but never flown).
    assert len(trace.command_t_s) in (steps - 1, steps)
    summary = json.loads((mission_bag / "summary.json").read_text())
    assert summary["seed"] == 3 and summary["controller"] == "pid"
    assert summary["duration_s"] == pytest.approx(TIME_LIMIT_S)


def test_graph_and_in_process_runs_match(mission_bag: Path) -> None:
    scenario = load_scenario(
        "default", ("seed:=3", "docking_controller:=pid", f"time_limit_s:={TIME_LIMIT_S}")
    )
    # The graph's baseline_node reads config/baseline_node.yaml; make_controller reads the same.
    local = run_docking(scenario, make_controller("pid", scenario))
    graph = trace_from_bag(mission_bag)
    assert local.trace.t_s.shape == graph.t_s.shape
    assert np.max(np.abs(local.trace.rel_tanker_m - graph.rel_tanker_m)) < SAME_TRAJECTORY_TOL_M
    flown = len(local.trace.surfaces_cmd_rad)
    assert np.max(np.abs(local.trace.surfaces_cmd_rad - graph.surfaces_cmd_rad[:flown])) < 1e-12
    m_local, m_graph = compute_metrics(local.trace), compute_metrics(graph)
    assert m_local.rmse_y_m == pytest.approx(m_graph.rmse_y_m, abs=1e-9)
    # The start offset follows the seed: 10 m behind the drogue within the configured spread.
    assert -11.5 < graph.rel_tanker_m[0, 0] < -8.5


def test_evaluate_command_replays_the_bag(mission_bag: Path, tmp_path: Path) -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "refuel_bringup.cli",
            "evaluate",
            str(mission_bag),
            "--json",
            "--plot",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    row = json.loads(proc.stdout.splitlines()[0])
    summary = json.loads((mission_bag / "summary.json").read_text())
    assert row["rmse_m"]["y"] == pytest.approx(summary["rmse_m"]["y"])
    assert (mission_bag / "run.png").stat().st_size > 10_000
    # A truncated copy of the bag is refused as partial (exit 3), not scored, not a traceback.
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    mcap = next(mission_bag.glob("*.mcap"))
    (damaged / mcap.name).write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    proc = subprocess.run(
        [sys.executable, "-m", "refuel_bringup.cli", "evaluate", str(damaged)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == EXIT_PARTIAL_REFUSED
    assert "Traceback" not in proc.stdout + proc.stderr
    assert "truncated" in proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def sensed_mission_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same mission with the controllers seeing the drogue through the modest sensing."""
    workdir = tmp_path_factory.mktemp("sensed_mission")
    env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
    cmd = [sys.executable, "-m", "refuel_bringup.cli", "mission", "default", "--seed", "3",
           "--controller", "pid", "-p", f"time_limit_s:={TIME_LIMIT_S}",
           "-p", "sensing.preset:=modest"]
    proc = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    bags = sorted((workdir / "bags").glob("default_seed3_*"))
    assert len(bags) == 1
    return bags[0]


def test_the_controllers_fly_the_measured_drogue_in_graph_and_in_process(
    sensed_mission_bag: Path, mission_bag: Path,
) -> None:
    """With sensing on, drogue_node publishes /drogue/measured (the probe tip now plus the
    drogue's offset from it one period ago, plus 2 cm of noise), the controller flies it (its
    commands differ from the truth run's), and the in-process runner, measuring with the same
    seed, flies the same trajectory."""
    from refuel_core.frames import enu_to_ned
    from refuel_core.sensing import PRESET_VALUES, SensingPreset
    from refuel_recording.bag_reader import open_bag

    truth: dict[int, np.ndarray] = {}
    measured: dict[int, np.ndarray] = {}
    tip: dict[int, np.ndarray] = {}
    with open_bag(sensed_mission_bag) as bag:
        assert "/drogue/measured" in bag.topics
        for m in bag.messages(topics=["/drogue/state", "/drogue/measured", "/receiver/state"]):
            if m.topic == "/receiver/state":
                p = m.message.probe_tip_map_m
                tip[int(m.message.step)] = enu_to_ned([p.x, p.y, p.z])
                continue
            p = m.message.position_map_m
            (truth if m.topic == "/drogue/state" else measured)[int(m.message.step)] = (
                enu_to_ned([p.x, p.y, p.z]))
    steps = [k for k in sorted(measured) if k >= 1 and {k - 1, k} <= set(truth) & set(tip)]
    assert len(steps) >= round(TIME_LIMIT_S / CONTROL_PERIOD_S) - 1
    noise = np.array([measured[k] - (tip[k] + truth[k - 1] - tip[k - 1]) for k in steps])
    sigma = PRESET_VALUES[SensingPreset.MODEST][0]
    # About 450 samples: the sample sigma is within 20 % of the preset's.
    assert np.allclose(noise.std(axis=0), sigma, rtol=0.2)
    scenario = load_scenario("default", ("seed:=3", "docking_controller:=pid",
                                         f"time_limit_s:={TIME_LIMIT_S}",
                                         "sensing.preset:=modest"))
    local = run_docking(scenario, make_controller("pid", scenario))
    graph = trace_from_bag(sensed_mission_bag)
    assert np.max(np.abs(local.trace.rel_tanker_m - graph.rel_tanker_m)) < SAME_TRAJECTORY_TOL_M
    flown = len(local.trace.surfaces_cmd_rad)
    assert np.max(np.abs(local.trace.surfaces_cmd_rad - graph.surfaces_cmd_rad[:flown])) < 1e-12
    unsensed = trace_from_bag(mission_bag)
    assert np.max(np.abs(graph.surfaces_cmd_rad[:flown] - unsensed.surfaces_cmd_rad[:flown])) > 1e-4
