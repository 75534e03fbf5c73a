"""Suite 2: a controller node killed (SIGKILL) mid-approach on the real ``--realtime`` graph.

Each trial launches ``refuel mission <scenario> --realtime --out DIR`` in a subprocess on its own
DDS domain, drains its output in a thread, and SIGKILLs the controller by the pid of the
launcher's ``started <node> (pid N)`` line: the AMPC (docking mission) once ``/refuel/mode``
(watched on the domain) reports a range inside :data:`AMPC_KILL_RANGE_M`, the SAC (full mission)
:data:`SAC_KILL_AFTER_S` after the graph is ready (the range then still beyond 10 m). From the
bag (the recorder's receive times): the first BREAKAWAY on ``/refuel/mode`` after the killed
controller's last command must follow it within :data:`BREAKAWAY_WITHIN_S`, no CONTACT event may
come after the last command, the launch must end with ``EXIT_NODE_DIED`` naming only the killed
node, and the bag must be readable.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from refuel_graph.executor import Executor
from refuel_graph.runtime import Node
from refuel_graph.testing import pick_domain_id
from refuel_msgs_py.gen.refuel_msgs import DockingEvent, ModeStatus
from refuel_recording.bag_reader import bag_integrity, open_bag

from refuel_evaluation.faults.common import Profile, SuiteResult, percentile
from refuel_graph import qos

#: The launcher's exit status when a launched node died (refuel_bringup's EXIT_NODE_DIED; the
#: bringup layer sits above this package, so its value is restated here).
EXIT_NODE_DIED = 3
#: The ``refuel`` command of this environment (the console script beside the interpreter).
REFUEL_CLI = str(Path(sys.executable).with_name("refuel"))
#: Trials per killed controller, per profile.
TRIALS = {Profile.QUICK: 1, Profile.FULL: 100}
#: The requirement (issue 17): breakaway within this of the last valid command [s].
BREAKAWAY_WITHIN_S = 0.1
#: The AMPC is killed once the range is inside this [m] (issue 18: "inside 10 m").
AMPC_KILL_RANGE_M = 10.0
#: The SAC is killed this long after the graph is ready [s] (still beyond 10 m).
SAC_KILL_AFTER_S = 3.0
#: Longest waits [s]: the graph's readiness, the approach to the kill range, the launch's end.
READY_TIMEOUT_S = 120.0
APPROACH_TIMEOUT_S = 60.0
END_TIMEOUT_S = 120.0
#: Simulated time limit of a trial's mission [s].
TIME_LIMIT_S = 40.0
#: Lines of the launch log kept in a failure line.
LOG_TAIL = 20
_NS = 1e-9


@dataclass
class Trial:
    """One kill: what the launch, the log and the bag showed."""

    node: str
    exit_code: int | None = None
    kill_range_m: float | None = None
    delay_ms: float | None = None
    breakaway_reason: str = ""
    contacts_after: int = 0
    others_died: list[str] = field(default_factory=list)
    bag_state: str = ""
    problems: list[str] = field(default_factory=list)


def _trial(scenario: str, node: str, seed: int, kill_in_range: bool) -> Trial:
    trial = Trial(node)
    controller = node.removesuffix("_node")
    domain = pick_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bag"
        cmd = [REFUEL_CLI, "mission", scenario, "--seed",
               str(seed), "--realtime", "--out", str(out), "-p", f"time_limit_s:={TIME_LIMIT_S}"]
        proc = subprocess.Popen(cmd, cwd=tmp, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True)
        lines: list[str] = []
        ready = threading.Event()

        def drain() -> None:
            assert proc.stdout is not None
            for line in proc.stdout:
                lines.append(line)
                if "graph ready" in line:
                    ready.set()

        reader = threading.Thread(target=drain, daemon=True)
        reader.start()
        ranges: list[float] = []
        watch = Node("faults_kill_watch", [], domain_id=domain)
        watch.create_subscription(ModeStatus, "/refuel/mode",
                                  lambda m: ranges.append(float(m.range_m)), qos.DEFAULT)
        executor = Executor([watch])
        try:
            if not ready.wait(READY_TIMEOUT_S):
                trial.problems.append("the graph never became ready: " + "".join(lines[-LOG_TAIL:]))
                return trial
            if kill_in_range:
                executor.spin_until(lambda: bool(ranges) and 0.0 <= ranges[-1] < AMPC_KILL_RANGE_M
                                    and proc.poll() is None, APPROACH_TIMEOUT_S)
            else:
                executor.spin_until(lambda: proc.poll() is not None, SAC_KILL_AFTER_S)
            trial.kill_range_m = ranges[-1] if ranges else None
            pids = [int(m.group(1)) for line in lines
                    if (m := re.search(rf"started {node} \(pid (\d+)\)", line))]
            if not pids or proc.poll() is not None:
                trial.problems.append(f"no live {node} to kill: " + "".join(lines[-LOG_TAIL:]))
                return trial
            os.kill(pids[0], signal.SIGKILL)
            proc.wait(timeout=END_TIMEOUT_S)
            reader.join(timeout=10)
        finally:
            watch.close()
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        trial.exit_code = proc.returncode
        log = "".join(lines)
        trial.others_died = sorted({m.group(1) for m in re.finditer(r"(\w+_node) died", log)}
                                   - {node})
        _read_bag(out, controller, trial)
    if trial.exit_code != EXIT_NODE_DIED:
        trial.problems.append(f"exit {trial.exit_code}, not {EXIT_NODE_DIED} (node died)")
    if trial.others_died:
        trial.problems.append(f"other nodes died: {trial.others_died}")
    if kill_in_range and (trial.kill_range_m is None or trial.kill_range_m >= AMPC_KILL_RANGE_M):
        trial.problems.append(f"killed at range {trial.kill_range_m} m, not inside "
                              f"{AMPC_KILL_RANGE_M} m")
    if trial.delay_ms is None or not 0.0 < trial.delay_ms <= BREAKAWAY_WITHIN_S * 1e3:
        trial.problems.append(f"breakaway {trial.delay_ms} ms after the last command "
                              f"(bound {BREAKAWAY_WITHIN_S * 1e3:.0f} ms)")
    if trial.contacts_after:
        trial.problems.append(f"{trial.contacts_after} CONTACT events after the kill")
    return trial


def _read_bag(out: Path, controller: str, trial: Trial) -> None:
    """Fill the trial's bag figures (delay, contacts after the last command, integrity)."""
    try:
        trial.bag_state = bag_integrity(out).state.value
        last_command_ns: int | None = None
        modes: list[tuple[int, Any]] = []
        contacts: list[int] = []
        with open_bag(out) as bag:
            for m in bag.messages(topics=[f"/{controller}/actuator_cmd", "/refuel/mode",
                                          "/refuel/event"]):
                if m.topic == "/refuel/mode":
                    modes.append((m.log_time_ns, m.message))
                elif m.topic == "/refuel/event":
                    if m.message.kind == DockingEvent.KIND_CONTACT:
                        contacts.append(m.log_time_ns)
                else:
                    last_command_ns = m.log_time_ns
    except Exception as exc:  # noqa: BLE001 - an unreadable bag is the finding
        trial.problems.append(f"bag unreadable: {type(exc).__name__}: {exc}")
        return
    if last_command_ns is None:
        trial.problems.append(f"no /{controller}/actuator_cmd recorded")
        return
    breakaway = next(((t, msg) for t, msg in modes
                      if t >= last_command_ns and msg.mode == ModeStatus.MODE_BREAKAWAY), None)
    if breakaway is not None:
        trial.delay_ms = (breakaway[0] - last_command_ns) * _NS * 1e3
        trial.breakaway_reason = str(breakaway[1].reason)
    trial.contacts_after = sum(t > last_command_ns for t in contacts)


def run_suite(profile: Profile, seed_base: int, trials: int | None = None) -> SuiteResult:
    """Suite 2 over ``trials`` kills of each controller."""
    start = time.perf_counter()
    n = TRIALS[profile] if trials is None else trials
    result = SuiteResult("node_killed")
    figures: dict[str, Any] = {}
    for scenario, node, in_range in (("default", "ampc_node", True),
                                     ("full", "sac_node", False)):
        runs = [_trial(scenario, node, seed_base + i, in_range) for i in range(n)]
        delays = [r.delay_ms for r in runs if r.delay_ms is not None]
        for i, r in enumerate(runs):
            result.failures.extend(f"{node} trial {i}: {p}" for p in r.problems)
        figures[node] = {
            "trials": n,
            "delay_ms": {"values": delays, "max": max(delays, default=None),
                         "p50": percentile(delays, 50)},
            "kill_range_m": [r.kill_range_m for r in runs],
            "breakaway_reasons": sorted({r.breakaway_reason for r in runs}),
            "exit_codes": [r.exit_code for r in runs],
            "contacts_after_kill": sum(r.contacts_after for r in runs),
            "bag_states": [r.bag_state for r in runs],
            "failed_trials": sum(bool(r.problems) for r in runs),
        }
        result.trials += n
    result.figures = figures
    result.wall_time_s = time.perf_counter() - start
    return result.finish()
