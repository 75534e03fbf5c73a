"""Partial bags: repair keeps every sound chunk, marks the bag, and evaluate refuses it.

A synthetic docking run (receiver and drogue states at 50 Hz, the probe crossing the capture
plane at 12.1 s) is written with small chunks, then truncated or corrupted. rosbags' own
rosbag2 reader is the second implementation the repaired bags are checked against.
"""

from __future__ import annotations

import json
import random
import shutil
from collections import Counter
from pathlib import Path

import pytest
import refuel_msgs_py as msgs
import yaml
from mcap.data_stream import ReadDataStream
from mcap.reader import make_reader
from mcap.records import Chunk, Message
from mcap.stream_reader import breakup_chunk
from refuel_bringup.commands.evaluate import EXIT_PARTIAL_REFUSED
from refuel_recording.bag_reader import bag_integrity
from refuel_recording.bag_writer import INTEGRITY_KEY, Integrity
from refuel_recording.mcap_scan import LossKind, scan_mcap
from refuel_recording.repair import repair_bag
from rosbags.rosbag2 import Reader as RosbagsReader

from refuel_bringup import cli
from refuel_recording import BagWriter, Compression

#: Simulation step [s] and length of the synthetic run [steps].
DT_S = 0.02
STEPS = 800
#: Step at which the probe crosses the capture plane (12.1 s).
CROSSING_STEP = 605
#: Receiver closure speed on the drogue [m/s] and its start distance behind it [m].
CLOSURE_MPS = 1.0
START_BEHIND_M = 12.1
#: Chunk size of the synthetic bags [bytes]: small, so a run spans dozens of chunks.
CHUNK_BYTES = 8 * 1024
BASE_NS = 1_700_000_000_000_000_000
NS_PER_S = 1_000_000_000
SEED = 17
TRUNCATIONS = 100


def _stamp(step: int) -> object:
    t_ns = step * round(DT_S * NS_PER_S)
    return msgs.get_class("builtin_interfaces/msg/Time")(
        sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S
    )


def _header(step: int) -> object:
    return msgs.get_class("std_msgs/msg/Header")(stamp=_stamp(step), frame_id="map")


def _run_messages() -> list[tuple[str, str, bytes, int]]:
    """(topic, type, CDR, log time [ns]) of the synthetic run, in time order."""
    point = msgs.get_class("geometry_msgs/msg/Point")
    aircraft = msgs.get_class("refuel_msgs/msg/AircraftState")
    drogue = msgs.get_class("refuel_msgs/msg/DrogueState")
    event = msgs.get_class("refuel_msgs/msg/DockingEvent")
    out = []
    for k in range(STEPS):
        t_ns = BASE_NS + k * round(DT_S * NS_PER_S)
        behind = START_BEHIND_M - CLOSURE_MPS * k * DT_S
        probe = point(x=0.0, y=-behind, z=1000.0)  # ENU: the drogue flies north of the probe
        rx = aircraft(header=_header(k), step=k, run_id=1, probe_tip_map_m=probe, pitch_rad=0.01)
        dr = drogue(header=_header(k), step=k, run_id=1, position_map_m=point(z=1000.0))
        out.append(("/receiver/state", "refuel_msgs/msg/AircraftState", msgs.serialize(rx), t_ns))
        out.append(("/drogue/state", "refuel_msgs/msg/DrogueState", msgs.serialize(dr), t_ns + 1))
        if k == CROSSING_STEP:
            ev = event(
                header=_header(k),
                step=k,
                run_id=1,
                kind=event.KIND_CONTACT,
                success=True,
                miss_distance_m=0.05,
                closure_speed_mps=CLOSURE_MPS,
            )
            out.append(("/refuel/event", "refuel_msgs/msg/DockingEvent", msgs.serialize(ev), t_ns))
    return out


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("run") / "run"
    with BagWriter(bag, chunk_size_bytes=CHUNK_BYTES, compression=Compression.NONE) as writer:
        for topic, ros_type, data, t_ns in _run_messages():
            writer.add_topic(topic, ros_type)
            writer.write(topic, data, t_ns)
    return bag


def _copy(bag: Path, dest: Path) -> Path:
    shutil.copytree(bag, dest)
    return dest


def _chunks(mcap: Path) -> list[tuple[int, int, list[Message]]]:
    """(start offset, record length, messages) of every chunk, from the chunk index."""
    out = []
    with mcap.open("rb") as bio:
        summary = make_reader(bio).get_summary()
        assert summary is not None
        for idx in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
            bio.seek(idx.chunk_start_offset + 9)
            chunk = Chunk.read(ReadDataStream(bio))
            records = [r for r in breakup_chunk(chunk) if isinstance(r, Message)]
            out.append((idx.chunk_start_offset, idx.chunk_length, records))
    return out


def _rosbags_messages(bag: Path) -> Counter[tuple[str, int, bytes]]:
    """Every message of a bag as rosbags' own reader reads it: (topic, time, CDR) counts."""
    with RosbagsReader(bag) as reader:
        return Counter((c.topic, int(t), bytes(d)) for c, t, d in reader.messages())


def _refuel(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    rc = cli.main(list(args))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return rc, out, err


def _custom_data(bag: Path) -> dict[str, object]:
    doc = yaml.safe_load((bag / "metadata.yaml").read_text(encoding="utf-8"))
    custom = doc["rosbag2_bagfile_information"]["custom_data"]
    assert isinstance(custom, dict)
    return custom


def test_complete_bag_is_scored_and_marked(
    run_bag: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _custom_data(run_bag) == {INTEGRITY_KEY: "complete"}
    assert not bag_integrity(run_bag).partial
    rc, out, _ = _refuel(capsys, "evaluate", str(run_bag), "--json")
    assert rc == 0
    row = json.loads(out)
    assert row["partial"] is False and row["integrity"] == "complete"
    assert row["crossed"] is True and row["success"] is True


def test_half_truncated_bag_refused_repaired_and_scored_only_as_partial(
    run_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = _copy(run_bag, tmp_path / "cut")
    mcap = bag / "run.mcap"
    chunks = _chunks(run_bag / "run.mcap")
    cut = mcap.stat().st_size // 2
    kept = [m for start, length, ms in chunks if start + length <= cut for m in ms]
    mcap.write_bytes(mcap.read_bytes()[:cut])
    (bag / "metadata.yaml").unlink()  # as a killed recorder leaves it

    mark = bag_integrity(bag)
    assert mark.state is Integrity.INCOMPLETE and not mark.readable
    rc, _, err = _refuel(capsys, "evaluate", str(bag))
    assert rc == EXIT_PARTIAL_REFUSED
    assert str(bag) in err and "incomplete" in err and "--partial" in err
    rc, out, _ = _refuel(capsys, "evaluate", str(bag), "--partial", "--json")
    assert rc == 0
    row = json.loads(out)
    assert row["partial"] is True and row["integrity"] == "incomplete"
    assert not (bag / "metadata.yaml").exists()  # --partial reads, it does not repair

    rc, out, _ = _refuel(capsys, "bag", "repair", str(bag), "--json")
    assert rc == 0
    report = json.loads(out)
    assert report["integrity"] == "repaired" and report["data_complete"] is False
    assert report["messages_recovered"] == len(kept)
    assert report["messages_lost_unknown"] is True
    assert report["lost"][-1]["kind"] == LossKind.TRUNCATED.value
    assert report["lost"][-1]["end_byte"] == cut
    custom = _custom_data(bag)
    assert custom[INTEGRITY_KEY] == "repaired"
    assert all(isinstance(v, str) for v in custom.values())  # rosbag2: map<string, string>
    with RosbagsReader(bag) as reader:
        read_back = reader.storage.metadata.custom
    assert read_back is not None and read_back[INTEGRITY_KEY] == "repaired"
    assert sum(_rosbags_messages(bag).values()) == len(kept)

    rc, _, err = _refuel(capsys, "evaluate", str(bag))
    assert rc == EXIT_PARTIAL_REFUSED and "repaired" in err and str(bag) in err
    rc, out, _ = _refuel(capsys, "evaluate", str(bag), "--partial")
    assert rc == 0
    assert "partial: true (integrity: repaired" in out
    assert "probe never crossed" in out  # the run docked at 12.1 s, after the cut
    rc, out, _ = _refuel(capsys, "evaluate", str(bag), "--partial", "--json")
    row = json.loads(out)
    assert rc == 0 and row["partial"] is True and row["integrity"] == "repaired"
    assert row["repair"]["messages_recovered"] == str(len(kept))
    rc, out, _ = _refuel(capsys, "bag", "info", str(bag), "--json")
    assert rc == 0 and json.loads(out)["integrity"] == "repaired"


@pytest.mark.parametrize("summary", [True, False], ids=["with-summary", "truncated-file"])
def test_corrupt_middle_chunk_keeps_every_later_chunk(
    run_bag: Path, tmp_path: Path, summary: bool
) -> None:
    bag = _copy(run_bag, tmp_path / "bad")
    mcap = bag / "run.mcap"
    chunks = _chunks(run_bag / "run.mcap")
    middle = len(chunks) // 2
    start, length, bad_messages = chunks[middle]
    assert len(chunks) - middle - 1 >= 7
    blob = bytearray(mcap.read_bytes())
    if summary:
        for off in range(start + length // 2, start + length // 2 + 8):  # message bytes: CRC
            blob[off] ^= 0x5A
        end = len(blob)
    else:
        # A mangled length field breaks the framing; no summary to fall back on.
        blob[start + 1 : start + 9] = (length * 3).to_bytes(8, "little")
        end = chunks[-1][0]  # cut inside the last chunk: a killed recorder
        blob = blob[: end + 20]
        (bag / "metadata.yaml").unlink()
    mcap.write_bytes(bytes(blob))

    out = tmp_path / "fixed"
    result = repair_bag(bag, output=out)
    original = _rosbags_messages(run_bag)
    with (run_bag / "run.mcap").open("rb") as bio:
        summary_rec = make_reader(bio).get_summary()
        assert summary_rec is not None
        channel_topics = {cid: ch.topic for cid, ch in summary_rec.channels.items()}
    lost = Counter((channel_topics[m.channel_id], m.log_time, m.data) for m in bad_messages)
    if not summary:
        lost += Counter((channel_topics[m.channel_id], m.log_time, m.data) for m in chunks[-1][2])
    assert _rosbags_messages(out) == original - lost
    dropped = [r for r in result.lost if r.chunk and r.start_byte == start]
    assert len(dropped) == 1
    assert dropped[0].message_count == len(bad_messages)
    assert result.messages_lost == len(bad_messages)
    assert result.chunks_recovered == len(chunks) - (1 if summary else 2)
    assert _custom_data(out)[INTEGRITY_KEY] == "repaired"
    assert _custom_data(out)["refuel.repair.chunks_lost"] == ("1" if summary else "2")


def test_random_truncations_recover_every_complete_chunk(run_bag: Path, tmp_path: Path) -> None:
    chunks = _chunks(run_bag / "run.mcap")
    blob = (run_bag / "run.mcap").read_bytes()
    data_end = chunks[-1][0] + chunks[-1][1]
    rng = random.Random(SEED)
    offsets = sorted(rng.randrange(len(b"\x89MCAP0\r\n"), data_end) for _ in range(TRUNCATIONS))
    target = tmp_path / "t.mcap"
    for cut in offsets:
        target.write_bytes(blob[:cut])
        scan = scan_mcap(target)
        expected = [m for s, n, ms in chunks if s + n <= cut for m in ms]
        assert [(m.log_time, m.data) for m in scan.messages] == [
            (m.log_time, m.data) for m in expected
        ], f"cut at byte {cut}"
        assert scan.complete_chunks == sum(1 for s, n, _ in chunks if s + n <= cut)
        assert all(r.kind is LossKind.TRUNCATED for r in scan.lost), f"cut at byte {cut}"
        assert not scan.data_end


def test_unreadable_bags_fail_cleanly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "junk.mcap").write_bytes(b"not an mcap file at all" * 10)
    for bag in (junk, tmp_path / "missing"):
        rc, out, err = _refuel(capsys, "evaluate", str(bag), "--partial")
        assert rc == 1, err
        assert str(bag) in err and out == ""
    rc, _, err = _refuel(capsys, "bag", "repair", str(junk), "--json")
    assert rc == 1 and "nothing recoverable" in err
