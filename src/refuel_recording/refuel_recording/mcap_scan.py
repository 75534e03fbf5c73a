"""Integrity checks and recovery scan of a ``.mcap`` file (MCAP spec records).

A recorder that dies without closing its bag leaves an MCAP file with its data section cut off
somewhere: no summary, no footer, often a half-written chunk at the end; a disk or a copy can
also damage a chunk in the middle. :func:`scan_mcap` keeps every *sound* chunk (framing intact,
content decompresses, CRC matches, records parse) wherever it lies, and lists every dropped
stretch as a :class:`LostRange` (byte range, reason, message count when the file still says it).
A complete file is read through its summary's chunk index; a file without a usable summary is
walked record by record (opcode u8 + length u64 + body) and, after a damaged or unframed record,
resynchronised on the next sound chunk. :func:`check_footer` tells a complete file from a
truncated one and validates the summary CRC. Nothing here raises on bad data: problems come
back as values.
"""

from __future__ import annotations

import enum
import io
import mmap
import struct
import zlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema

#: What the scanner reads from: the file mapped read-only into memory.
_Buffer = mmap.mmap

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


class LossKind(enum.Enum):
    """What kind of stretch of the data section a scan could not keep."""

    DAMAGED_CHUNK = "damaged chunk"
    UNREADABLE = "unreadable bytes"
    TRUNCATED = "truncated tail"


@dataclass(frozen=True)
class LostRange:
    """Bytes ``[start_byte, end_byte)`` of a ``.mcap`` that a scan dropped.

    ``message_count`` is how many messages the range held when the file still says so (the
    message index records written after the chunk, or the summary's chunk index), else ``None``;
    ``chunk`` tells whether the range starts with a chunk record (a damaged or partly written
    chunk).
    """

    kind: LossKind
    start_byte: int
    end_byte: int
    reason: str
    message_count: int | None = None
    chunk: bool = False

    @property
    def size_bytes(self) -> int:
        return self.end_byte - self.start_byte

    def describe(self) -> str:
        """One line: kind, byte range, messages (if known) and why."""
        count = "unknown" if self.message_count is None else str(self.message_count)
        return (
            f"{self.kind.value} at bytes {self.start_byte}-{self.end_byte} "
            f"({count} messages): {self.reason}"
        )


@dataclass
class ScanResult:
    """What a scan recovered and what it dropped.

    ``messages`` are in file order (empty unless kept); ``message_count`` counts them either
    way. ``lost`` lists every dropped stretch in file order; ``orphan_messages`` counts messages
    of sound chunks whose channel is defined only in a dropped one (they cannot be written back).
    ``data_end`` is true when the scan reached the end of the data section (DataEnd record or a
    valid summary), i.e. nothing after the last sound chunk is missing. ``good_bytes`` is the
    offset just past the last sound record [bytes]; ``used_summary`` tells whether the summary's
    chunk index located the chunks (else the file was walked record by record).
    """

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    message_count: int = 0
    complete_chunks: int = 0
    lost: list[LostRange] = field(default_factory=list)
    orphan_messages: int = 0
    data_end: bool = False
    good_bytes: int = 0
    used_summary: bool = False

    @property
    def damaged_chunks(self) -> int:
        """Chunks dropped (damaged ones and a partly written last one)."""
        return sum(1 for r in self.lost if r.chunk)

    @property
    def messages_lost_known(self) -> int:
        """Messages known to be lost [count]: the counted ranges plus the orphans."""
        return self.orphan_messages + sum(r.message_count or 0 for r in self.lost)

    @property
    def messages_lost_unknown(self) -> bool:
        """True when some dropped range holds an unknown number of messages."""
        return any(r.message_count is None for r in self.lost) or not self.data_end

    @property
    def problem(self) -> str | None:
        """The first dropped range, described, or ``None`` when nothing was dropped."""
        return self.lost[0].describe() if self.lost else None


class _DamageError(Exception):
    """A record that does not parse (internal: turned into a :class:`LostRange`)."""


#: Record header on disk: opcode (u8) + body length (u64), little-endian (MCAP spec).
_RECORD_HEADER = struct.Struct("<BQ")
RECORD_HEADER_BYTES = _RECORD_HEADER.size
#: Chunk body fields before the compression string: message start/end time (u64 each),
#: uncompressed size (u64), uncompressed CRC (u32), compression string length (u32).
_CHUNK_FIXED = struct.Struct("<QQQII")
#: Message body fields before the payload: channel id (u16), sequence (u32), log and publish
#: time (u64 each).
_MESSAGE_FIXED = struct.Struct("<HIQQ")
#: Message index body fields: channel id (u16), byte length of the entries (u32).
_MESSAGE_INDEX_FIXED = struct.Struct("<HI")
#: One message index entry: log time (u64) + offset (u64) [bytes].
MESSAGE_INDEX_ENTRY_BYTES = 16
#: Opcodes at or above this are user-defined and may be skipped (MCAP spec, "Records").
CUSTOM_OPCODE_MIN = 0x80
_KNOWN_OPCODES = frozenset(int(op) for op in Opcode)
_CHUNK_RECORD_OPCODES = frozenset({Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE})


@dataclass(frozen=True)
class _Frame:
    opcode: int
    start: int
    body_start: int
    end: int


def _frame(buf: _Buffer, pos: int, end: int) -> _Frame | None:
    """The record framed at ``pos`` if its opcode is valid and it ends by ``end``."""
    if pos + RECORD_HEADER_BYTES > end:
        return None
    opcode, length = _RECORD_HEADER.unpack_from(buf, pos)
    if opcode not in _KNOWN_OPCODES and opcode < CUSTOM_OPCODE_MIN:
        return None
    if length > SCAN_RECORD_LIMIT_BYTES or pos + RECORD_HEADER_BYTES + length > end:
        return None
    return _Frame(opcode, pos, pos + RECORD_HEADER_BYTES, pos + RECORD_HEADER_BYTES + length)


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return bytes(zstandard.ZstdDecompressor().decompress(data, max_output_size=size))
    if compression == "lz4":
        import lz4.frame

        return bytes(lz4.frame.decompress(data))
    raise _DamageError(f"unknown chunk compression {compression!r}")


def _chunk_records(body: bytes) -> list[Schema | Channel | Message]:
    """Schema, channel and message records of one chunk body; raises :class:`_DamageError`."""
    if len(body) < _CHUNK_FIXED.size:
        raise _DamageError("chunk record too short")
    _, _, size, crc, name_len = _CHUNK_FIXED.unpack_from(body, 0)
    pos = _CHUNK_FIXED.size
    if pos + name_len + 8 > len(body):
        raise _DamageError("chunk compression field runs past the record")
    try:
        compression = body[pos : pos + name_len].decode("ascii")
    except UnicodeDecodeError:
        raise _DamageError("chunk compression name is not ASCII") from None
    pos += name_len
    (records_len,) = struct.unpack_from("<Q", body, pos)
    pos += 8
    if pos + records_len != len(body):
        raise _DamageError("chunk records length does not match the record length")
    if size > SCAN_RECORD_LIMIT_BYTES:
        raise _DamageError(f"implausible uncompressed chunk size {size} bytes")
    try:
        raw = _decompress(compression, body[pos:], size)
    except _DamageError:
        raise
    except Exception as exc:  # zstandard.ZstdError, lz4's RuntimeError, ...
        raise _DamageError(f"chunk does not decompress ({_why(exc)})") from None
    if len(raw) != size:
        raise _DamageError(f"chunk decompresses to {len(raw)} bytes, not {size}")
    if crc and zlib.crc32(raw) != crc:
        raise _DamageError("chunk CRC mismatch")
    return _inner_records(raw)


def _inner_records(raw: bytes) -> list[Schema | Channel | Message]:
    out: list[Schema | Channel | Message] = []
    pos = 0
    while pos < len(raw):
        if pos + RECORD_HEADER_BYTES > len(raw):
            raise _DamageError("chunk ends inside a record header")
        opcode, length = _RECORD_HEADER.unpack_from(raw, pos)
        start, end = pos + RECORD_HEADER_BYTES, pos + RECORD_HEADER_BYTES + length
        if end > len(raw):
            raise _DamageError("a record inside the chunk runs past its end")
        if opcode in _CHUNK_RECORD_OPCODES:
            out.append(_parse_record(opcode, raw[start:end]))
        elif opcode < CUSTOM_OPCODE_MIN:
            raise _DamageError(f"record opcode 0x{opcode:02x} is not allowed inside a chunk")
        pos = end
    return out


def _parse_record(opcode: int, body: bytes) -> Schema | Channel | Message:
    """A schema, channel or message record from its body; raises :class:`_DamageError`."""
    if opcode == Opcode.MESSAGE:
        if len(body) < _MESSAGE_FIXED.size:
            raise _DamageError("message record too short")
        channel_id, sequence, log_time, publish_time = _MESSAGE_FIXED.unpack_from(body, 0)
        return Message(
            channel_id=channel_id,
            sequence=sequence,
            log_time=log_time,
            publish_time=publish_time,
            data=body[_MESSAGE_FIXED.size :],
        )
    stream = ReadDataStream(io.BytesIO(body))
    try:
        record: Schema | Channel = (
            Schema.read(stream) if opcode == Opcode.SCHEMA else Channel.read(stream)
        )
    except Exception as exc:  # EndOfFile, UnicodeDecodeError, struct.error
        name = Opcode(opcode).name.lower()
        raise _DamageError(f"{name} record does not parse ({_why(exc)})") from None
    if stream.count != len(body):
        raise _DamageError(f"{Opcode(opcode).name.lower()} record has trailing bytes")
    return record


def _message_index_count(buf: _Buffer, frame: _Frame) -> int | None:
    """Messages listed by the message index record ``frame``, or ``None`` if it is not one."""
    if frame.opcode != Opcode.MESSAGE_INDEX:
        return None
    body_len = frame.end - frame.body_start
    if body_len < _MESSAGE_INDEX_FIXED.size:
        return None
    _, entries_len = _MESSAGE_INDEX_FIXED.unpack_from(buf, frame.body_start)
    if entries_len != body_len - _MESSAGE_INDEX_FIXED.size:
        return None
    if entries_len % MESSAGE_INDEX_ENTRY_BYTES:
        return None
    return int(entries_len // MESSAGE_INDEX_ENTRY_BYTES)


def _indexes_after(buf: _Buffer, pos: int, end: int) -> int | None:
    """Messages listed by the message index records that start at ``pos`` (None: none there)."""
    total: int | None = None
    while True:
        frame = _frame(buf, pos, end)
        count = None if frame is None else _message_index_count(buf, frame)
        if frame is None or count is None:
            return total
        total = (total or 0) + count
        pos = frame.end


def _sound_chunk_at(buf: _Buffer, pos: int, end: int) -> bool:
    frame = _frame(buf, pos, end)
    if frame is None or frame.opcode != Opcode.CHUNK:
        return False
    try:
        _chunk_records(bytes(buf[frame.body_start : frame.end]))
    except _DamageError:
        return False
    return True


def _next_sound_chunk(buf: _Buffer, start: int, end: int) -> int | None:
    """Offset of the first sound chunk record at or after ``start`` (record-boundary resync)."""
    marker = bytes([Opcode.CHUNK])
    pos = start
    while True:
        pos = buf.find(marker, pos, end)
        if pos < 0:
            return None
        if _sound_chunk_at(buf, pos, end):
            return pos
        pos += 1


def _walks_cleanly(buf: _Buffer, pos: int, stop: int | None, end: int) -> bool:
    """Whether well-framed records lead from ``pos`` to ``stop`` (or, without one, to the end
    of the data section or a record the file ends inside)."""
    while pos < (end if stop is None else stop):
        frame = _frame(buf, pos, end)
        if frame is None:
            header_ok = pos + 1 <= end and (buf[pos] in _KNOWN_OPCODES)
            return stop is None and header_ok
        if stop is None and frame.opcode in (Opcode.DATA_END, Opcode.FOOTER):
            return True
        pos = frame.end
    return stop is None or pos == stop


def scan_mcap(path: Path, *, keep_messages: bool = True) -> ScanResult:
    """Recover every sound chunk of ``path`` and list what was dropped (see :class:`ScanResult`).

    A complete file with a valid summary is read through its chunk index (every lost chunk's
    message count is then known); otherwise the file is walked record by record and, after a
    damaged or unframed record, resynchronised on the next sound chunk. With
    ``keep_messages=False`` only counts are gathered. Raises only ``OSError``.
    """
    result = ScanResult()
    check = check_footer(path)
    if check.state is FooterState.NOT_MCAP or check.size_bytes == 0:
        result.lost.append(
            LostRange(LossKind.UNREADABLE, 0, check.size_bytes, FooterState.NOT_MCAP.value)
        )
        return result
    with path.open("rb") as bio, mmap.mmap(bio.fileno(), 0, access=mmap.ACCESS_READ) as buf:
        per_channel: dict[int, int] = {}
        indexed = check.state is FooterState.OK and _scan_indexed(
            bio, buf, result, per_channel, keep_messages
        )
        if not indexed:
            _scan_sequential(buf, check.size_bytes, result, per_channel, keep_messages)
    orphans = {cid for cid in per_channel if cid not in result.channels}
    result.orphan_messages = sum(per_channel[cid] for cid in orphans)
    result.message_count = sum(per_channel.values()) - result.orphan_messages
    if orphans and keep_messages:
        result.messages = [m for m in result.messages if m.channel_id not in orphans]
    return result


def _absorb(
    result: ScanResult,
    records: list[Schema | Channel | Message],
    per_channel: dict[int, int],
    keep_messages: bool,
) -> None:
    for record in records:
        if isinstance(record, Schema):
            result.schemas[record.id] = record
        elif isinstance(record, Channel):
            result.channels[record.id] = record
        else:
            per_channel[record.channel_id] = per_channel.get(record.channel_id, 0) + 1
            if keep_messages:
                result.messages.append(record)


def _scan_indexed(
    bio: BinaryIO,
    buf: _Buffer,
    result: ScanResult,
    per_channel: dict[int, int],
    keep_messages: bool,
) -> bool:
    """Read the chunks the summary lists; False (nothing done) when there is no usable index."""
    try:
        summary = make_reader(bio).get_summary()
    except Exception:  # a summary that does not parse: walk the file instead
        return False
    if summary is None or not summary.chunk_indexes:
        return False
    size = len(buf)
    result.used_summary = True
    result.schemas.update(summary.schemas)
    result.channels.update(summary.channels)
    for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
        start = index.chunk_start_offset
        end = start + index.chunk_length
        frame = _frame(buf, start, size)
        try:
            if frame is None or frame.opcode != Opcode.CHUNK or frame.end != end:
                raise _DamageError("chunk record framing does not match the chunk index")
            records = _chunk_records(bytes(buf[frame.body_start : frame.end]))
        except _DamageError as exc:
            count = _indexed_count(buf, index.message_index_offsets.values(), size)
            result.lost.append(
                LostRange(LossKind.DAMAGED_CHUNK, start, end, str(exc), count, chunk=True)
            )
            continue
        _absorb(result, records, per_channel, keep_messages)
        result.complete_chunks += 1
        result.good_bytes = max(result.good_bytes, end)
    result.data_end = True
    return True


def _indexed_count(buf: _Buffer, offsets: Iterable[int], size: int) -> int | None:
    total = 0
    found = False
    for offset in offsets:
        frame = _frame(buf, offset, size)
        count = None if frame is None else _message_index_count(buf, frame)
        if count is None:
            return None
        total += count
        found = True
    return total if found else None


def _scan_sequential(
    buf: _Buffer,
    size: int,
    result: ScanResult,
    per_channel: dict[int, int],
    keep_messages: bool,
) -> None:
    pos = len(MCAP_MAGIC)
    while pos < size:
        frame = _frame(buf, pos, size)
        damage: str | None = None
        if frame is None:
            damage = _unframed(buf, pos, size)
        elif frame.opcode == Opcode.CHUNK:
            try:
                records = _chunk_records(bytes(buf[frame.body_start : frame.end]))
            except _DamageError as exc:
                damage = str(exc)
            else:
                _absorb(result, records, per_channel, keep_messages)
                result.complete_chunks += 1
        elif frame.opcode in _CHUNK_RECORD_OPCODES:
            try:
                record = _parse_record(frame.opcode, bytes(buf[frame.body_start : frame.end]))
            except _DamageError as exc:
                damage = str(exc)
            else:
                _absorb(result, [record], per_channel, keep_messages)
        elif frame.opcode in (Opcode.DATA_END, Opcode.FOOTER):
            result.good_bytes = frame.end
            result.data_end = True
            return
        if damage is None and frame is not None:
            pos = result.good_bytes = frame.end
            continue
        pos = _skip_damage(buf, size, pos, frame, damage or "", result)


def _skip_damage(
    buf: _Buffer, size: int, pos: int, frame: _Frame | None, reason: str, result: ScanResult
) -> int:
    """Record the damage at ``pos`` in ``result.lost``; return where the scan goes on."""
    opcode = buf[pos]
    is_chunk = opcode == Opcode.CHUNK
    resume = _next_sound_chunk(buf, pos + 1, size)
    if frame is not None and _walks_cleanly(buf, frame.end, resume, size):
        # The record's own length was right: only this record is lost.
        count = _indexes_after(buf, frame.end, size) if is_chunk else _messages_in(frame)
        kind = LossKind.DAMAGED_CHUNK if is_chunk else LossKind.UNREADABLE
        result.lost.append(LostRange(kind, pos, frame.end, reason, count, chunk=is_chunk))
        return frame.end
    stop = size if resume is None else resume
    if resume is not None:
        kind = LossKind.DAMAGED_CHUNK if is_chunk else LossKind.UNREADABLE
        count = _trailing_index_count(buf, pos + RECORD_HEADER_BYTES, resume)
        result.lost.append(LostRange(kind, pos, stop, reason, count, chunk=is_chunk))
    elif frame is None and opcode in _KNOWN_OPCODES:
        count = None if opcode in (Opcode.CHUNK, Opcode.MESSAGE) else 0
        why = f"file ends inside a {Opcode(opcode).name.lower()} record"
        result.lost.append(LostRange(LossKind.TRUNCATED, pos, stop, why, count, chunk=is_chunk))
    else:
        kind = LossKind.DAMAGED_CHUNK if is_chunk else LossKind.UNREADABLE
        result.lost.append(LostRange(kind, pos, stop, reason, None, chunk=is_chunk))
    return stop


def _trailing_index_count(buf: _Buffer, lo: int, hi: int) -> int | None:
    """Messages listed by a run of message index records that ends exactly at ``hi`` and starts
    at or after ``lo`` (the indexes of a chunk whose length field is damaged), else ``None``."""
    marker = bytes([Opcode.MESSAGE_INDEX])
    pos = buf.find(marker, lo, hi)
    while pos >= 0:
        total, cursor = 0, pos
        while cursor < hi:
            frame = _frame(buf, cursor, hi)
            count = None if frame is None else _message_index_count(buf, frame)
            if frame is None or count is None:
                break
            total, cursor = total + count, frame.end
        if cursor == hi:
            return total
        pos = buf.find(marker, pos + 1, hi)
    return None


def _unframed(buf: _Buffer, pos: int, end: int) -> str:
    """Why no record is framed at ``pos`` (see :func:`_frame`)."""
    opcode = buf[pos]
    if opcode not in _KNOWN_OPCODES and opcode < CUSTOM_OPCODE_MIN:
        return f"no record starts here (opcode byte 0x{opcode:02x})"
    if pos + RECORD_HEADER_BYTES > end:
        return "file ends inside a record header"
    return f"{Opcode(opcode).name.lower()} record length runs past the end of the file"


def _messages_in(frame: _Frame) -> int:
    return 1 if frame.opcode == Opcode.MESSAGE else 0


def _why(exc: BaseException) -> str:
    text = str(exc).strip()
    name = type(exc).__name__
    if name == "EndOfFile" or not text:
        return "file ends inside a record" if name == "EndOfFile" else name
    return text.splitlines()[0]
