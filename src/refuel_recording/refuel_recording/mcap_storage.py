"""rosbags storage plugin that writes the ``.mcap`` through the MCAP reference writer.

rosbags' own MCAP storage (0.11.9) writes chunk CRCs as 0 ("not computed"), compresses only with
zstd and keeps finished chunks in a buffered file object. This plugin keeps rosbags' rosbag2
``Writer`` in charge of connections, QoS serialisation and ``metadata.yaml``, and hands the file
format to ``mcap.writer.Writer`` so that

* every chunk carries the CRC-32 of its uncompressed records and the footer a summary CRC
  (MCAP spec, "Chunk" and "Footer" records);
* chunks are compressed with none, lz4 or zstd;
* each finished chunk goes straight to the operating system (unbuffered file), so a recorder that
  is killed leaves every complete chunk on disk (see :mod:`refuel_recording.repair`).

The channel metadata keys follow rosbag2_storage_mcap (Jazzy): ``offered_qos_profiles`` (the
YAML QoS list) and ``topic_type_hash`` (RIHS01); the schema encoding is ``ros2msg`` or
``ros2idl``, the message encoding ``cdr`` and the file profile ``ros2``.
"""

from __future__ import annotations

import enum
import os
from pathlib import Path
from typing import Any

from mcap.writer import CompressionType
from mcap.writer import Writer as McapFileWriter
from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinitionFormat

#: MCAP profile for ROS 2 CDR data (MCAP spec, appendix "Well-known profiles").
ROS2_PROFILE = "ros2"
#: Name and key under which rosbag2 stores its serialized metadata in the MCAP file
#: (rosbag2_storage_mcap, Jazzy: metadata record "rosbag2", key "serialized_metadata").
ROSBAG2_METADATA_NAME = "rosbag2"
ROSBAG2_METADATA_KEY = "serialized_metadata"
#: Library string written in the MCAP header.
LIBRARY_ID = "refuel-recorder (rosbags rosbag2 + mcap writer)"


class Compression(enum.Enum):
    """Chunk compression of a bag (MCAP chunk ``compression`` field)."""

    NONE = "none"
    LZ4 = "lz4"
    ZSTD = "zstd"


_MCAP_COMPRESSION = {
    Compression.NONE: CompressionType.NONE,
    Compression.LZ4: CompressionType.LZ4,
    Compression.ZSTD: CompressionType.ZSTD,
}


class _DirectFile:
    """Unbuffered, write-only file: every ``write`` is a ``write(2)`` to the OS.

    The MCAP writer only writes to its stream when a chunk is finished (messages accumulate in
    its chunk builder), so this costs one system call per chunk and guarantees that finished
    chunks survive the death of the process. It is deliberately not a ``RawIOBase`` (the MCAP
    writer would wrap that in a buffer).
    """

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._pos = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
            self._pos += written
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        """Nothing is buffered in user space."""

    def fsync(self) -> None:
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class McapStorage:
    """rosbags ``StorageWriter`` (``add_msgtype``, ``add_connection``, ``write``, ``close``,
    ``abort``) on top of ``mcap.writer.Writer``.

    ``path`` is the bag folder; the file is ``<folder>/<folder name>.mcap`` as rosbag2 names it.
    """

    def __init__(self, path: Path, compression: Compression, chunk_size_bytes: int) -> None:
        self.path = path / f"{path.name}.mcap"
        self._file = _DirectFile(self.path)
        self._writer = McapFileWriter(
            self._file,  # type: ignore[arg-type]
            chunk_size=chunk_size_bytes,
            compression=_MCAP_COMPRESSION[compression],
            enable_crcs=True,
        )
        self._writer.start(profile=ROS2_PROFILE, library=LIBRARY_ID)
        self._schema_ids: dict[str, int] = {}
        self._channel_ids: dict[int, int] = {}
        self._open = True

    def add_msgtype(self, connection: Connection) -> None:
        encoding = (
            "ros2idl" if connection.msgdef.format == MessageDefinitionFormat.IDL else "ros2msg"
        )
        self._schema_ids[connection.msgtype] = self._writer.register_schema(
            name=connection.msgtype, encoding=encoding, data=connection.msgdef.data.encode()
        )

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        ext: Any = connection.ext
        assert isinstance(ext, ConnectionExtRosbag2)
        self._channel_ids[connection.id] = self._writer.register_channel(
            topic=connection.topic,
            message_encoding=ext.serialization_format,
            schema_id=self._schema_ids[connection.msgtype],
            metadata={
                "offered_qos_profiles": offered_qos_profiles,
                "topic_type_hash": connection.digest,
            },
        )

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        self._writer.add_message(
            channel_id=self._channel_ids[connection.id],
            log_time=timestamp,
            data=bytes(data),
            publish_time=timestamp,
        )

    def flush(self, *, fsync: bool = False) -> None:
        """Finish the chunk in progress (if it holds messages) and hand it to the OS."""
        if not self._open:
            return
        self._writer.flush()
        if fsync:
            self._file.fsync()

    def close(self, version: int, metadata: str) -> None:
        """Write the rosbag2 metadata record, the summary section and the footer."""
        _ = version
        self._writer.flush()
        self._writer.add_metadata(ROSBAG2_METADATA_NAME, {ROSBAG2_METADATA_KEY: metadata})
        self._writer.finish()
        self._file.close()
        self._open = False

    def abort(self) -> None:
        """Close without summary or footer (the file then needs ``refuel bag repair``)."""
        self._file.close()
        self._open = False
