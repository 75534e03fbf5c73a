"""Helpers for tests and benchmarks that run real DDS traffic: private domain ids.

Every test must use its own ROS domain so that parallel runs (several engineers, CI) never see
each other's topics. :func:`pick_domain_id` starts from a pid-derived id in 1..100 and skips ids
whose first participant's discovery port is already bound on this host, i.e. domains some other
process is using right now. (Ids are kept at or below 100: with the default RTPS port mapping
ids above 101 reach into Linux's ephemeral port range, and above 232 the ports overflow.)
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import threading
from collections.abc import Sequence

#: RTPS 2.5 §9.6.1.1 default port mapping: PB + DG * domain + d1 + PG * participant_index.
PORT_BASE = 7400
DOMAIN_GAIN = 250
UNICAST_DISCOVERY_OFFSET = 10
PARTICIPANT_GAIN = 2
#: Domain ids this helper hands out.
MIN_TEST_DOMAIN = 1
MAX_TEST_DOMAIN = 100
#: Participant indices probed per candidate domain (a domain in use has index 0 taken, usually).
_PROBED_INDICES = 2

_issued: set[int] = set()
_lock = threading.Lock()


def discovery_port(domain_id: int, participant_index: int) -> int:
    """Unicast discovery port of a participant index in a domain."""
    return (
        PORT_BASE
        + DOMAIN_GAIN * domain_id
        + UNICAST_DISCOVERY_OFFSET
        + PARTICIPANT_GAIN * participant_index
    )


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("0.0.0.0", port))
        except OSError:
            return False
    return True


def domain_in_use(domain_id: int) -> bool:
    """Whether some participant on this host seems to use ``domain_id`` (port probe)."""
    return not all(_port_free(discovery_port(domain_id, i)) for i in range(_PROBED_INDICES))


def pick_domain_id() -> int:
    """A domain id in 1..100 that no participant on this host uses, preferring one this process
    has not handed out before (a graph it started a moment ago may not have announced itself
    yet). Once every id has been handed out (a fault suite runs hundreds of graphs one after
    another in one process), an id handed out before that no participant uses now is handed out
    again. Raises RuntimeError when all are busy."""
    span = MAX_TEST_DOMAIN - MIN_TEST_DOMAIN + 1
    start = os.getpid() % span
    candidates = [MIN_TEST_DOMAIN + (start + k) % span for k in range(span)]
    with _lock:
        for reuse in (False, True):
            for candidate in candidates:
                if (candidate in _issued) is not reuse or domain_in_use(candidate):
                    continue
                _issued.add(candidate)
                return candidate
    raise RuntimeError("no free ROS domain id in 1..100 on this host")


def demo_env(domain_id: int) -> dict[str, str]:
    """Environment for a child node process on ``domain_id`` with the loopback configuration."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONUNBUFFERED="1")
    env.pop("CYCLONEDDS_URI", None)
    return env


def spawn_demo(role: str, ros_args: Sequence[str], domain_id: int) -> subprocess.Popen[str]:
    """Start ``python -m refuel_graph.demo ROLE --ros-args ...`` (text pipes for stdout/stderr)."""
    cmd = [sys.executable, "-m", "refuel_graph.demo", role]
    if ros_args:
        cmd += ["--ros-args", *ros_args]
    return subprocess.Popen(
        cmd,
        env=demo_env(domain_id),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def stop(proc: subprocess.Popen[str], timeout_s: float = 10.0) -> tuple[int, str, str]:
    """SIGTERM ``proc`` if still running, then (exit code, stdout, stderr)."""
    if proc.poll() is None:
        proc.terminate()
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, out, err
