"""Rebuild a bag from what a dead recorder left: ``refuel bag repair BAG``.

A recorder killed with SIGKILL (or a crash of the machine) leaves ``<bag>/<bag>.mcap`` without
its summary and footer and without ``metadata.yaml``. :func:`repair_bag` scans the file
(:func:`refuel_recording.mcap_scan.scan_mcap`), keeps every complete, CRC-valid chunk and
writes a complete bag (MCAP with summary, plus ``metadata.yaml``) from those messages, with the
schemas, type hashes and QoS profiles of the original channels.

In place (the default) the damaged file is kept next to the new one as ``<name>.mcap.damaged``.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import Qos
from rosbags.rosbag2.metadata import parse_qos

from refuel_recording.bag_reader import BagError, BagProblem
from refuel_recording.bag_writer import BagWriter, BagWriterError, Compression
from refuel_recording.mcap_scan import ScanResult, scan_mcap

#: Suffix given to the original file when a bag is repaired in place.
DAMAGED_SUFFIX = ".damaged"


@dataclass(frozen=True)
class RepairResult:
    """Outcome of :func:`repair_bag`: the new bag, what was kept, and why the scan stopped."""

    output: Path
    source_file: Path
    messages_recovered: int
    chunks_recovered: int
    chunks_damaged: int
    topics: tuple[str, ...]
    stop_reason: str | None
    backup: Path | None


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


def _write(scan: ScanResult, output: Path, compression: Compression) -> tuple[str, ...]:
    with BagWriter(output, compression=compression) as bag:
        topic_of: dict[int, str] = {}
        for cid, channel in sorted(scan.channels.items()):
            schema = scan.schemas.get(channel.schema_id)
            if schema is None or not schema.data:
                continue
            digest = channel.metadata.get("topic_type_hash", "") or "RIHS01_" + "0" * 64
            bag.add_topic(
                channel.topic,
                schema.name,
                offered_qos_profiles=_qos_of(dict(channel.metadata)),
                definition=(schema.data.decode("utf-8", errors="replace"), digest),
            )
            topic_of[cid] = channel.topic
        for msg in scan.messages:
            topic = topic_of.get(msg.channel_id)
            if topic is not None and len(msg.data) >= 4:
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
        raise BagError(root, BagProblem.CORRUPT, f"nothing recoverable ({scan.problem})")
    bag_dir = source.parent
    try:
        if output is not None:
            out = Path(output)
            topics = _write(scan, out, compression)
            return _result(out, source, scan, topics, None)
        # In place: write next to the bag, then swap the files in.
        work = bag_dir.parent / f".{bag_dir.name}.repair"
        if work.exists():
            shutil.rmtree(work)
        work.mkdir()
        try:
            fresh = work / bag_dir.name
            topics = _write(scan, fresh, compression)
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
    return _result(bag_dir, source, scan, topics, backup)


def _result(
    out: Path, source: Path, scan: ScanResult, topics: tuple[str, ...], backup: Path | None
) -> RepairResult:
    reasons = [r for r in (scan.first_damage, scan.problem) if r]
    return RepairResult(
        output=out,
        source_file=source,
        messages_recovered=len(scan.messages),
        chunks_recovered=scan.complete_chunks,
        chunks_damaged=scan.damaged_chunks,
        topics=topics,
        stop_reason="; ".join(reasons) or None,
        backup=backup,
    )
