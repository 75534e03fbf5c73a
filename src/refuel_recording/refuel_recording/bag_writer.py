"""Write rosbag2 (version 9, MCAP storage) bags of raw CDR bytes as they came off the wire.

:class:`BagWriter` drives rosbags' rosbag2 ``Writer`` (connections, QoS serialisation,
``metadata.yaml``) with a storage plugin on the MCAP reference writer
(:mod:`refuel_recording.mcap_storage`): message definitions embedded in schema records,
chunks with CRCs, optional lz4/zstd chunk compression. Writing pre-serialised bytes avoids the
deserialisation cost (DESIGN §2, §7).

Durability: finished chunks are written to the OS as they fill (and on :meth:`BagWriter.flush`,
which the recorder calls periodically), so a recorder killed with SIGKILL leaves a ``.mcap``
whose complete chunks are recoverable by ``refuel bag repair``; a clean :meth:`BagWriter.close`
(also on SIGTERM, which the recorder turns into a clean shutdown) writes the summary, the footer
and ``metadata.yaml``.

Example::

    with BagWriter("bags/run1", compression=Compression.ZSTD) as bag:
        bag.add_topic("/chatter", "std_msgs/msg/String")
        bag.write("/chatter", cdr_bytes, log_time_ns=time.time_ns())
"""

from __future__ import annotations

import enum
import math
import re
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Final, Literal, cast

from rosbags.interfaces import (
    Connection,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError

from refuel_recording.definitions import (
    DefinitionSource,
    UnknownTypeError,
    default_definition,
)
from refuel_recording.mcap_storage import Compression, McapStorage

#: rosbag2 bag format version written (Jazzy writes version 9).
ROSBAG2_VERSION: Final[Literal[9]] = 9
#: Default uncompressed chunk size [bytes]: the MCAP C++ writer's default (768 KiB), the one
#: rosbag2_storage_mcap uses; a killed recorder loses at most one chunk (or one flush period).
DEFAULT_CHUNK_SIZE_BYTES = 768 * 1024
#: Smallest accepted chunk size [bytes]; below this the per-chunk overhead dominates.
MIN_CHUNK_SIZE_BYTES = 1024
#: Largest timestamp a bag can hold [ns] (MCAP log_time is uint64; rosbag2 uses int64).
MAX_TIMESTAMP_NS = 2**63 - 1
#: "Infinite" duration as rosbag2 writes it in offered QoS profiles (rmw_time_t of
#: RMW_DURATION_INFINITE: 9223372036 s 854775807 ns).
_QOS_INFINITE = QosTime(sec=9223372036, nsec=854775807)
#: Smallest valid CDR payload: the 4-byte encapsulation header (DESIGN §2: ``00 01 00 00``).
CDR_HEADER_BYTES = 4


#: ``ros_distro`` of our bags' metadata.yaml: refuel speaks ROS 2 Jazzy's wire protocol and
#: message definitions (rosbags' writer puts its own name there; ``ros2 bag info`` shows it).
ROS_DISTRO = "jazzy"
_ROSBAGS_DISTRO_LINE = re.compile(r"^(\s*ros_distro:\s*)rosbags\s*$", re.MULTILINE)


def _name_distro(metadata: Path) -> None:
    """Write :data:`ROS_DISTRO` into a finished bag's ``metadata.yaml``."""
    text = metadata.read_text()
    metadata.write_text(_ROSBAGS_DISTRO_LINE.sub(rf"\g<1>{ROS_DISTRO}", text))


class Integrity(enum.Enum):
    """How complete a bag is, as ``metadata.yaml`` ``custom_data[INTEGRITY_KEY]`` records it.

    ``complete``: closed cleanly by its writer. ``repaired``: rebuilt by ``refuel bag repair``
    from what was left of a damaged or unclosed bag (see the ``refuel.repair.*`` keys).
    ``incomplete``: never closed (no ``metadata.yaml`` or no MCAP summary), never written as a
    mark but what a reader concludes. Only ``complete`` bags hold a whole run.
    """

    COMPLETE = "complete"
    INCOMPLETE = "incomplete"
    REPAIRED = "repaired"


#: ``custom_data`` key of the integrity mark (values: :class:`Integrity`).
INTEGRITY_KEY = "refuel.integrity"
#: Prefix of the ``custom_data`` keys of a repair's loss report.
REPAIR_KEY_PREFIX = "refuel.repair."


class BagWriterError(RuntimeError):
    """A bag cannot be created or written (message names the bag and the problem)."""


def offered_qos(
    *,
    reliable: bool = True,
    transient_local: bool = False,
    depth: int = 10,
    keep_all: bool = False,
) -> Qos:
    """A rosbag2 ``offered_qos_profiles`` entry (``ros2 bag play`` republishes with it).

    ``depth`` is the keep-last history depth [samples] (ignored for keep-all).
    """
    if depth < 0:
        raise ValueError(f"QoS depth must be >= 0, got {depth}")
    return Qos(
        history=QosHistory.KEEP_ALL if keep_all else QosHistory.KEEP_LAST,
        depth=depth,
        reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        durability=QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
        deadline=_QOS_INFINITE,
        lifespan=_QOS_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_QOS_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


class BagWriter:
    """A rosbag2 MCAP bag being written; a context manager with idempotent :meth:`close`.

    Args:
        path: bag folder to create (must not exist); the file inside is ``<name>.mcap``.
        compression: chunk compression.
        chunk_size_bytes: uncompressed chunk size at which a chunk is finished and written.
        definitions: resolves a ROS type to ``(definition text, RIHS01 hash)``; the default asks
            the message layer, then rosbags' Jazzy typestore.
        custom_data: string pairs stored in ``metadata.yaml``'s ``custom_data`` (and in the
            MCAP's rosbag2 metadata record). Unless it sets :data:`INTEGRITY_KEY`, the bag is
            marked ``complete``: both are written only by a clean :meth:`close`, so a bag whose
            writer died carries no mark (and no ``metadata.yaml``).

    Thread-safe: a lock serialises ``add_topic``/``write``/``flush``/``close``.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        compression: Compression = Compression.NONE,
        chunk_size_bytes: int = DEFAULT_CHUNK_SIZE_BYTES,
        definitions: DefinitionSource = default_definition,
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        if not isinstance(compression, Compression):
            raise ValueError(f"compression must be a Compression, got {compression!r}")
        if isinstance(chunk_size_bytes, bool) or not isinstance(chunk_size_bytes, int):
            raise ValueError(f"chunk_size_bytes must be an integer, got {chunk_size_bytes!r}")
        if chunk_size_bytes < MIN_CHUNK_SIZE_BYTES:
            raise ValueError(
                f"chunk_size_bytes must be >= {MIN_CHUNK_SIZE_BYTES}, got {chunk_size_bytes}"
            )
        self.path = Path(path)
        self.compression = compression
        self.chunk_size_bytes = chunk_size_bytes
        self._definitions = definitions
        self._custom_data = {INTEGRITY_KEY: Integrity.COMPLETE.value, **(custom_data or {})}
        self._lock = threading.Lock()
        self._writer: Writer | None = None
        self._storage: McapStorage | None = None
        self._connections: dict[str, Connection] = {}
        self._counts: dict[str, int] = {}
        self._closed = False

    # -- lifecycle -------------------------------------------------------------------------
    def open(self) -> BagWriter:
        """Create the bag folder and the ``.mcap`` file; raises :class:`BagWriterError`."""
        with self._lock:
            if self._writer is not None:
                return self
            if self._closed:
                raise BagWriterError(f"bag {self.path} was already closed")
            if self.path.exists():
                raise BagWriterError(f"bag {self.path} exists already, not overwriting")
            if not self.path.parent.is_dir():
                raise BagWriterError(f"parent folder of bag {self.path} does not exist")
            writer = Writer(self.path, version=ROSBAG2_VERSION, storage_plugin=StoragePlugin.MCAP)
            compression, chunk = self.compression, self.chunk_size_bytes

            def make_storage(path: Path, _mode: object) -> McapStorage:
                storage = McapStorage(path, compression, chunk)
                self._storage = storage
                return storage

            # rosbags instantiates ``STORAGE_PLUGINS[plugin](path, mode)`` in ``open``; an
            # instance attribute swaps in our storage without touching the rosbags class.
            writer.STORAGE_PLUGINS = cast(Any, {StoragePlugin.MCAP: make_storage})
            for key, value in self._custom_data.items():
                writer.set_custom_data(str(key), str(value))
            try:
                writer.open()
            except (WriterError, OSError) as exc:
                raise BagWriterError(f"cannot create bag {self.path}: {exc}") from exc
            self._writer = writer
            return self

    def close(self) -> None:
        """Finish the last chunk, write the MCAP summary/footer and ``metadata.yaml``.

        Idempotent. If closing fails the file is left as a truncated bag (repairable) and the
        error is raised as :class:`BagWriterError`.
        """
        with self._lock:
            writer, self._writer = self._writer, None
            self._closed = True
            if writer is None:
                return
            try:
                writer.close()
            except Exception as exc:
                writer.abort()
                raise BagWriterError(f"closing bag {self.path} failed: {exc}") from exc
            finally:
                self._storage = None
            try:
                _name_distro(self.path / "metadata.yaml")
            except OSError as exc:
                raise BagWriterError(f"naming the distro of bag {self.path}: {exc}") from exc

    def abort(self) -> None:
        """Close the file without summary or ``metadata.yaml`` (as if the process had died)."""
        with self._lock:
            writer, self._writer = self._writer, None
            self._closed = True
            self._storage = None
            if writer is not None:
                writer.abort()

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # Even after an error the data written so far is worth a readable bag.
        self.close()

    def __del__(self) -> None:
        if getattr(self, "_writer", None) is not None:
            self.abort()

    # -- topics and messages ---------------------------------------------------------------
    @property
    def is_open(self) -> bool:
        return self._writer is not None

    def has_topic(self, topic: str) -> bool:
        return topic in self._connections

    @property
    def topics(self) -> dict[str, str]:
        """Topic -> ROS type of every topic added so far."""
        return {t: c.msgtype for t, c in self._connections.items()}

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return dict(self._counts)

    @property
    def message_count(self) -> int:
        return sum(self._counts.values())

    def add_topic(
        self,
        topic: str,
        ros_type: str,
        *,
        offered_qos_profiles: Sequence[Qos] = (),
        definition: tuple[str, str] | None = None,
    ) -> None:
        """Declare a topic (at any time while recording).

        Adding the same topic again with the same type is a no-op; with another type it is an
        error (one type per topic, as ROS 2 requires). ``definition`` overrides the definition
        source with ``(definition text, RIHS01 hash)``.
        """
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise BagWriterError(f"topic must be an absolute name like '/x', got {topic!r}")
        with self._lock:
            writer = self._require_open()
            known = self._connections.get(topic)
            if known is not None:
                if known.msgtype != ros_type:
                    raise BagWriterError(
                        f"topic {topic} already recorded with type {known.msgtype}, "
                        f"not {ros_type}"
                    )
                return
            try:
                msgdef, digest = definition or self._definitions(ros_type)
            except UnknownTypeError as exc:
                raise BagWriterError(f"cannot record {topic}: {exc}") from exc
            try:
                conn = writer.add_connection(
                    topic,
                    ros_type,
                    msgdef=msgdef,
                    rihs01=digest,
                    offered_qos_profiles=list(offered_qos_profiles),
                )
            except WriterError as exc:
                raise BagWriterError(f"cannot record {topic}: {exc}") from exc
            self._connections[topic] = conn
            self._counts[topic] = 0

    def write(self, topic: str, data: bytes | bytearray | memoryview, log_time_ns: int) -> None:
        """Append one serialised (CDR) message received at ``log_time_ns`` [ns since epoch].

        Raises :class:`BagWriterError` for an unknown topic, a closed bag, an out-of-range time
        or a payload shorter than the CDR header.
        """
        conn = self._connections.get(topic)
        if conn is None:
            raise BagWriterError(f"topic {topic} was not added to bag {self.path}")
        if isinstance(log_time_ns, bool) or not isinstance(log_time_ns, int):
            if isinstance(log_time_ns, float) and math.isfinite(log_time_ns):
                log_time_ns = int(log_time_ns)
            else:
                raise BagWriterError(f"log_time_ns must be an integer, got {log_time_ns!r}")
        if not 0 <= log_time_ns <= MAX_TIMESTAMP_NS:
            raise BagWriterError(f"log_time_ns {log_time_ns} outside [0, 2^63)")
        if len(data) < CDR_HEADER_BYTES:
            raise BagWriterError(
                f"message on {topic} has {len(data)} bytes, less than a CDR header"
            )
        with self._lock:
            writer = self._require_open()
            writer.write(conn, log_time_ns, data if isinstance(data, bytes) else bytes(data))
            self._counts[topic] += 1

    def flush(self, *, fsync: bool = False) -> None:
        """Finish the chunk in progress and hand it to the OS (``fsync`` also to the disk)."""
        with self._lock:
            if self._storage is not None:
                self._storage.flush(fsync=fsync)

    def _require_open(self) -> Writer:
        if self._writer is None:
            state = "closed" if self._closed else "not open"
            raise BagWriterError(f"bag {self.path} is {state}")
        return self._writer
