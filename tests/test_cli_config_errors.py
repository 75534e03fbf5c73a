"""``refuel mission`` / ``refuel launch`` on bad configuration: exit 2 and one line naming the file
or the field, never a traceback or an "internal error"; YAML 1.2 numbers in ``-p`` accepted."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

#: Exit status of a configuration error (refuel_core.params.PARAMETER_ERROR_EXIT_CODE).
EXIT_CONFIG = 2
#: Seconds one CLI call may take (it stops at the configuration, before any node starts).
CLI_TIMEOUT_S = 120.0
#: A controller name no registry knows: the mission stops after loading the scenario, so a call
#: whose scenario loaded fails on this name and not on a parameter.
UNKNOWN_CONTROLLER = "no_such_controller_for_this_test"
#: Bytes that are not UTF-8 (0xff never occurs in UTF-8), with NULs: a binary file.
BINARY_BYTES = bytes([0xFF, 0xFE, 0x00, 0x9C, 0x80, 0xC3, 0x28, 0x01]) * 32


def _refuel(cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "REFUEL_DEBUG"}
    return subprocess.run(
        [sys.executable, "-m", "refuel_bringup", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=CLI_TIMEOUT_S,
        check=False,
    )


def _assert_config_error(proc: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert proc.returncode == EXIT_CONFIG, proc.stderr
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    for needle in needles:
        assert needle in proc.stderr, proc.stderr


@pytest.mark.parametrize(
    ("name", "content", "problem"),
    [
        ("empty.yaml", b"", "is empty"),
        ("other.yaml", b"sim_node:\n  ros__parameters: {a: 1}\n", "no 'scenario' section"),
        ("no_params.yaml", b"scenario:\n  name: x\n", "ros__parameters"),
        ("list.yaml", b"- 1\n- 2\n", "top level must map node names"),
        ("random.yaml", BINARY_BYTES, "not UTF-8"),
        ("broken.yaml", b"scenario:\n  ros__parameters: {seed: [1\n", "line"),
    ],
)
def test_mission_refuses_a_bad_scenario_file_naming_it(
    tmp_path: Path, name: str, content: bytes, problem: str
) -> None:
    path = tmp_path / name
    path.write_bytes(content)
    proc = _refuel(tmp_path, "mission", str(path))
    _assert_config_error(proc, str(path), problem)


def test_mission_takes_yaml_1_2_numbers_in_overrides(tmp_path: Path) -> None:
    proc = _refuel(
        tmp_path,
        "mission",
        "default",
        "-p",
        "time_limit_s:=1e3",
        "-p",
        "control_period_s:=2e-2",
        "--controller",
        UNKNOWN_CONTROLLER,
    )
    _assert_config_error(proc, UNKNOWN_CONTROLLER)
    assert "time_limit_s" not in proc.stderr and "control_period_s" not in proc.stderr


@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf"])
def test_mission_refuses_non_finite_overrides_naming_the_field(tmp_path: Path, value: str) -> None:
    proc = _refuel(tmp_path, "mission", "default", "-p", f"time_limit_s:={value}")
    _assert_config_error(proc, "'time_limit_s'", "finite")


def test_launch_of_an_empty_file_names_it(tmp_path: Path) -> None:
    path = tmp_path / "empty.yaml"
    path.write_bytes(b"")
    _assert_config_error(_refuel(tmp_path, "launch", str(path)), str(path))


def test_launch_of_a_scenario_without_parameters_names_it(tmp_path: Path) -> None:
    path = tmp_path / "null_section.yaml"
    path.write_bytes(b"scenario:\n")
    _assert_config_error(_refuel(tmp_path, "launch", str(path)), str(path), "ros__parameters")


def test_launch_of_a_binary_file_names_it(tmp_path: Path) -> None:
    path = tmp_path / "random.yaml"
    path.write_bytes(BINARY_BYTES)
    _assert_config_error(_refuel(tmp_path, "launch", str(path)), str(path), "not UTF-8")
