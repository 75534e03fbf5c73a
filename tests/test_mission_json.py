"""``refuel mission --json`` and ``refuel evaluate --json``: one summary object, the same from
the run and from its bag alone; the main job is the whole mission."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from refuel_bringup.cli import build_parser
from refuel_bringup.commands.evaluate import EXIT_PARTIAL_REFUSED
from refuel_evaluation.metrics import RUN_SUMMARY_KEYS, compute_metrics, trace_from_bag
from refuel_graph.testing import pick_domain_id

#: Long enough for the AMPC to dock from 10 m (about 12-14 s of sim time), short otherwise [s].
TIME_LIMIT_S = 20.0
SEED = 0
#: The keys the issue asks for, besides the run's identity.
REQUIRED_KEYS = {
    "success", "success_paper_rule", "miss_distance_m", "closure_normal_mps",
    "closure_tanker_x_mps", "rmse_m", "rmse_full_phase_m", "max_overshoot_m", "pitch_std_deg",
    "energy_rad2_s", "saturation_rate", "time_to_dock_s", "breakaway_cause", "interrupted", "bag",
}
#: The graph's and the bag's evaluation differ only by round-off (the tanker track as a float
#: read back from /tanker/odom) [relative].
SAME_VALUE_REL = 1e-9


def _cli(args: list[str], cwd: Path, env: dict[str, str] | None = None,
         timeout_s: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "refuel_bringup.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout_s)


@pytest.fixture(scope="module")
def docked(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], Path]:
    """A 10 m docking run of the AMPC with ``--json``: its stdout object and its bag."""
    workdir = tmp_path_factory.mktemp("mission_json")
    bag = workdir / "bag"
    env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
    proc = _cli(["mission", "default", "--seed", str(SEED), "--json", "--out", str(bag),
                 "-p", f"time_limit_s:={TIME_LIMIT_S}"], workdir, env)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    assert len(lines) == 1, proc.stdout[-3000:]
    # The text for a person went to stderr.
    assert "docking success:" in proc.stderr and "docking success:" not in proc.stdout
    return json.loads(lines[0]), bag


def _agree(a: Any, b: Any, key: str) -> None:
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), key
        for k in a:
            _agree(a[k], b[k], f"{key}.{k}")
    elif isinstance(a, float) and not isinstance(b, bool):
        assert b == pytest.approx(a, rel=SAME_VALUE_REL, abs=1e-12), key
    else:
        assert a == b, key


def test_mission_json_is_the_summary(docked: tuple[dict[str, Any], Path]) -> None:
    summary, bag = docked
    assert REQUIRED_KEYS <= set(summary) and set(RUN_SUMMARY_KEYS) <= set(summary)
    assert json.loads((bag / "summary.json").read_text()) == summary
    assert summary["scenario"] == "default" and summary["phase"] == "docking"
    assert summary["seed"] == SEED and summary["controller"] == "ampc"
    assert summary["outcome"] == "completed" and summary["interrupted"] is False
    assert summary["bag"] == str(bag)
    assert summary["success_paper_rule"] >= summary["success"]
    assert set(summary["rmse_m"]) == set(summary["rmse_full_phase_m"]) == {"x", "y", "z"}
    assert set(summary["max_overshoot_m"]) == {"y", "z"}
    # The AMPC docks from 10 m: every figure of a docked run is a number.
    assert summary["success"] is True and summary["breakaway_cause"] is None
    assert all(isinstance(v, float) and math.isfinite(v)
               for k in ("rmse_m", "rmse_full_phase_m", "max_overshoot_m")
               for v in summary[k].values())
    assert 0.5 <= summary["closure_normal_mps"] <= 1.5 and summary["miss_distance_m"] <= 0.3
    assert 0.0 < summary["time_to_dock_s"] <= summary["duration_s"]


def test_both_rmse_windows_are_the_metrics_windows(docked: tuple[dict[str, Any], Path]) -> None:
    """``rmse_m`` is the window from 2 s after the handover, ``rmse_full_phase_m`` the whole
    docking phase: the windowed RMSE with the window starting at the handover itself."""
    summary, bag = docked
    trace = trace_from_bag(bag)
    windowed, whole = compute_metrics(trace), compute_metrics(trace, window_start_s=0.0)
    assert summary["rmse_window_start_s"] == 2.0
    for axis in "xyz":
        assert summary["rmse_m"][axis] == pytest.approx(getattr(windowed, f"rmse_{axis}_m"))
        full = summary["rmse_full_phase_m"][axis]
        assert full == pytest.approx(getattr(whole, f"rmse_{axis}_m"))
        assert full == pytest.approx(getattr(windowed, f"rmse_full_{axis}_m"))


def test_evaluate_json_gives_the_same_object_from_the_bag(
    docked: tuple[dict[str, Any], Path], tmp_path: Path,
) -> None:
    summary, bag = docked
    proc = _cli(["evaluate", str(bag), "--json"], tmp_path, timeout_s=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1
    row = json.loads(lines[0])
    assert row["partial"] is False and row["integrity"] == "complete"
    shared = set(summary) & set(row)
    assert set(RUN_SUMMARY_KEYS) | {"rejected_inputs"} <= shared
    for key in shared:
        _agree(summary[key], row[key], key)
    # A truncated copy is still refused as partial (exit 3), with nothing on stdout.
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    mcap = next(bag.glob("*.mcap"))
    (damaged / mcap.name).write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    proc = _cli(["evaluate", str(damaged), "--json"], tmp_path, timeout_s=120)
    assert proc.returncode == EXIT_PARTIAL_REFUSED
    assert proc.stdout == "" and "Traceback" not in proc.stderr


def test_the_main_job_is_the_whole_mission() -> None:
    """``refuel mission`` without arguments flies the ``full`` scenario (rendezvous, handover,
    docking); the 10 m start is ``refuel mission default``."""
    from refuel_core.scenario import MissionPhase
    from refuel_core.scenarios import load_scenario

    args = build_parser("mission").parse_args(["mission"])
    assert args.scenario == "full" and args.json is False
    assert load_scenario(args.scenario).phase is MissionPhase.FULL
    assert load_scenario("default").phase is MissionPhase.DOCKING


def test_mission_writes_the_approach_and_timeline_plots(
    docked: tuple[dict[str, Any], Path],
) -> None:
    from refuel_core.records import Mode
    from refuel_evaluation.mission_picture import picture_from_bag

    summary, bag = docked
    for name in ("run.png", "approach.png", "timeline.png"):
        assert (bag / name).stat().st_size > 10_000, name
    picture = picture_from_bag(bag)
    trace = trace_from_bag(bag)
    # The picture's frame is the tanker's, about its reference point: differences of its points
    # are the docking errors the metrics read from the same bag.
    assert picture.t_s.shape == trace.t_s.shape
    rel = picture.probe_m - picture.drogue_m
    assert abs(rel - trace.rel_tanker_m).max() < 1e-6
    # The hose ends in the drogue; the tanker's reference point is ahead of and above it.
    assert abs(picture.hose_m[:, -1, :] - picture.drogue_m).max() < 1e-6
    assert (picture.drogue_m[:, 0] < 0.0).all() and (picture.drogue_m[:, 2] < 0.0).all()
    # A docking-phase run that docked: DOCKING, then CONTACT at the crossing, no breakaway.
    assert [s.mode for s in picture.modes] == [Mode.DOCKING, Mode.CONTACT]
    assert summary["success"] is True and picture.contact
    assert picture.crossing_t_s == pytest.approx(trace.crossing_t_s)
    assert picture.modes[1].t0_s >= picture.crossing_t_s
    assert not picture.breakaway_reason and math.isnan(picture.breakaway_t_s)
    assert len(picture.throttle) == len(picture.command_t_s) > 0


#: The streams every step of a docking-phase mission publishes (the AMPC flies it).
STEP_STREAMS = ("/receiver/state", "/receiver/odom", "/tanker/odom", "/drogue/state",
                "/drogue_pose", "/ampc/actuator_cmd", "/ampc/diagnostics",
                "/receiver/actuator_cmd", "/refuel/mode")


def test_the_bag_holds_every_stream_from_step_zero(docked: tuple[dict[str, Any], Path]) -> None:
    """The run's writers keep their history for readers that match them late (qos.RUN_STREAM,
    transient-local), so the recorder gets each stream from its first message even when a
    writer learns of the recorder's reader after the go (it lost the first 0.1-0.4 s of some
    streams on a loaded machine before)."""
    from refuel_recording.bag_reader import open_bag

    _, bag = docked
    with open_bag(bag) as b:
        receiver_steps = sorted(int(m.message.step) for m in b.messages(topics=["/receiver/state"]))
        assert receiver_steps == list(range(len(receiver_steps)))
        for topic in STEP_STREAMS:
            stamps = [m.message.header.stamp for m in b.messages(topics=[topic])]
            assert stamps, topic
            first_s = min(s.sec + s.nanosec * 1e-9 for s in stamps)
            assert first_s == 0.0, f"{topic} starts at {first_s} s"
            assert len(stamps) >= len(receiver_steps), topic
