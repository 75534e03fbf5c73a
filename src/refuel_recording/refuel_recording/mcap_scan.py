"""Integrity checks and sequential recovery scan of a ``.mcap`` file (MCAP spec records).

A recorder that dies without closing its bag leaves an MCAP file with its data section cut off
somewhere: no summary, no footer, often a half-written chunk at the end. :func:`scan_mcap` reads
such a file front to back and keeps every record up to the last *complete, CRC-valid* chunk;
:func:`check_footer` tells a complete file from a truncated one and validates the summary CRC.
Nothing here raises on bad data: problems come back as values.
"""

from __future__ import annotations

import enum
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

#: MCAP magic (MCAP spec, "Magic"): 0x89 'MCAP' '0' CR LF.
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: Opcode and fixed record length of the Footer (MCAP spec: opcode 0x02, 8+8+4 bytes).
FOOTER_OPCODE = 0x02
FOOTER_BODY_BYTES = 20
#: Footer record on disk: opcode (1) + length (8) + body (20); followed by the magic (8).
FOOTER_RECORD_BYTES = 1 + 8 + FOOTER_BODY_BYTES
TAIL_BYTES = FOOTER_RECORD_BYTES + len(MCAP_MAGIC)
#: Upper bound for one record while scanning a damaged file [bytes]; a corrupt length field
#: must not make the scanner allocate the file size or more.
SCAN_RECORD_LIMIT_BYTES = 1 << 30


class FooterState(enum.Enum):
    """What the end of a ``.mcap`` file says about it."""

    OK = "ok"
    NOT_MCAP = "not an MCAP file (bad magic at start)"
    TRUNCATED = "truncated (no MCAP footer)"
    BAD_FOOTER = "corrupt footer"
    BAD_SUMMARY_CRC = "summary section CRC mismatch"


@dataclass(frozen=True)
class FooterCheck:
    """Result of :func:`check_footer`; ``summary_start`` is 0 when there is no summary."""

    state: FooterState
    size_bytes: int
    summary_start: int = 0


def check_footer(path: Path) -> FooterCheck:
    """Check start magic, footer, end magic and (if non-zero) the summary CRC of ``path``."""
    size = path.stat().st_size
    with path.open("rb") as bio:
        if bio.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            return FooterCheck(FooterState.NOT_MCAP, size)
        if size < len(MCAP_MAGIC) + TAIL_BYTES:
            return FooterCheck(FooterState.TRUNCATED, size)
        bio.seek(size - TAIL_BYTES)
        tail = bio.read(TAIL_BYTES)
        if tail[-len(MCAP_MAGIC) :] != MCAP_MAGIC:
            return FooterCheck(FooterState.TRUNCATED, size)
        opcode = tail[0]
        (length,) = struct.unpack_from("<Q", tail, 1)
        if opcode != FOOTER_OPCODE or length != FOOTER_BODY_BYTES:
            return FooterCheck(FooterState.BAD_FOOTER, size)
        summary_start, summary_offset_start, summary_crc = struct.unpack_from("<QQI", tail, 9)
        footer_start = size - TAIL_BYTES
        if summary_start > footer_start or summary_offset_start > footer_start:
            return FooterCheck(FooterState.BAD_FOOTER, size)
        if summary_crc and summary_start:
            # MCAP spec, Footer: CRC-32 of the summary section through summary_offset_start.
            bio.seek(summary_start)
            covered = bio.read(footer_start - summary_start) + tail[: 1 + 8 + 16]
            if zlib.crc32(covered) != summary_crc:
                return FooterCheck(FooterState.BAD_SUMMARY_CRC, size, summary_start)
        return FooterCheck(FooterState.OK, size, summary_start)


@dataclass
class ScanResult:
    """What a sequential scan recovered.

    ``messages`` are in file order (empty unless kept); ``message_count`` counts them either
    way; ``good_bytes`` is the file offset up to which the records were sound; ``problem`` is
    ``None`` when the data section ended cleanly (a DataEnd or Footer record), otherwise a
    one-line description of where and why the scan stopped (everything before that point is
    kept). Chunks whose framing is intact but whose
    content fails its CRC or decompression are skipped and counted in ``damaged_chunks``.
    """

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    message_count: int = 0
    complete_chunks: int = 0
    damaged_chunks: int = 0
    first_damage: str | None = None
    good_bytes: int = 0
    problem: str | None = None


class _CountingReader:
    """File wrapper that remembers how many bytes were consumed (for ``good_bytes``)."""

    def __init__(self, bio: BinaryIO) -> None:
        self._bio = bio
        self.position = 0

    def read(self, size: int = -1) -> bytes:
        data = self._bio.read(size)
        self.position += len(data)
        return data


def _records(reader: _CountingReader) -> Iterator[object]:
    stream = StreamReader(
        reader,  # type: ignore[arg-type]
        emit_chunks=True,
        validate_crcs=False,
        record_size_limit=SCAN_RECORD_LIMIT_BYTES,
    )
    yield from stream.records


def scan_mcap(path: Path, *, keep_messages: bool = True) -> ScanResult:
    """Scan ``path`` record by record, keeping complete CRC-valid chunks (see :class:`ScanResult`).

    Top-level (unchunked) schema, channel and message records are kept too. With
    ``keep_messages=False`` only counts are gathered (messages are not held in memory).
    """
    result = ScanResult()
    with path.open("rb") as bio:
        reader = _CountingReader(bio)
        iterator = _records(reader)
        while True:
            try:
                record = next(iterator)
            except StopIteration:
                break
            except Exception as exc:  # mcap raises EndOfFile, struct.error, ValueError, ...
                result.problem = f"data section ends at byte {result.good_bytes}: {_why(exc)}"
                break
            if isinstance(record, Chunk):
                try:
                    inner = breakup_chunk(record, validate_crc=True)
                except Exception as exc:
                    # The record framing is intact, only this chunk's content is bad: skip it
                    # and keep scanning.
                    result.damaged_chunks += 1
                    if result.first_damage is None:
                        result.first_damage = (
                            f"chunk at byte {result.good_bytes} is damaged: {_why(exc)}"
                        )
                    result.good_bytes = reader.position
                    continue
                for item in inner:
                    result.message_count += _keep(result, item, keep_messages)
                result.complete_chunks += 1
            elif type(record).__name__ in ("DataEnd", "Footer"):
                result.good_bytes = reader.position
                break
            else:
                result.message_count += _keep(result, record, keep_messages)
            result.good_bytes = reader.position
    return result


def _keep(result: ScanResult, record: object, keep_messages: bool) -> int:
    if isinstance(record, Schema):
        result.schemas[record.id] = record
    elif isinstance(record, Channel):
        result.channels[record.id] = record
    elif isinstance(record, Message):
        if record.channel_id not in result.channels:
            return 0
        if keep_messages:
            result.messages.append(record)
        return 1
    return 0


def _why(exc: BaseException) -> str:
    text = str(exc).strip()
    name = type(exc).__name__
    if name == "EndOfFile" or not text:
        return "file ends inside a record" if name == "EndOfFile" else name
    return text.splitlines()[0]
