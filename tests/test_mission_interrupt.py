"""`refuel mission` interrupted: SIGINT at a seeded random moment of the run exits 130, the
summary says interrupted (no docking result), the bag is closed and complete up to the stop;
`--out` chooses the bag folder and refuses a non-empty one."""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from refuel_bringup.cli_errors import EXIT_INTERRUPTED, EXIT_USAGE
from refuel_graph.testing import pick_domain_id

from refuel_recording import open_bag

#: Seed of the moment of the interrupt.
INTERRUPT_SEED = 17
#: Window after the graph is ready in which the SIGINT comes [s of wall time].
INTERRUPT_WINDOW_S = (0.5, 2.5)
#: Simulated time limit, never reached before the interrupt [s].
LONG_RUN_S = 120.0
START_TIMEOUT_S = 120.0
END_TIMEOUT_S = 60.0
#: The lockstep topics of a baseline docking run (each must be in the bag).
LOCKSTEP_TOPICS = ("/receiver/state", "/drogue/state", "/pid/actuator_cmd",
                   "/receiver/actuator_cmd", "/refuel/mode", "/clock")


def _cli(*args: str, cwd: Path, env: dict[str, str] | None = None,
         ) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "refuel_bringup.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=END_TIMEOUT_S)


def test_sigint_mid_run_exits_130_with_an_interrupted_summary(tmp_path: Path) -> None:
    bag = tmp_path / "interrupted_bag"
    env = dict(os.environ, ROS_DOMAIN_ID=str(pick_domain_id()))
    cmd = [sys.executable, "-m", "refuel_bringup.cli", "mission", "default", "--seed", "2",
           "--controller", "pid", "-p", f"time_limit_s:={LONG_RUN_S}", "--out", str(bag)]
    proc = subprocess.Popen(cmd, cwd=tmp_path, env=env, text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    err_lines: list[str] = []
    ready = threading.Event()

    def read() -> None:
        assert proc.stderr is not None
        for line in iter(proc.stderr.readline, ""):
            err_lines.append(line)
            if "graph ready" in line:
                ready.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        assert ready.wait(START_TIMEOUT_S), "".join(err_lines[-40:])
        time.sleep(random.Random(INTERRUPT_SEED).uniform(*INTERRUPT_WINDOW_S))
        proc.send_signal(signal.SIGINT)
        stdout, _ = proc.communicate(timeout=END_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    reader.join(timeout=5.0)
    err = "".join(err_lines)
    assert proc.returncode == EXIT_INTERRUPTED, err[-3000:]
    assert re.search(r"interrupted at t = \d+\.\d\d s \(SIGINT\): no docking result", stdout), (
        stdout)
    assert "docking success" not in stdout
    summary = json.loads((bag / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["outcome"] == "interrupted"
    assert summary["signal"] == "SIGINT" and summary["t_reached_s"] > 0
    assert "success" not in summary
    # The recorder stopped last: it holds every lockstep topic, up to the stop.
    with open_bag(bag) as b:
        counts = {t: s.message_count for t, s in b.topics.items()}
    assert all(counts.get(t, 0) > 0 for t in LOCKSTEP_TOPICS), counts
    info = _cli("bag", "info", str(bag), cwd=tmp_path)
    assert info.returncode == 0, info.stderr


def test_out_refuses_a_non_empty_folder(tmp_path: Path) -> None:
    out = tmp_path / "taken"
    out.mkdir()
    (out / "something").write_text("x")
    for command in (["mission", "default", "--controller", "pid"],
                    ["launch", "default"]):
        proc = _cli(*command, "--out", str(out), cwd=tmp_path)
        assert proc.returncode == EXIT_USAGE, proc.stderr
        assert "folder exists and is not empty" in proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["something"]
