"""Killed writers, truncated and corrupted bags: detection, `refuel bag info`, repair."""

from __future__ import annotations

import random
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import refuel_msgs_py as msgs
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from refuel_recording.bag_reader import BagProblem
from refuel_recording.repair import repair_bag

from refuel_recording import BagError, BagWriter, Compression, bag_summary, open_bag

SEED = 7
N = 600
BASE_NS = 1_650_000_000_000_000_000


def _string(i: int) -> bytes:
    return msgs.serialize(msgs.get_class("std_msgs/msg/String")(data=f"message {i:06d}"))


def _make_bag(path: Path, n: int = N, chunk: int = 2048) -> list[bytes]:
    datas = [_string(i) for i in range(n)]
    with BagWriter(path, chunk_size_bytes=chunk, compression=Compression.NONE) as bag:
        bag.add_topic("/chatter", "std_msgs/msg/String")
        for i, d in enumerate(datas):
            bag.write("/chatter", d, BASE_NS + i)
    return datas


def _chunks(mcap: Path) -> list[tuple[int, int, int]]:
    """(start offset, record length, messages) of every chunk, from the chunk index."""
    out = []
    with mcap.open("rb") as bio:
        summary = make_reader(bio).get_summary()
        assert summary is not None
        for idx in summary.chunk_indexes:
            bio.seek(idx.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(bio))
            n = sum(isinstance(r, Message) for r in breakup_chunk(chunk))
            out.append((idx.chunk_start_offset, idx.chunk_length, n))
    return out


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "refuel_bringup.cli", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )


def _assert_clean_failure(proc: subprocess.CompletedProcess[str], word: str) -> None:
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert word in lines[0]


def test_truncated_bag_reported_and_repaired(tmp_path: Path) -> None:
    bag = tmp_path / "cut"
    datas = _make_bag(bag)
    mcap = bag / "cut.mcap"
    chunks = _chunks(mcap)
    assert len(chunks) > 5
    cut = chunks[4][0] + chunks[4][1] // 2  # in the middle of the fifth chunk
    expected = sum(n for start, length, n in chunks if start + length <= cut)
    mcap.write_bytes(mcap.read_bytes()[:cut])
    (bag / "metadata.yaml").unlink()  # as a killed recorder leaves it

    with pytest.raises(BagError) as err:
        bag_summary(bag)
    assert err.value.problem is BagProblem.TRUNCATED
    assert f"{expected} messages in 4 complete chunks" in str(err.value)
    _assert_clean_failure(_cli("bag", "info", str(bag)), "truncated")

    proc = _cli("bag", "repair", str(bag))
    assert proc.returncode == 0, proc.stderr
    summary = bag_summary(bag)
    assert summary.message_count == expected
    with open_bag(bag) as b:
        got = [m.message for m in b.messages(raw=True)]
    assert got == datas[:expected]
    assert (bag / "cut.mcap.damaged").exists()
    info = _cli("bag", "info", str(bag))
    assert info.returncode == 0 and f"Messages:          {expected}" in info.stdout


def test_flipped_chunk_bytes_detected_and_chunk_skipped_on_repair(tmp_path: Path) -> None:
    bag = tmp_path / "flip"
    datas = _make_bag(bag)
    mcap = bag / "flip.mcap"
    chunks = _chunks(mcap)
    start, length, n_bad = chunks[2]
    blob = bytearray(mcap.read_bytes())
    for off in range(start + length - 40, start + length - 36):  # inside the last message's data
        blob[off] ^= 0xA5
    mcap.write_bytes(bytes(blob))

    with pytest.raises(BagError) as err:
        bag_summary(bag)
    assert err.value.problem is BagProblem.CORRUPT
    _assert_clean_failure(_cli("bag", "info", str(bag)), "corrupt")

    out = tmp_path / "fixed"
    result = repair_bag(bag, output=out)
    assert result.chunks_damaged == 1
    first_bad = sum(n for _, _, n in chunks[:2])
    expected = datas[:first_bad] + datas[first_bad + n_bad :]
    with open_bag(out) as b:
        assert [m.message for m in b.messages(raw=True)] == expected


def test_summary_crc_and_metadata_damage(tmp_path: Path) -> None:
    bag = tmp_path / "summ"
    datas = _make_bag(bag)
    mcap = bag / "summ.mcap"
    blob = bytearray(mcap.read_bytes())
    with mcap.open("rb") as bio:
        bio.seek(len(blob) - 8 - 29 + 9)
        summary_start = int.from_bytes(bio.read(8), "little")
    blob[summary_start + 20] ^= 0xFF
    mcap.write_bytes(bytes(blob))
    with pytest.raises(BagError) as err:
        bag_summary(bag)
    assert err.value.problem is BagProblem.CORRUPT and "CRC" in str(err.value)
    repair_bag(bag)  # the data section is intact: everything comes back
    with open_bag(bag) as b:
        assert [m.message for m in b.messages(raw=True)] == datas

    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: [unterminated", "utf-8")
    _assert_clean_failure(_cli("bag", "info", str(bag)), "metadata.yaml")
    repair_bag(bag)
    assert bag_summary(bag).message_count == len(datas)


def test_single_byte_flips_never_escape_as_other_errors(tmp_path: Path) -> None:
    """Any one flipped byte: a BagError, or a bag that reads back exactly as written."""
    bag = tmp_path / "orig"
    datas = _make_bag(bag, n=120, chunk=1024)
    blob = (bag / "orig.mcap").read_bytes()
    rng = random.Random(SEED)
    positions = sorted(rng.sample(range(len(blob)), 60)) + [0, 9, len(blob) - 1, len(blob) - 20]
    outcomes = {"error": 0, "intact": 0}
    for k, pos in enumerate(positions):
        copy = tmp_path / f"c{k}"
        shutil.copytree(bag, copy)
        damaged = bytearray(blob)
        damaged[pos] ^= 1 << rng.randrange(8)
        (copy / "orig.mcap").write_bytes(bytes(damaged))
        try:
            bag_summary(copy)
            with open_bag(copy) as b:
                got = [m.message for m in b.messages(raw=True)]
        except BagError:
            outcomes["error"] += 1
            continue
        assert got == datas, f"flip at byte {pos} changed the data silently"
        outcomes["intact"] += 1
    assert outcomes["error"] > 0


_WRITER_SCRIPT = textwrap.dedent(
    """
    import signal, sys
    import refuel_msgs_py as msgs
    from refuel_recording import BagWriter
    bag = BagWriter(sys.argv[1], chunk_size_bytes=1 << 20).open()
    bag.add_topic("/chatter", "std_msgs/msg/String")
    S = msgs.get_class("std_msgs/msg/String")
    stop = False
    def on_term(signum, frame):
        global stop
        stop = True
    signal.signal(signal.SIGTERM, on_term)
    i = 0
    while not stop:
        bag.write("/chatter", msgs.serialize(S(data=f"message {i:06d}")), 1_000_000 + i)
        i += 1
        if i % 200 == 0:
            bag.flush()
            print("flushed", i, flush=True)
    bag.close()
    print("closed", i, flush=True)
    """
)


def _start_writer(path: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", _WRITER_SCRIPT, str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_flushes(proc: subprocess.Popen[str], count: int) -> int:
    assert proc.stdout is not None
    flushed = 0
    for _ in range(count):
        line = proc.stdout.readline()
        assert line.startswith("flushed"), line + (proc.stderr.read() if proc.stderr else "")
        flushed = int(line.split()[1])
    return flushed


def test_sigkill_loses_at_most_the_unflushed_chunk(tmp_path: Path) -> None:
    bag = tmp_path / "killed"
    proc = _start_writer(bag)
    acknowledged = _wait_flushes(proc, 5)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError) as err:
        bag_summary(bag)
    assert err.value.problem is BagProblem.TRUNCATED
    result = repair_bag(bag)
    assert result.messages_recovered >= acknowledged
    with open_bag(bag) as b:
        texts = [m.message.data for m in b.messages()]
    assert texts == [f"message {i:06d}" for i in range(len(texts))]


def test_sigterm_closes_the_bag_without_loss(tmp_path: Path) -> None:
    bag = tmp_path / "termed"
    proc = _start_writer(bag)
    _wait_flushes(proc, 3)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0
    total = int(out.strip().splitlines()[-1].split()[1])
    summary = bag_summary(bag)
    assert summary.has_metadata_yaml and summary.message_count == total
