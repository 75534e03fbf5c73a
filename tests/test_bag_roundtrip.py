"""BagWriter -> rosbags AnyReader / mcap_ros2 decoder / our reading API: bytes, types, times."""

from __future__ import annotations

import random
import zlib
from pathlib import Path

import pytest
import refuel_msgs_py as msgs
from mcap.reader import make_reader
from mcap.stream_reader import get_chunk_data_stream
from mcap_ros2.decoder import DecoderFactory
from refuel_recording.bag_reader import BagProblem, bag_summary
from refuel_recording.bag_writer import offered_qos
from rosbags.highlevel import AnyReader
from rosbags.interfaces import QosDurability, QosReliability

from refuel_recording import BagError, BagWriter, BagWriterError, Compression, open_bag

SEED = 20240611
BASE_NS = 1_700_000_000_000_000_000
N_POSES = 400
N_STRINGS = 300


def _pose(i: int, rng: random.Random) -> object:
    time_cls = msgs.get_class("builtin_interfaces/msg/Time")
    header = msgs.get_class("std_msgs/msg/Header")(
        stamp=time_cls(sec=1000 + i, nanosec=i * 1000), frame_id="map"
    )
    point = msgs.get_class("geometry_msgs/msg/Point")(
        x=rng.uniform(-50, 50), y=rng.uniform(-50, 50), z=rng.uniform(5900, 6100)
    )
    pose = msgs.get_class("geometry_msgs/msg/Pose")(position=point)
    return msgs.get_class("geometry_msgs/msg/PoseStamped")(header=header, pose=pose)


def _write_sample_bag(path: Path, compression: Compression, chunk: int = 4096) -> list[tuple]:
    """Write poses and strings (strings topic added mid-way); returns (topic, t_ns, data)."""
    rng = random.Random(SEED)
    written: list[tuple] = []
    with BagWriter(path, compression=compression, chunk_size_bytes=chunk) as bag:
        bag.add_topic(
            "/drogue_pose",
            "geometry_msgs/msg/PoseStamped",
            offered_qos_profiles=[offered_qos(reliable=False, depth=5)],
        )
        for i in range(N_POSES):
            data = msgs.serialize(_pose(i, rng))
            t = BASE_NS + i * 10_000_000
            bag.write("/drogue_pose", data, t)
            written.append(("/drogue_pose", t, data))
            if i == N_POSES // 2:
                # A topic discovered while recording.
                bag.add_topic(
                    "/chatter",
                    "std_msgs/msg/String",
                    offered_qos_profiles=[offered_qos(transient_local=True, depth=1)],
                )
            if i > N_POSES // 2 and i - N_POSES // 2 <= N_STRINGS:
                text = f"msg {i} " + "x" * rng.randint(0, 90)
                s = msgs.get_class("std_msgs/msg/String")(data=text)
                data = msgs.serialize(s)
                bag.write("/chatter", data, t + 1)
                written.append(("/chatter", t + 1, data))
    return written


@pytest.mark.parametrize("compression", list(Compression))
def test_round_trip_three_readers(tmp_path: Path, compression: Compression) -> None:
    bag_path = tmp_path / "run"
    written = _write_sample_bag(bag_path, compression)
    n_strings = sum(1 for w in written if w[0] == "/chatter")
    assert n_strings > 100

    # 1) rosbags AnyReader on the bag folder (metadata.yaml + .mcap).
    with AnyReader([bag_path], default_typestore=msgs.typestore()) as reader:
        got = [(c.topic, t, bytes(d)) for c, t, d in reader.messages()]
        types = {c.topic: c.msgtype for c in reader.connections}
        hashes = {c.topic: c.digest for c in reader.connections}
        first_pose = next(
            reader.deserialize(d, c.msgtype)
            for c, _, d in reader.messages()
            if c.topic == "/drogue_pose"
        )
    assert sorted(got) == sorted(written)
    assert types == {
        "/drogue_pose": "geometry_msgs/msg/PoseStamped",
        "/chatter": "std_msgs/msg/String",
    }
    assert hashes["/drogue_pose"] == msgs.type_hash("geometry_msgs/msg/PoseStamped")
    expected_first = msgs.deserialize("geometry_msgs/msg/PoseStamped", written[0][2])
    assert first_pose.pose.position.x == expected_first.pose.position.x
    assert first_pose.header.frame_id == "map"

    # 2) The mcap_ros2 decoder, from the schemas embedded in the file.
    mcap_file = bag_path / "run.mcap"
    with mcap_file.open("rb") as bio:
        decoded = list(
            make_reader(bio, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
        )
    assert len(decoded) == len(written)
    by_time = {(w[0], w[1]): w[2] for w in written}
    for schema, channel, message, ros_msg in decoded:
        ref = msgs.deserialize(schema.name, by_time[(channel.topic, message.log_time)])
        if channel.topic == "/chatter":
            assert ros_msg.data == ref.data
        else:
            assert ros_msg.pose.position.z == ref.pose.position.z
            assert ros_msg.header.stamp.sec == ref.header.stamp.sec

    # 3) Our reading API: log-time order, topic filter, raw and decoded.
    with open_bag(bag_path) as bag:
        raw = list(bag.messages(raw=True))
        assert [m.log_time_ns for m in raw] == sorted(m.log_time_ns for m in raw)
        assert sorted((m.topic, m.log_time_ns, m.message) for m in raw) == sorted(written)
        strings = list(bag.messages(topics=["/chatter"]))
        assert len(strings) == n_strings
        assert all(m.ros_type == "std_msgs/msg/String" for m in strings)
        assert strings[0].message.data.startswith("msg ")
        qos = bag.topics["/chatter"].offered_qos[0]
        assert qos.durability is QosDurability.TRANSIENT_LOCAL
        assert bag.topics["/drogue_pose"].offered_qos[0].reliability is QosReliability.BEST_EFFORT
        with pytest.raises(BagError):
            list(bag.messages(topics=["/nope"]))


def test_chunks_carry_valid_crcs_and_compression(tmp_path: Path) -> None:
    bag_path = tmp_path / "crc"
    _write_sample_bag(bag_path, Compression.ZSTD, chunk=2048)
    with (bag_path / "crc.mcap").open("rb") as bio:
        reader = make_reader(bio)
        summary = reader.get_summary()
        assert summary is not None
        assert len(summary.chunk_indexes) > 3
        for index in summary.chunk_indexes:
            assert index.compression == "zstd"
            bio.seek(index.chunk_start_offset + 9)
            from mcap.data_stream import ReadDataStream
            from mcap.records import Chunk

            chunk = Chunk.read(ReadDataStream(bio))
            assert chunk.uncompressed_crc != 0
            stream, length = get_chunk_data_stream(chunk)
            assert zlib.crc32(stream.read(length)) == chunk.uncompressed_crc
    summary = bag_summary(bag_path)
    assert summary.verified and summary.compression == ("zstd",)
    assert summary.chunk_count > 3


def test_summary_counts_times_and_missing_metadata(tmp_path: Path) -> None:
    bag_path = tmp_path / "sum"
    written = _write_sample_bag(bag_path, Compression.NONE)
    s = bag_summary(bag_path)
    assert s.message_count == len(written)
    assert s.start_ns == min(w[1] for w in written)
    assert s.end_ns == max(w[1] for w in written)
    assert s.duration_s == pytest.approx((s.end_ns - s.start_ns) / 1e9)
    counts = {t.topic: t.message_count for t in s.topics}
    assert counts["/drogue_pose"] == N_POSES
    # Without metadata.yaml the .mcap alone still reads back everything.
    (bag_path / "metadata.yaml").unlink()
    s2 = bag_summary(bag_path)
    assert not s2.has_metadata_yaml
    assert s2.message_count == len(written)
    with open_bag(bag_path) as bag:
        assert sum(1 for _ in bag.messages(raw=True)) == len(written)


def test_writer_rejects_bad_input(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="chunk_size_bytes"):
        BagWriter(tmp_path / "x", chunk_size_bytes=10)
    with BagWriter(tmp_path / "b") as bag:
        bag.add_topic("/a", "std_msgs/msg/String")
        bag.add_topic("/a", "std_msgs/msg/String")  # same again: no-op
        with pytest.raises(BagWriterError, match="already recorded with type"):
            bag.add_topic("/a", "std_msgs/msg/Bool")
        with pytest.raises(BagWriterError, match="no message definition"):
            bag.add_topic("/b", "nope_msgs/msg/Nothing")
        with pytest.raises(BagWriterError, match="absolute"):
            bag.add_topic("relative", "std_msgs/msg/String")
        with pytest.raises(BagWriterError, match="was not added"):
            bag.write("/zzz", b"\x00\x01\x00\x00", 1)
        with pytest.raises(BagWriterError, match="outside"):
            bag.write("/a", b"\x00\x01\x00\x00", -5)
        with pytest.raises(BagWriterError, match="integer"):
            bag.write("/a", b"\x00\x01\x00\x00", float("nan"))  # type: ignore[arg-type]
        with pytest.raises(BagWriterError, match="CDR header"):
            bag.write("/a", b"\x00", 1)
        bag.write("/a", msgs.serialize(msgs.get_class("std_msgs/msg/String")(data="ok")), 7)
        assert bag.counts == {"/a": 1}
    bag.close()  # idempotent
    with pytest.raises(BagWriterError, match="closed"):
        bag.write("/a", b"\x00\x01\x00\x00", 1)
    with pytest.raises(BagWriterError, match="exists already"):
        BagWriter(tmp_path / "b").open()
    assert bag_summary(tmp_path / "b").message_count == 1


def test_missing_and_foreign_paths_are_bag_errors(tmp_path: Path) -> None:
    with pytest.raises(BagError) as err:
        bag_summary(tmp_path / "absent")
    assert err.value.problem is BagProblem.MISSING
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"definitely not an mcap file" * 10)
    with pytest.raises(BagError) as err:
        bag_summary(junk)
    assert err.value.problem is BagProblem.NOT_A_BAG
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(BagError) as err:
        bag_summary(empty)
    assert err.value.problem is BagProblem.NOT_A_BAG


def test_every_message_type_round_trips(tmp_path: Path) -> None:
    """All types of the message layer: bytes back unchanged, decoded by our reader like the
    message layer decodes them, decodable by mcap_ros2; AnyReader agrees except where it
    recomputes a different hash for ``char`` fields (rosbags vs rosidl, DESIGN §2)."""
    from refuel_bringup.commands.graph_tools import to_plain

    bag_path = tmp_path / "all"
    written = {}
    with BagWriter(bag_path) as bag:
        for i, ros_type in enumerate(msgs.ALL_TYPES):
            topic = f"/type_{i}"
            data = msgs.serialize(msgs.get_class(ros_type)())
            bag.add_topic(topic, ros_type)
            bag.write(topic, data, BASE_NS + i)
            written[topic] = (ros_type, data)
    with open_bag(bag_path) as bag:
        for m in bag.messages():
            ros_type, data = written[m.topic]
            assert m.ros_type == ros_type
            assert to_plain(m.message) == to_plain(msgs.deserialize(ros_type, data)), ros_type
        assert {m.topic: m.message for m in bag.messages(raw=True)} == {
            t: d for t, (_, d) in written.items()
        }
    with (bag_path / "all.mcap").open("rb") as bio:
        reader = make_reader(bio, decoder_factories=[DecoderFactory()])
        assert sum(1 for _ in reader.iter_decoded_messages()) == len(msgs.ALL_TYPES)
    store = msgs.typestore()
    char_types = {t for t in msgs.ALL_TYPES if store.hash_rihs01(t) != msgs.type_hash(t)}
    assert "std_msgs/msg/Char" in char_types
    with pytest.raises(Exception, match="hash mismatch"):
        with AnyReader([bag_path]) as reader:
            pass
    plain = tmp_path / "no_char"
    with BagWriter(plain) as bag:
        for topic, (ros_type, data) in written.items():
            if ros_type not in char_types:
                bag.add_topic(topic, ros_type)
                bag.write(topic, data, BASE_NS)
    with AnyReader([plain]) as reader:
        got = {c.topic: bytes(d) for c, _, d in reader.messages()}
    assert got == {t: d for t, (rt, d) in written.items() if rt not in char_types}
