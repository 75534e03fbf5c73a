"""Recorder benchmarks for ``refuel bench``.

* ``bag_write_msgs_per_s``: :class:`BagWriter` alone writing pre-serialised ~200-byte messages.
* ``recorder_msgs_per_s``: end to end through DDS on loopback: a publisher process
  (:mod:`refuel_recording.load_publisher`, reliable keep-all) blasts N messages, the
  recorder node (its own process) takes the raw samples and writes the bag; the rate is N over
  the span of the receive times in the bag. ``recorder_lost_msgs`` is N minus the messages read
  back (each sequence number must appear exactly once, or the difference counts as lost).

Both run on a private ROS domain (not the user's), on loopback only.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from refuel_graph.testing import demo_env, pick_domain_id

from refuel_recording.bag_reader import open_bag
from refuel_recording.bag_writer import BagWriter
from refuel_recording.load_publisher import payload, sequence_of

#: Message size of the benchmarks [bytes] (the issue's "~200-byte message").
PAYLOAD_BYTES = 200
#: Messages in a full / quick run.
RECORDER_MESSAGES = 100_000
RECORDER_MESSAGES_QUICK = 20_000
WRITE_MESSAGES = 200_000
WRITE_MESSAGES_QUICK = 20_000
#: Wall-clock limit of one end-to-end run [s].
RUN_TIMEOUT_S = 120.0
TOPIC = "/bench/recorder_load"


def bag_write_rate(n: int, directory: Path) -> float:
    """Messages per second written by :class:`BagWriter` (pre-serialised, no compression)."""
    datas = [payload(i, PAYLOAD_BYTES) for i in range(1000)]
    with BagWriter(directory / "write_bench") as bag:
        bag.add_topic(TOPIC, "std_msgs/msg/String")
        start = time.perf_counter()
        for i in range(n):
            bag.write(TOPIC, datas[i % 1000], i)
        bag.close()
        elapsed = time.perf_counter() - start
    return n / elapsed


def _bench_env() -> dict[str, str]:
    """Environment on a domain no other process on this host uses (refuel_graph.testing)."""
    env = demo_env(pick_domain_id())
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def recorder_rate(n: int, directory: Path) -> tuple[float, int]:
    """(messages per second, messages lost) of the recorder end to end (see module docstring)."""
    bag_path = directory / "recorder_bench"
    env = _bench_env()
    recorder = subprocess.Popen(
        [
            sys.executable, "-m", "refuel_recording.node", "--ros-args",
            "-p", f"topics:=[{TOPIC}]", "-p", f"output:={bag_path}",
            "-p", f"max_messages:={n}", "-p", f"duration_s:={RUN_TIMEOUT_S}",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        publisher = subprocess.run(
            [
                sys.executable, "-m", "refuel_recording.load_publisher",
                "--topic", TOPIC, "--count", str(n), "--payload-bytes", str(PAYLOAD_BYTES),
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=RUN_TIMEOUT_S,
        )
        if publisher.returncode != 0:
            raise RuntimeError(f"load publisher failed: {publisher.stderr.strip()[-500:]}")
        _, err = recorder.communicate(timeout=RUN_TIMEOUT_S)
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()
    if recorder.returncode != 0:
        raise RuntimeError(f"recorder exited {recorder.returncode}: {err.strip()[-500:]}")
    seen: set[int] = set()
    first = last = 0
    with open_bag(bag_path) as bag:
        for k, m in enumerate(bag.messages(topics=[TOPIC])):
            seen.add(sequence_of(m.message.data))
            if k == 0:
                first = m.log_time_ns
            last = m.log_time_ns
    received = len(seen & set(range(n)))
    span_s = max((last - first) / 1e9, 1e-9)
    return received / span_s, n - received


def run_benchmarks(quick: bool) -> dict[str, float]:
    """``bag_write_msgs_per_s``, ``recorder_msgs_per_s`` and ``recorder_lost_msgs``."""
    with tempfile.TemporaryDirectory(prefix="refuel_bench_") as tmp:
        directory = Path(tmp)
        write = bag_write_rate(WRITE_MESSAGES_QUICK if quick else WRITE_MESSAGES, directory)
        rate, lost = recorder_rate(
            RECORDER_MESSAGES_QUICK if quick else RECORDER_MESSAGES, directory
        )
    return {
        "bag_write_msgs_per_s": write,
        "recorder_msgs_per_s": rate,
        "recorder_lost_msgs": float(lost),
    }
