"""The ROS 2 launch files' ROS-independent half (refuel_bringup.ros2_launch): the same command
lines as ``refuel mission`` (modulo the run identity, the bag's time stamp and the resolved
scenario's temp folder), the start gate last, and both launch files compile."""

from __future__ import annotations

import argparse
import py_compile
import re
import sys
from pathlib import Path

import pytest
from refuel_bringup.commands import mission
from refuel_bringup.orchestration.launch_file import LaunchDescription
from refuel_bringup.ros2_launch import START_GATE_NAME, mission_description, process_commands

from refuel_bringup import orchestration

LAUNCH_DIR = Path(__file__).resolve().parents[1] / "src" / "refuel_bringup" / "launch"
RUN_ID = re.compile(r"run_id:=\d+|--run-id \d+")
STAMP = re.compile(r"_\d{8}T\d{6}Z")


class _CapturedError(Exception):
    def __init__(self, description: LaunchDescription) -> None:
        super().__init__("captured")
        self.description = description


class _FakeManager:
    def __init__(self, description: LaunchDescription, stdout: object = None) -> None:
        self.description = description

    def __enter__(self) -> _FakeManager:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def run(self) -> int:
        raise _CapturedError(self.description)


def _refuel_mission(monkeypatch: pytest.MonkeyPatch, argv: list[str]) -> LaunchDescription:
    parser = argparse.ArgumentParser()
    mission.add_arguments(parser)
    monkeypatch.setattr(orchestration, "ProcessManager", _FakeManager)
    with pytest.raises(_CapturedError) as caught:
        mission.run(parser.parse_args(argv))
    return caught.value.description


def _normal(line: str, folder: str) -> str:
    return STAMP.sub("_STAMP", RUN_ID.sub("RUN", line.replace(folder, "TMP")))


@pytest.mark.parametrize(
    ("argv", "seed", "controller", "realtime"),
    [(["full"], "", "", False), (["default", "--seed", "3", "--controller", "pid",
                                  "--realtime"], "3", "pid", True)],
)
def test_same_command_lines_as_refuel_mission(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path, argv: list[str], seed: str,
    controller: str, realtime: bool,
) -> None:
    expected = _refuel_mission(monkeypatch, argv)
    assert expected.source is not None
    from refuel_bringup.ros2_launch import scenario_overrides

    ours = mission_description(
        argv[0], tmp_path, scenario_overrides(seed, controller), realtime=realtime
    )
    processes = process_commands(ours, sys.executable)
    assert processes[-1].name == START_GATE_NAME
    got = [_normal(" ".join(p.cmd), str(tmp_path)) for p in processes[:-1]]
    want = [
        _normal(" ".join(n.command(sys.executable)), str(expected.source.parent))
        for n in expected.nodes
    ]
    assert got == want
    assert (tmp_path / expected.source.name).read_text() != ""


def test_start_gate_waits_for_every_node_and_the_recorder(tmp_path: Path) -> None:
    description = mission_description("default", tmp_path)
    gate = process_commands(description, sys.executable)[-1]
    run_id = dict(description.nodes[0].parameters)["run_id"]
    assert gate.cmd[:3] == (sys.executable, "-m", "refuel_bringup.start_gate")
    assert ("--run-id", str(run_id)) == gate.cmd[3:5]
    for node in description.nodes:
        assert f"/{node.name}" in gate.cmd
    assert gate.cmd[gate.cmd.index("--recorder") + 1] == "/recorder_node"


def test_record_false_leaves_the_recorder_out(tmp_path: Path) -> None:
    description = mission_description("default", tmp_path, record=False)
    names = [p.name for p in process_commands(description, sys.executable)]
    assert "recorder_node" not in names and START_GATE_NAME in names


@pytest.mark.parametrize("name", ["mission.launch.py", "refuel_demo.launch.py"])
def test_launch_files_compile(name: str, tmp_path: Path) -> None:
    py_compile.compile(str(LAUNCH_DIR / name), cfile=str(tmp_path / "out.pyc"), doraise=True)
