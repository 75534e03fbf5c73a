"""The recorder node over real DDS (loopback, private domain): round trip, sim time, signals."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import refuel_msgs_py as msgs
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from refuel_graph.testing import demo_env, pick_domain_id
from refuel_recording.bag_reader import BagProblem
from refuel_recording.load_publisher import sequence_of
from refuel_recording.mcap_scan import scan_mcap
from refuel_recording.repair import repair_bag
from rosbags.highlevel import AnyReader

from refuel_recording import BagError, bag_summary, open_bag

TOPIC = "/test/load"
TIMEOUT_S = 60


def _recorder(bag: Path, env: dict[str, str], *params: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "refuel_recording.node", "--ros-args",
           "-p", f"output:={bag}"]
    for p in params:
        cmd += ["-p", p]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _publisher(env: dict[str, str], count: int, *extra: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "refuel_recording.load_publisher", "--topic", TOPIC,
           "--count", str(count), *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc: subprocess.Popen[str], timeout: float = TIMEOUT_S) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"process did not finish: {err[-2000:]}")
    return proc.returncode, out, err


def test_round_trip_counts_types_and_times(tmp_path: Path) -> None:
    env = demo_env(pick_domain_id())
    bag = tmp_path / "rt"
    n = 5000
    recorder = _recorder(bag, env, f"topics:=[{TOPIC}]", f"max_messages:={n}",
                         "compression:=zstd", "chunk_size_bytes:=65536")
    t0 = time.time_ns()
    publisher = _publisher(env, n)
    rc_pub, _, err_pub = _finish(publisher)
    assert rc_pub == 0, err_pub
    rc, _, err = _finish(recorder)
    t1 = time.time_ns()
    assert rc == 0, err

    # rosbags AnyReader: every sequence number exactly once, in order, typed, timestamped.
    with AnyReader([bag], default_typestore=msgs.typestore()) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC]
        assert len(conns) == 1 and conns[0].msgtype == "std_msgs/msg/String"
        assert conns[0].digest == msgs.type_hash("std_msgs/msg/String")
        stamps, seqs = [], []
        for c, t, data in reader.messages(connections=conns):
            stamps.append(t)
            seqs.append(sequence_of(reader.deserialize(data, c.msgtype).data))
    assert seqs == list(range(n))
    assert stamps == sorted(stamps)
    assert t0 <= stamps[0] and stamps[-1] <= t1  # receive times on the wall clock

    # The mcap_ros2 decoder sees the same messages with the same log times.
    with (bag / "rt.mcap").open("rb") as bio:
        reader = make_reader(bio, decoder_factories=[DecoderFactory()])
        decoded = list(reader.iter_decoded_messages())
    assert [sequence_of(m[3].data) for m in decoded] == seqs
    assert [m[2].log_time for m in decoded] == stamps
    assert {m[0].name for m in decoded} == {"std_msgs/msg/String"}

    # The publisher's QoS (reliable, keep-all) is in the bag for replay.
    with open_bag(bag) as b:
        qos = b.topics[TOPIC].offered_qos
    assert qos and qos[0].reliability.name == "RELIABLE" and qos[0].history.name == "KEEP_ALL"


def test_sim_time_stamps_follow_clock(tmp_path: Path) -> None:
    domain = pick_domain_id()
    env = demo_env(domain)
    bag = tmp_path / "sim"
    recorder = _recorder(bag, env, "topics:=[/chatter]", "max_messages:=10", "use_sim_time:=true")
    script = f"""
import time, refuel_msgs_py as msgs
from refuel_graph.runtime import Node
from refuel_graph import qos
with Node("clock_source", [], domain_id={domain}) as node:
    clock = node.create_publisher("rosgraph_msgs/msg/Clock", "/clock", qos.CLOCK_PUBLISHER)
    chat = node.create_publisher("std_msgs/msg/String", "/chatter")
    assert chat.wait_for_matched(1, 30.0) and clock.wait_for_matched(1, 30.0)
    C = msgs.get_class("rosgraph_msgs/msg/Clock"); S = msgs.get_class("std_msgs/msg/String")
    for k in range(1, 11):
        clock.publish(C(clock=msgs.time_msg_from_ns(k * 1_000_000_000 + 7)))
        time.sleep(0.05)
        chat.publish(S(data=str(k)))
        time.sleep(0.05)
    time.sleep(1.0)
"""
    source = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                            text=True, timeout=TIMEOUT_S)
    assert source.returncode == 0, source.stderr
    rc, _, err = _finish(recorder)
    assert rc == 0, err
    with open_bag(bag) as b:
        got = [(m.log_time_ns, m.message.data) for m in b.messages(topics=["/chatter"])]
    assert got == [(k * 1_000_000_000 + 7, str(k)) for k in range(1, 11)]


def _wait_for_bytes(path: Path, size: int, proc: subprocess.Popen[str], timeout: float) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size >= size:
            return path.stat().st_size
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.05)
    pytest.fail(f"{path} did not reach {size} bytes")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_signal_during_recording(tmp_path: Path, sig: signal.Signals) -> None:
    env = demo_env(pick_domain_id())
    bag = tmp_path / "sig"
    chunk = 16384
    recorder = _recorder(bag, env, f"topics:=[{TOPIC}]", f"chunk_size_bytes:={chunk}",
                         "flush_period_s:=0.2")
    publisher = _publisher(env, 20000, "--rate-hz", "2000")
    try:
        on_disk = _wait_for_bytes(bag / "sig.mcap", 3 * chunk, recorder, TIMEOUT_S)
        recorder.send_signal(sig)
        rc, _, err = _finish(recorder)
    finally:
        publisher.kill()
        publisher.wait()
    if sig is signal.SIGTERM:
        assert rc == 0, err
        closed = [line for line in err.splitlines() if "closed" in line]
        assert closed, err
        written = int(closed[-1].split(": ")[-1].split()[0])
        summary = bag_summary(bag)
        assert summary.has_metadata_yaml and summary.message_count == written
    else:
        assert rc == -signal.SIGKILL
        with pytest.raises(BagError) as exc:
            bag_summary(bag)
        assert exc.value.problem is BagProblem.TRUNCATED
        # Everything that had reached the disk before the kill is sound and recoverable.
        assert scan_mcap(bag / "sig.mcap", keep_messages=False).good_bytes >= on_disk
        repair_bag(bag)
    with open_bag(bag) as b:
        seqs = [sequence_of(m.message.data) for m in b.messages(topics=[TOPIC])]
    assert len(seqs) > 0
    assert seqs == list(range(len(seqs)))  # a gap-free prefix of what was published


def test_record_all_discovers_late_topics_and_bad_params_exit_2(tmp_path: Path) -> None:
    env = demo_env(pick_domain_id())
    bad = subprocess.run(
        [sys.executable, "-m", "refuel_recording.node", "--ros-args",
         "-p", "flush_period_s:=-1", "-p", "record_all:=true"],
        env=env, capture_output=True, text=True, timeout=TIMEOUT_S,
    )
    assert bad.returncode == 2 and "flush_period_s" in bad.stderr
    assert "Traceback" not in bad.stderr

    bag = tmp_path / "all"
    recorder = _recorder(bag, env, "record_all:=true", "max_messages:=30",
                         "discovery_period_s:=0.05")
    time.sleep(1.0)  # the recorder runs before any publisher exists
    talker = subprocess.Popen(
        [sys.executable, "-m", "refuel_graph.demo", "talker", "--ros-args",
         "-p", "rate_hz:=50.0"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    try:
        rc, _, err = _finish(recorder)
    finally:
        talker.send_signal(signal.SIGINT)
        talker.wait(timeout=TIMEOUT_S)
    assert rc == 0, err
    with open_bag(bag) as b:
        assert "/chatter" in b.topics
        texts = [m.message.data for m in b.messages(topics=["/chatter"])]
    numbers = [int(t.split()[-1]) for t in texts]
    assert numbers == list(range(numbers[0], numbers[0] + len(numbers)))
