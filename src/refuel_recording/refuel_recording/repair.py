"""Rebuild a bag from what is left of it: ``refuel bag repair BAG``.

A recorder killed with SIGKILL (or a crash of the machine) leaves ``<bag>/<bag>.mcap`` without
its summary and footer and without ``metadata.yaml``; a disk or a copy can damage a chunk
anywhere. :func:`repair_bag` scans the file (:func:`refuel_recording.mcap_scan.scan_mcap`),
keeps every sound chunk before *and after* any damage, and writes a complete bag (MCAP with
summary, plus ``metadata.yaml``) from those messages, with the schemas, type hashes and QoS
profiles of the original channels.

The repaired bag is marked in its ``custom_data`` (``metadata.yaml`` and the MCAP's rosbag2
metadata record), all values strings as rosbag2 requires:

* ``refuel.integrity: repaired``: it holds part of a run at most;
* ``refuel.repair.source``: the file it was rebuilt from;
* ``refuel.repair.messages_recovered``, ``refuel.repair.chunks_recovered``;
* ``refuel.repair.chunks_lost``: chunks dropped (damaged or partly written);
* ``refuel.repair.messages_lost``: messages known lost, with a trailing ``+`` when more were
  lost than the file can tell (a truncated tail, a range without message index);
* ``refuel.repair.data_complete``: ``true`` when the damaged file still reached the end of its
  data section (nothing after the last sound chunk is missing);
* ``refuel.repair.lost_ranges``: ``start-end`` byte ranges of the original file, comma-separated;
* ``refuel.repair.previous``: the report of an earlier repair of the same bag (JSON), if any.

In place (the default) the damaged file is kept next to the new one as ``<name>.mcap.damaged``
(and an old ``metadata.yaml`` as ``metadata.yaml.damaged``).
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import parse_qos

from refuel_recording.bag_reader import BagError, BagProblem
from refuel_recording.bag_writer import (
    CDR_HEADER_BYTES,
    INTEGRITY_KEY,
    REPAIR_KEY_PREFIX,
    BagWriter,
    BagWriterError,
    Compression,
    Integrity,
)
from refuel_recording.mcap_scan import LostRange, ScanResult, scan_mcap

#: Suffix given to the original file when a bag is repaired in place.
DAMAGED_SUFFIX = ".damaged"
#: Type hash written for a channel whose original carries none (rosbag2's "unknown" RIHS01).
UNKNOWN_TYPE_HASH = "RIHS01_" + "0" * 64
#: Marker appended to ``refuel.repair.messages_lost`` when the true loss may be larger.
AT_LEAST_SUFFIX = "+"


@dataclass(frozen=True)
class RepairResult:
    """Outcome of :func:`repair_bag`: the new bag, what was kept and what was lost.

    ``lost`` are the dropped byte ranges of ``source_file``; ``messages_lost`` counts the
    messages known to be lost (``messages_lost_unknown``: more may be); ``data_complete`` tells
    whether the original still reached the end of its data section.
    """

    output: Path
    source_file: Path
    messages_recovered: int
    chunks_recovered: int
    chunks_damaged: int
    topics: tuple[str, ...]
    stop_reason: str | None
    backup: Path | None
    lost: tuple[LostRange, ...] = ()
    messages_lost: int = 0
    messages_lost_unknown: bool = False
    data_complete: bool = True

    @property
    def messages_lost_text(self) -> str:
        """``messages_lost`` with a trailing ``+`` when the true loss may be larger."""
        return f"{self.messages_lost}{AT_LEAST_SUFFIX if self.messages_lost_unknown else ''}"

    def as_dict(self) -> dict[str, Any]:
        """The machine-readable report (``refuel bag repair --json``)."""
        return {
            "output": str(self.output),
            "source_file": str(self.source_file),
            "backup": None if self.backup is None else str(self.backup),
            "integrity": Integrity.REPAIRED.value,
            "messages_recovered": self.messages_recovered,
            "chunks_recovered": self.chunks_recovered,
            "chunks_lost": self.chunks_damaged,
            "messages_lost": self.messages_lost,
            "messages_lost_unknown": self.messages_lost_unknown,
            "data_complete": self.data_complete,
            "topics": list(self.topics),
            "lost": [
                {
                    "kind": r.kind.value,
                    "start_byte": r.start_byte,
                    "end_byte": r.end_byte,
                    "size_bytes": r.size_bytes,
                    "chunk": r.chunk,
                    "message_count": r.message_count,
                    "reason": r.reason,
                }
                for r in self.lost
            ],
        }


def _find_mcap(path: Path) -> Path:
    if path.is_file() and path.suffix == ".mcap":
        return path
    if path.is_dir():
        mcaps = sorted(p for p in path.iterdir() if p.is_file() and p.suffix == ".mcap")
        if len(mcaps) == 1:
            return mcaps[0]
        if not mcaps:
            raise BagError(path, BagProblem.NOT_A_BAG, "no .mcap file to repair")
        raise BagError(path, BagProblem.UNSUPPORTED, "more than one .mcap file; repair each")
    raise BagError(path, BagProblem.MISSING, "no such bag folder or .mcap file")


def _qos_of(metadata: dict[str, str]) -> list[Qos]:
    text = metadata.get("offered_qos_profiles", "")
    try:
        return parse_qos(text) if text else []
    except Exception:  # a damaged QoS string only loses the QoS, not the messages
        return []


def _old_custom_data(bag_dir: Path) -> dict[str, str]:
    """``custom_data`` of the bag's old ``metadata.yaml`` ({} when absent or unreadable)."""
    import yaml

    try:
        doc = yaml.safe_load((bag_dir / "metadata.yaml").read_text(encoding="utf-8"))
        custom = doc["rosbag2_bagfile_information"].get("custom_data") or {}
        return {str(k): str(v) for k, v in dict(custom).items()}
    except Exception:  # missing or damaged: the repair rebuilds it anyway
        return {}


def _custom_data(
    old: Mapping[str, str], scan: ScanResult, source: Path, written: int, lost: int
) -> dict[str, str]:
    """The repaired bag's ``custom_data``: the old keys, the mark and the loss report."""
    kept = {
        k: v
        for k, v in old.items()
        if k != INTEGRITY_KEY and not k.startswith(REPAIR_KEY_PREFIX)
    }
    previous = {k: v for k, v in old.items() if k.startswith(REPAIR_KEY_PREFIX)}
    unknown = scan.messages_lost_unknown
    report = {
        INTEGRITY_KEY: Integrity.REPAIRED.value,
        f"{REPAIR_KEY_PREFIX}source": source.name,
        f"{REPAIR_KEY_PREFIX}messages_recovered": str(written),
        f"{REPAIR_KEY_PREFIX}chunks_recovered": str(scan.complete_chunks),
        f"{REPAIR_KEY_PREFIX}chunks_lost": str(scan.damaged_chunks),
        f"{REPAIR_KEY_PREFIX}messages_lost": f"{lost}{AT_LEAST_SUFFIX if unknown else ''}",
        f"{REPAIR_KEY_PREFIX}data_complete": "true" if scan.data_end else "false",
        f"{REPAIR_KEY_PREFIX}lost_ranges": ",".join(
            f"{r.start_byte}-{r.end_byte}" for r in scan.lost
        ),
    }
    if previous:
        report[f"{REPAIR_KEY_PREFIX}previous"] = json.dumps(previous, sort_keys=True)
    return {**kept, **report}


def _writable(scan: ScanResult) -> tuple[dict[int, Any], int]:
    """Channels that can be written back (id -> channel) and the messages that can."""
    channels = {
        cid: ch
        for cid, ch in scan.channels.items()
        if (schema := scan.schemas.get(ch.schema_id)) is not None and schema.data
    }
    count = sum(
        1 for m in scan.messages if m.channel_id in channels and len(m.data) >= CDR_HEADER_BYTES
    )
    return channels, count


def _write(
    scan: ScanResult,
    output: Path,
    compression: Compression,
    custom_data: Mapping[str, str],
    channels: Mapping[int, Any],
) -> tuple[str, ...]:
    with BagWriter(output, compression=compression, custom_data=custom_data) as bag:
        topic_of: dict[int, str] = {}
        for cid, channel in sorted(channels.items()):
            schema = scan.schemas[channel.schema_id]
            digest = channel.metadata.get("topic_type_hash", "") or UNKNOWN_TYPE_HASH
            bag.add_topic(
                channel.topic,
                schema.name,
                offered_qos_profiles=_qos_of(dict(channel.metadata)),
                definition=(schema.data.decode("utf-8", errors="replace"), digest),
            )
            topic_of[cid] = channel.topic
        for msg in scan.messages:
            topic = topic_of.get(msg.channel_id)
            if topic is not None and len(msg.data) >= CDR_HEADER_BYTES:
                bag.write(topic, msg.data, msg.log_time)
        return tuple(sorted(bag.topics))


def repair_bag(
    path: str | Path,
    *,
    output: str | Path | None = None,
    compression: Compression = Compression.NONE,
) -> RepairResult:
    """Recover the sound part of a bag; see the module docstring. Raises :class:`BagError`.

    ``output`` (a new bag folder) leaves the original untouched; without it the bag is
    repaired in place.
    """
    root = Path(path)
    source = _find_mcap(root)
    try:
        scan = scan_mcap(source)
    except OSError as exc:
        detail = f"cannot read {source.name}: {exc.strerror}"
        raise BagError(root, BagProblem.MISSING, detail) from None
    if not scan.channels:
        why = scan.problem or "no channel records"
        raise BagError(root, BagProblem.CORRUPT, f"nothing recoverable ({why})")
    bag_dir = source.parent
    channels, written = _writable(scan)
    lost = scan.messages_lost_known + (len(scan.messages) - written)
    custom = _custom_data(_old_custom_data(bag_dir), scan, source, written, lost)
    backup: Path | None = None
    try:
        if output is not None:
            out = Path(output)
            topics = _write(scan, out, compression, custom, channels)
            return _result(out, source, scan, topics, None, written, lost)
        # In place: write next to the bag, then swap the files in.
        work = bag_dir.parent / f".{bag_dir.name}.repair"
        if work.exists():
            shutil.rmtree(work)
        work.mkdir()
        try:
            fresh = work / bag_dir.name
            topics = _write(scan, fresh, compression, custom, channels)
            backup = source.with_name(source.name + DAMAGED_SUFFIX)
            source.replace(backup)
            stale_meta = bag_dir / "metadata.yaml"
            if stale_meta.exists():
                stale_meta.replace(bag_dir / ("metadata.yaml" + DAMAGED_SUFFIX))
            for item in fresh.iterdir():
                item.replace(bag_dir / item.name)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    except BagWriterError as exc:
        raise BagError(root, BagProblem.CORRUPT, f"cannot write the repaired bag: {exc}") from None
    return _result(bag_dir, source, scan, topics, backup, written, lost)


def _result(
    out: Path,
    source: Path,
    scan: ScanResult,
    topics: tuple[str, ...],
    backup: Path | None,
    written: int,
    lost: int,
) -> RepairResult:
    reasons = [r.describe() for r in scan.lost]
    if scan.orphan_messages:
        reasons.append(f"{scan.orphan_messages} messages on channels defined only in lost chunks")
    return RepairResult(
        output=out,
        source_file=source,
        messages_recovered=written,
        chunks_recovered=scan.complete_chunks,
        chunks_damaged=scan.damaged_chunks,
        topics=topics,
        stop_reason="; ".join(reasons) or None,
        backup=backup,
        lost=tuple(scan.lost),
        messages_lost=lost,
        messages_lost_unknown=scan.messages_lost_unknown,
        data_complete=scan.data_end,
    )
