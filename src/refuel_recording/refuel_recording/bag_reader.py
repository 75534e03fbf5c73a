"""Read rosbag2 MCAP bags (ours or any rosbag2 v9 MCAP bag) with rosbags.

Built on rosbags' rosbag2 ``Reader`` and a typestore made from the message definitions embedded
in the bag (the bag's own types win; the message layer's Jazzy + refuel_msgs store decodes types
without an embedded definition). This is what rosbags' ``AnyReader`` does, minus its RIHS01 check:
that check recomputes hashes with rosbags' rule for ``char`` fields, which differs from rosidl's
(DESIGN §2), so ``AnyReader`` refuses bags holding e.g. ``std_msgs/msg/Char`` or
``rmw_dds_common`` types with their real Jazzy hashes.

Public API::

    with open_bag("bags/run1") as bag:             # folder, folder without metadata.yaml, or .mcap
        print(bag.summary.message_count, bag.topics)
        for m in bag.messages(topics=["/receiver/odom"]):      # decoded (rosbags dataclasses)
            print(m.topic, m.ros_type, m.log_time_ns, m.message)
        for m in bag.messages(raw=True):                       # m.message is the CDR bytes

    summary = bag_summary("bags/run1")              # BagSummary; verify=True reads every chunk
    mark = bag_integrity("bags/run1")               # complete / incomplete / repaired
    if mark.partial: ...                            # not a whole run

Every problem (missing path, not a bag, truncated by a killed recorder, corrupt chunk, CRC
mismatch, undecodable message) is raised as :class:`BagError` with a one-line message that names
the bag and, where it applies, the way out (``refuel bag repair``). A bag whose ``metadata.yaml``
is missing is read from its ``.mcap`` alone.
"""

from __future__ import annotations

import contextlib
import enum
import functools
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import refuel_msgs_py
from rosbags.interfaces import Connection, MessageDefinitionFormat, Qos
from rosbags.rosbag2 import Reader as Rosbag2Reader
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from refuel_recording.bag_writer import INTEGRITY_KEY, REPAIR_KEY_PREFIX, Integrity
from refuel_recording.mcap_scan import FooterState, check_footer, scan_mcap
from refuel_recording.mcap_storage import ROSBAG2_METADATA_KEY, ROSBAG2_METADATA_NAME

#: Nanoseconds per second.
NS_PER_S = 1_000_000_000


class BagProblem(enum.Enum):
    """Why a bag cannot be read."""

    MISSING = "missing"
    NOT_A_BAG = "not a bag"
    TRUNCATED = "truncated"
    CORRUPT = "corrupt"
    UNSUPPORTED = "unsupported"


class BagError(Exception):
    """A bag cannot be read; ``str(err)`` is one line naming the bag and the problem."""

    def __init__(self, path: Path | str, problem: BagProblem, detail: str) -> None:
        super().__init__(f"bag {path}: {problem.value}: {detail}")
        self.path = Path(path)
        self.problem = problem
        self.detail = detail


@dataclass(frozen=True)
class TopicSummary:
    """One topic of a bag: name, ROS type, messages, RIHS01 hash, offered QoS profiles."""

    topic: str
    ros_type: str
    message_count: int
    type_hash: str
    offered_qos: tuple[Qos, ...]


@dataclass(frozen=True)
class BagSummary:
    """What ``refuel bag info`` prints.

    Times are nanoseconds since the epoch of the recorded clock (wall or sim time);
    ``end_ns`` is the last message's time (inclusive); ``duration_s`` is ``end - start`` [s].
    """

    path: Path
    files: tuple[Path, ...]
    has_metadata_yaml: bool
    topics: tuple[TopicSummary, ...]
    message_count: int
    start_ns: int
    end_ns: int
    size_bytes: int
    chunk_count: int
    compression: tuple[str, ...]
    verified: bool

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) / NS_PER_S if self.message_count else 0.0


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: ``message`` is a decoded rosbags object, or ``bytes`` when raw."""

    topic: str
    ros_type: str
    log_time_ns: int
    message: Any


@dataclass(frozen=True)
class _Location:
    """Where a bag's data lives: ``reader_path`` is what the rosbag2 reader opens."""

    root: Path
    mcap_files: tuple[Path, ...]
    has_metadata_yaml: bool
    reader_path: Path


def _locate(path: Path) -> _Location:
    if not path.exists():
        raise BagError(path, BagProblem.MISSING, "no such file or folder")
    if path.is_file():
        if path.suffix != ".mcap":
            raise BagError(path, BagProblem.NOT_A_BAG, "expected a bag folder or a .mcap file")
        return _Location(path, (path,), False, path)
    mcaps = tuple(sorted(p for p in path.iterdir() if p.is_file() and p.suffix == ".mcap"))
    has_yaml = (path / "metadata.yaml").is_file()
    if has_yaml:
        files = _files_from_metadata(path)
        return _Location(path, files, True, path)
    if not mcaps:
        if any(p.suffix == ".db3" for p in path.iterdir()):
            raise BagError(path, BagProblem.UNSUPPORTED, "sqlite3 storage is not supported")
        raise BagError(path, BagProblem.NOT_A_BAG, "no metadata.yaml and no .mcap file")
    if len(mcaps) > 1:
        raise BagError(
            path,
            BagProblem.UNSUPPORTED,
            f"no metadata.yaml and {len(mcaps)} .mcap files; run `refuel bag repair {path}`",
        )
    return _Location(path, mcaps, False, mcaps[0])


def _files_from_metadata(path: Path) -> tuple[Path, ...]:
    import yaml

    meta_path = path / "metadata.yaml"
    try:
        doc = yaml.safe_load(meta_path.read_text(encoding="utf-8"))
        info = doc["rosbag2_bagfile_information"]
        names = [str(x) for x in info["relative_file_paths"]]
        storage = str(info.get("storage_identifier", ""))
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(
            path,
            BagProblem.CORRUPT,
            f"metadata.yaml is unreadable ({type(exc).__name__}); "
            f"run `refuel bag repair {path}` to rebuild it from the .mcap",
        ) from None
    if storage != "mcap":
        raise BagError(path, BagProblem.UNSUPPORTED, f"storage '{storage}' (only mcap)")
    files = tuple(path / Path(n).name for n in names)
    missing = [f.name for f in files if not f.is_file()]
    if missing:
        raise BagError(path, BagProblem.MISSING, f"files listed in metadata.yaml: {missing}")
    return files


def _check_files(loc: _Location) -> None:
    """Raise for a ``.mcap`` that is not MCAP, is truncated or has a corrupt summary."""
    for mcap in loc.mcap_files:
        try:
            check = check_footer(mcap)
        except OSError as exc:
            raise BagError(loc.root, BagProblem.MISSING, f"{mcap.name}: {exc.strerror}") from None
        if check.state is FooterState.OK:
            continue
        if check.state is FooterState.NOT_MCAP:
            raise BagError(loc.root, BagProblem.NOT_A_BAG, f"{mcap.name} is {check.state.value}")
        if check.state is FooterState.TRUNCATED:
            scan = scan_mcap(mcap, keep_messages=False)
            damaged = (
                f" ({scan.damaged_chunks} damaged or partly written chunks are lost)"
                if scan.damaged_chunks
                else ""
            )
            raise BagError(
                loc.root,
                BagProblem.TRUNCATED,
                f"{mcap.name} has no MCAP footer (recorder killed?); "
                f"{scan.message_count} messages in {scan.complete_chunks} complete chunks "
                f"are recoverable with `refuel bag repair {loc.root}`{damaged}",
            )
        raise BagError(
            loc.root,
            BagProblem.CORRUPT,
            f"{mcap.name}: {check.state.value}; `refuel bag repair {loc.root}` keeps the "
            "sound chunks",
        )


def _default_typestore() -> Any:
    return refuel_msgs_py.typestore()


def _corrupt(path: Path, exc: BaseException) -> BagError:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return BagError(path, BagProblem.CORRUPT, f"{text} (`refuel bag repair {path}` keeps the "
                    "sound chunks)")


#: Separator of the per-file IDL definitions rosbag2 concatenates (rosbag2 "ros2idl" format).
_IDL_SEPARATOR = "=" * 80 + "\n"


@functools.lru_cache(maxsize=1024)
def _parse_msg(text: str, msgtype: str) -> Mapping[str, Any]:
    """Parsed ``ros2msg`` definition (cached: parsing dominates opening a bag, and a campaign
    opens many bags with the same types)."""
    return MappingProxyType(dict(get_types_from_msg(text, msgtype)))


def _bag_typestore(connections: list[Connection], default: Any) -> Any:
    """A typestore with every type defined in the bag (``default`` for undefined ones)."""
    types: dict[str, Any] = {}
    for conn in connections:
        fmt, text = conn.msgdef.format, conn.msgdef.data
        if fmt == MessageDefinitionFormat.MSG and text:
            types.update(_parse_msg(text, conn.msgtype))
        elif fmt == MessageDefinitionFormat.IDL and text:
            parts = text.split(_IDL_SEPARATOR)[1:] if text.startswith(_IDL_SEPARATOR) else [text]
            for part in parts:
                idl = part.split("\n", 1)[1] if part.startswith("IDL: ") else part
                types.update(get_types_from_idl(idl))
    missing = {c.msgtype for c in connections} - set(types)
    if missing and default is not None:
        # Undefined types come from the default store; the bag's own definitions still win.
        types = {**default.fielddefs, **types}
    store = get_typestore(Stores.EMPTY)
    store.register(types)
    return store


class Bag:
    """An open bag (from :func:`open_bag`): topics, summary and a message iterator."""

    def __init__(self, loc: _Location, reader: Rosbag2Reader, store: Any) -> None:
        self._loc = loc
        self._reader = reader
        self._store = store

    @property
    def path(self) -> Path:
        return self._loc.root

    @property
    def topics(self) -> dict[str, TopicSummary]:
        """Topic name -> :class:`TopicSummary`."""
        out: dict[str, TopicSummary] = {}
        for conn in self._reader.connections:
            known = out.get(conn.topic)
            count = conn.msgcount + (known.message_count if known else 0)
            qos = tuple(getattr(conn.ext, "offered_qos_profiles", ()) or ())
            out[conn.topic] = TopicSummary(conn.topic, conn.msgtype, count, conn.digest, qos)
        return dict(sorted(out.items()))

    @property
    def summary(self) -> BagSummary:
        """Summary from the bag's index (not verified; see :func:`bag_summary`)."""
        return self._summary(verified=False, chunks=0, compression=())

    def _summary(
        self, *, verified: bool, chunks: int, compression: tuple[str, ...]
    ) -> BagSummary:
        count = int(self._reader.message_count)
        start = int(self._reader.start_time) if count else 0
        # rosbags reports end_time one nanosecond past the last message.
        end = int(self._reader.end_time) - 1 if count else 0
        size = sum(f.stat().st_size for f in self._loc.mcap_files)
        meta = self._loc.root / "metadata.yaml"
        if self._loc.has_metadata_yaml:
            size += meta.stat().st_size
        return BagSummary(
            path=self._loc.root,
            files=self._loc.mcap_files,
            has_metadata_yaml=self._loc.has_metadata_yaml,
            topics=tuple(self.topics.values()),
            message_count=count,
            start_ns=start,
            end_ns=end,
            size_bytes=size,
            chunk_count=chunks,
            compression=compression,
            verified=verified,
        )

    def messages(
        self,
        topics: Iterable[str] | None = None,
        *,
        raw: bool = False,
        start_ns: int | None = None,
        stop_ns: int | None = None,
    ) -> Iterator[BagMessage]:
        """Messages in log-time order, optionally only ``topics`` and ``start_ns <= t < stop_ns``.

        ``raw=True`` yields the CDR bytes; otherwise rosbags-decoded objects. A damaged chunk
        or an undecodable message raises :class:`BagError`.
        """
        wanted = None if topics is None else set(topics)
        if wanted is not None:
            unknown = wanted - {c.topic for c in self._reader.connections}
            if unknown:
                raise BagError(
                    self.path, BagProblem.MISSING, f"topics not in bag: {sorted(unknown)}"
                )
        conns = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        if not conns:
            return
        try:
            for conn, stamp, data in self._reader.messages(conns, start=start_ns, stop=stop_ns):
                payload: Any = (
                    bytes(data) if raw else self._store.deserialize_cdr(data, conn.msgtype)
                )
                yield BagMessage(conn.topic, conn.msgtype, int(stamp), payload)
        except BagError:
            raise
        except Exception as exc:  # rosbags ReaderError/SerdeError, zstd/lz4 errors, struct.error
            raise _corrupt(self.path, exc) from None


@contextlib.contextmanager
def open_bag(path: str | Path, *, typestore: Any = None) -> Iterator[Bag]:
    """Open a bag for reading (see the module docstring); raises :class:`BagError`.

    ``typestore`` decodes bags without embedded definitions (default: the message layer's
    Jazzy + refuel_msgs store).
    """
    loc = _locate(Path(path))
    _check_files(loc)
    store = typestore if typestore is not None else _default_typestore()
    try:
        reader = Rosbag2Reader(loc.reader_path)
        reader.open()
    except Exception as exc:
        raise _corrupt(loc.root, exc) from None
    try:
        try:
            bag_store = _bag_typestore(list(reader.connections), store)
        except Exception as exc:
            raise BagError(
                loc.root, BagProblem.CORRUPT, f"embedded message definitions do not parse: {exc}"
            ) from None
        yield Bag(loc, reader, bag_store)
    finally:
        with contextlib.suppress(Exception):
            reader.close()


def bag_summary(path: str | Path, *, verify: bool = True) -> BagSummary:
    """Summarise a bag; with ``verify`` every chunk is read and its CRC checked, and the count
    read back must equal the index's count. Raises :class:`BagError`."""
    with open_bag(path) as bag:
        if not verify:
            return bag.summary
        read_back = 0
        for _ in bag.messages(raw=True):
            read_back += 1
        chunks = 0
        compression: set[str] = set()
        for mcap in bag._loc.mcap_files:
            scan = _chunk_info(bag.path, mcap)
            chunks += scan[0]
            compression |= scan[1]
        summary = bag._summary(
            verified=True, chunks=chunks, compression=tuple(sorted(compression))
        )
        if read_back != summary.message_count:
            raise BagError(
                bag.path,
                BagProblem.CORRUPT,
                f"index says {summary.message_count} messages, {read_back} read back",
            )
        return summary


def _chunk_info(root: Path, mcap: Path) -> tuple[int, set[str]]:
    """Chunk count and compressions from the MCAP summary (chunk index records)."""
    from mcap.reader import make_reader

    try:
        with mcap.open("rb") as bio:
            summary = make_reader(bio).get_summary()
    except Exception as exc:
        raise _corrupt(root, exc) from None
    if summary is None:
        return 0, set()
    kinds = {c.compression or "none" for c in summary.chunk_indexes}
    return len(summary.chunk_indexes), kinds


@dataclass(frozen=True)
class BagIntegrity:
    """How much of its run a bag holds (from :func:`bag_integrity`).

    ``state`` is the :class:`~refuel_recording.bag_writer.Integrity` verdict and ``reason`` says
    why in one line; ``custom_data`` is the bag's rosbag2 ``custom_data``; ``readable`` is false
    when :func:`open_bag` refuses the file as it is (no MCAP summary: only ``refuel bag repair``
    gets the sound chunks out).
    """

    path: Path
    state: Integrity
    reason: str
    custom_data: Mapping[str, str]
    readable: bool = True

    @property
    def partial(self) -> bool:
        """True unless the bag is complete: its metrics would describe part of a run."""
        return self.state is not Integrity.COMPLETE

    @property
    def repair_report(self) -> dict[str, str]:
        """The ``refuel.repair.*`` entries of ``custom_data``, without the prefix."""
        return {
            k.removeprefix(REPAIR_KEY_PREFIX): v
            for k, v in sorted(self.custom_data.items())
            if k.startswith(REPAIR_KEY_PREFIX)
        }


def _yaml_custom_data(text: str) -> dict[str, str] | None:
    """``custom_data`` of a rosbag2 metadata document (None: the text is not one)."""
    import yaml

    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    if isinstance(doc, dict) and "rosbag2_bagfile_information" in doc:
        doc = doc["rosbag2_bagfile_information"]
    if not isinstance(doc, dict):
        return None
    custom = doc.get("custom_data") or {}
    if not isinstance(custom, dict):
        return {}
    return {str(k): str(v) for k, v in custom.items()}


def _embedded_custom_data(mcap: Path) -> dict[str, str] | None:
    """``custom_data`` from the MCAP's rosbag2 metadata record (None: the file has none)."""
    from mcap.reader import make_reader

    try:
        with mcap.open("rb") as bio:
            for record in make_reader(bio).iter_metadata():
                if record.name == ROSBAG2_METADATA_NAME:
                    return _yaml_custom_data(record.metadata.get(ROSBAG2_METADATA_KEY, ""))
    except Exception:  # a metadata index that does not parse counts as no record
        return None
    return None


def _marked(loc: _Location, custom: Mapping[str, str], fallback: str) -> BagIntegrity:
    mark = custom.get(INTEGRITY_KEY, Integrity.COMPLETE.value)
    if mark == Integrity.REPAIRED.value:
        report = custom.get(f"{REPAIR_KEY_PREFIX}messages_lost")
        lost = f"; {report} messages lost" if report is not None else ""
        why = f"rebuilt by `refuel bag repair`{lost}"
        return BagIntegrity(loc.root, Integrity.REPAIRED, why, custom)
    if mark == Integrity.INCOMPLETE.value:
        return BagIntegrity(loc.root, Integrity.INCOMPLETE, "marked incomplete", custom)
    if mark != Integrity.COMPLETE.value:
        why = f"unknown {INTEGRITY_KEY} mark {mark!r}"
        return BagIntegrity(loc.root, Integrity.INCOMPLETE, why, custom)
    if fallback:
        return BagIntegrity(loc.root, Integrity.INCOMPLETE, fallback, custom)
    return BagIntegrity(loc.root, Integrity.COMPLETE, "closed cleanly by its writer", custom)


def bag_integrity(path: str | Path) -> BagIntegrity:
    """Whether a bag holds its whole run: ``complete``, ``incomplete`` or ``repaired``.

    *incomplete*: the writer never closed it (a ``.mcap`` without summary/footer, or a bag
    folder without ``metadata.yaml``); *repaired*: ``refuel bag repair`` wrote it (its
    ``custom_data`` says so); *complete*: otherwise (a bag without any mark, e.g. from
    ``ros2 bag record``, counts as complete). Only the end of each file is read. Raises
    :class:`BagError` for a bag that is missing, not a bag or damaged beyond these (corrupt
    footer or summary, unreadable ``metadata.yaml``).
    """
    loc = _locate(Path(path))
    for mcap in loc.mcap_files:
        try:
            check = check_footer(mcap)
        except OSError as exc:
            raise BagError(loc.root, BagProblem.MISSING, f"{mcap.name}: {exc.strerror}") from None
        if check.state is FooterState.NOT_MCAP:
            raise BagError(loc.root, BagProblem.NOT_A_BAG, f"{mcap.name} is {check.state.value}")
        if check.state is FooterState.TRUNCATED:
            why = (
                f"{mcap.name} is truncated (no MCAP summary or footer: its writer did not "
                "close it)"
            )
            return BagIntegrity(loc.root, Integrity.INCOMPLETE, why, {}, readable=False)
        if check.state is not FooterState.OK:
            raise BagError(
                loc.root,
                BagProblem.CORRUPT,
                f"{mcap.name}: {check.state.value}; `refuel bag repair {loc.root}` keeps the "
                "sound chunks",
            )
    if loc.has_metadata_yaml:
        try:
            text = (loc.root / "metadata.yaml").read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise BagError(loc.root, BagProblem.CORRUPT, f"metadata.yaml: {exc}") from None
        custom = _yaml_custom_data(text)
        if custom is None:
            raise BagError(loc.root, BagProblem.CORRUPT, "metadata.yaml is unreadable")
        return _marked(loc, custom, "")
    embedded = _embedded_custom_data(loc.mcap_files[0])
    if loc.root.is_dir():
        fallback = "no metadata.yaml (its writer did not finish closing it)"
    else:
        fallback = "" if embedded is not None else "no rosbag2 metadata in the .mcap"
    return _marked(loc, embedded or {}, fallback)
