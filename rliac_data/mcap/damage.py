"""Damage in MCAP files: chunks that fail their CRC or do not decompress, a cut-short file.

Every reader of the toolkit reads chunks through :func:`read_chunk`, which
checks a chunk against its chunk index (the summary's), decompresses it
(zstd, lz4 or none), checks the CRC of its records and parses them; any
failure is a :class:`Damage`, and :func:`damaged_file_error` turns damage
into one :class:`~rliac_data.errors.DamagedFileError` line that names the
file, the chunk's time range and message counts (from the chunk and
message indexes) and ``rliac-data recover``. A chunk without a CRC (0) is
intact when every record in it parses.

:func:`check_end` finds a file cut short (no footer magic at its end) and
a footer or summary whose CRC does not match; :func:`check_chunks` reads
every chunk of a file once (``rliac-data info``, ``--skip-damaged``).
"""

from __future__ import annotations

import contextlib
import io
import os
import struct
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import IO

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    Schema,
)
from mcap.summary import Summary

from rliac_data import schema
from rliac_data.errors import DamagedFileError

MAGIC = b"\x89MCAP0\r\n"
#: Opcode (1), length (8), summary start (8), summary offset start (8), summary CRC (4).
FOOTER_SIZE = 1 + 8 + 8 + 8 + 4
#: Environment variable holding the process's ``--skip-damaged`` choice: the pid
#: of the command that made it (any value = skip); worker processes inherit it
#: (see :func:`rliac_data.parallel.run_tasks`) and leave the warning to that command.
SKIP_ENV = "RLIAC_SKIP_DAMAGED"


class Unreadable(Exception):
    """A record that cannot be read; the message says why (internal to the readers)."""


@dataclass(frozen=True)
class Damage:
    """One damaged place of an MCAP file.

    Attributes:
        what: ``chunk``, ``summary``, ``footer``, ``metadata`` or ``truncated``.
        reason: what is wrong, e.g. ``fails its CRC``.
        offset: byte offset of the damaged record (or of the cut).
        chunk: 1-based position of the chunk in the file (0 = not a chunk).
        chunks: chunks in the file (0 = unknown).
        start_ns, end_ns: log-time range of the chunk's messages (ns), None = unknown.
        messages: messages in the chunk (from its message indexes), None = unknown.
        frames: ``/frame`` messages among them, None = unknown.
        frame_names: first and last frame name in the range (from ``rliac.index``), or ().
    """

    what: str
    reason: str
    offset: int = 0
    chunk: int = 0
    chunks: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    messages: int | None = None
    frames: int | None = None
    frame_names: tuple[str, ...] = ()

    def describe(self, origin_ns: int | None = None) -> str:
        """One phrase: where, what it held, what is wrong (times relative to ``origin_ns``)."""
        if self.what == "truncated":
            return f"the file was cut short at byte {self.offset} ({self.reason})"
        if self.what != "chunk":
            return f"its {self.what} is damaged ({self.reason})"
        where = f"chunk {self.chunk} of {self.chunks}" if self.chunks else "a chunk"
        where += f" at byte {self.offset}"
        held: list[str] = []
        if self.start_ns is not None and self.end_ns is not None:
            base = origin_ns if origin_ns is not None else 0
            held.append(
                f"{(self.start_ns - base) / 1e9:.3f}-{(self.end_ns - base) / 1e9:.3f} s"
                + (" into the recording" if origin_ns is not None else "")
                + f", stamps {self.start_ns}-{self.end_ns} ns"
            )
        if self.messages is not None:
            held.append(f"{self.messages} messages")
        if self.frames is not None:
            names = "..".join(dict.fromkeys(self.frame_names))
            held.append(f"{self.frames} frames" + (f" {names}" if names else ""))
        return f"{where} ({'; '.join(held)}) {self.reason}" if held else f"{where} {self.reason}"


def damaged_file_error(
    path: str | os.PathLike[str],
    damage: Sequence[Damage],
    *,
    origin_ns: int | None = None,
    skippable: bool = True,
) -> DamagedFileError:
    """The one-line error for ``damage`` (the first named, the others counted).

    Args:
        path: the file.
        damage: what was found (at least one).
        origin_ns: first message time, so chunk times read as seconds into the recording.
        skippable: say that ``--skip-damaged`` would skip it (damaged chunks
            of a file whose summary is intact).
    """
    first = damage[0]
    text = f"{path}: damaged: {first.describe(origin_ns)}"
    if len(damage) > 1:
        text += f" (and {len(damage) - 1} more damaged place(s))"
    text += f"; `rliac-data recover {path} OUT.mcap` keeps the intact part"
    if skippable and all(d.what == "chunk" for d in damage):
        text += " (or skip its frames with --skip-damaged where a command offers it)"
    return DamagedFileError(text)


def skip_default() -> bool:
    """The process's ``--skip-damaged`` choice (environment :data:`SKIP_ENV`)."""
    return os.environ.get(SKIP_ENV, "") not in ("", "0")


def skip_inherited() -> bool:
    """Whether the choice came from another process: a worker of the command that warns."""
    value = os.environ.get(SKIP_ENV, "")
    return value.isdigit() and value not in ("0", "1") and value != str(os.getpid())


_LOST: dict[str, tuple[int, int]] = {}


def note_lost(path: str | os.PathLike[str], lost: int, total: int) -> None:
    """Record that a dataset read here left out ``lost`` of ``total`` frames of ``path``."""
    _LOST[str(path)] = (lost, total)


def take_lost() -> dict[str, tuple[int, int]]:
    """The :func:`note_lost` records since the last call (path -> (lost, total)), then forget them."""
    out = dict(_LOST)
    _LOST.clear()
    return out


def set_skip_default(skip: bool) -> None:
    """Set the process's ``--skip-damaged`` choice (inherited by worker processes)."""
    if skip:
        os.environ[SKIP_ENV] = str(os.getpid())
    else:
        os.environ.pop(SKIP_ENV, None)


# -- chunks ---------------------------------------------------------------------------


def _decompress(compression: str, data: bytes, size: int, *, partial: bool) -> bytes:
    """The chunk's records; ``partial``: as much as a cut-short stream gives."""
    try:
        if compression == "zstd":
            import zstandard

            if partial:
                return bytes(zstandard.ZstdDecompressor().decompressobj().decompress(data))
            out = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
            return bytes(out)
        if compression == "lz4":
            import lz4.frame

            if partial:
                return bytes(lz4.frame.LZ4FrameDecompressor().decompress(data))
            return bytes(lz4.frame.decompress(data))
    except Exception as err:  # zstandard.ZstdError, RuntimeError of lz4, ...
        first = (str(err).splitlines() or [type(err).__name__])[0]
        msg = f"does not decompress ({compression}: {first})"
        raise Unreadable(msg) from err
    if compression:
        msg = f"uses an unknown compression {compression!r}"
        raise Unreadable(msg)
    return data


def _records(data: bytes, *, partial: bool) -> list[McapRecord]:
    """Schema, Channel and Message records of a chunk's records (others skipped)."""
    out: list[McapRecord] = []
    stream = ReadDataStream(io.BytesIO(data))
    end = len(data)
    while stream.count < end:
        start = stream.count
        if end - start < 9:
            if partial:
                break
            msg = f"does not parse (a record cut at byte {start} of its {end} bytes)"
            raise Unreadable(msg)
        opcode = stream.read1()
        length = stream.read8()
        if length > end - stream.count:
            if partial:
                break
            msg = f"does not parse (record of opcode {opcode:#x} runs past the chunk's end)"
            raise Unreadable(msg)
        body = stream.read(length) if length else b""
        inner = ReadDataStream(io.BytesIO(body))
        try:
            if opcode == Opcode.MESSAGE:
                out.append(Message.read(inner, length))
            elif opcode == Opcode.SCHEMA:
                out.append(Schema.read(inner))
            elif opcode == Opcode.CHANNEL:
                out.append(Channel.read(inner))
            elif opcode not in set(Opcode):
                msg = f"does not parse (unknown record opcode {opcode:#x} at byte {start})"
                raise Unreadable(msg)
            if inner.count > length:
                raise ValueError("record longer than its length")
        except Unreadable:
            raise
        except Exception as err:  # struct.error, UnicodeDecodeError, EndOfFile, ...
            msg = f"does not parse ({type(err).__name__} in a record at byte {start})"
            raise Unreadable(msg) from err
    return out


def chunk_records(chunk: Chunk, *, partial: bool = False) -> list[McapRecord]:
    """Decompress ``chunk``, check its CRC and parse its records.

    Args:
        chunk: the Chunk record.
        partial: the chunk was cut short: return the whole records its
            compressed prefix gives (no CRC to check).

    Raises:
        Unreadable: it does not decompress, fails its CRC or does not parse.
    """
    data = _decompress(chunk.compression, chunk.data, chunk.uncompressed_size, partial=partial)
    if not partial:
        if len(data) != chunk.uncompressed_size:
            msg = f"decompresses to {len(data)} bytes, its header says {chunk.uncompressed_size}"
            raise Unreadable(msg)
        if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
            msg = "fails its CRC"
            raise Unreadable(msg)
    return _records(data, partial=partial)


def parse_chunk(body: bytes, *, partial: bool = False) -> Chunk:
    """The Chunk record of a chunk record's body (after opcode and length).

    Raises:
        Unreadable: the header does not parse or its data runs past the record.
    """
    head = struct.Struct("<QQQII")
    if len(body) < head.size:
        msg = "does not parse (its header is cut)"
        raise Unreadable(msg)
    start, end, size, crc, name_length = head.unpack_from(body)
    pos = head.size
    if pos + name_length + 8 > len(body):
        msg = "does not parse (its compression name runs past the record)"
        raise Unreadable(msg)
    try:
        compression = body[pos : pos + name_length].decode()
    except UnicodeDecodeError as err:
        msg = "does not parse (its compression name is not text)"
        raise Unreadable(msg) from err
    pos += name_length
    (data_length,) = struct.unpack_from("<Q", body, pos)
    pos += 8
    if pos + data_length > len(body) and not partial:
        msg = "does not parse (its data runs past the record)"
        raise Unreadable(msg)
    return Chunk(
        compression=compression,
        data=bytes(body[pos : pos + data_length]),
        message_end_time=end,
        message_start_time=start,
        uncompressed_crc=crc,
        uncompressed_size=size,
    )


def read_chunk(stream: IO[bytes], index: ChunkIndex) -> list[McapRecord]:
    """The records of the chunk at ``index``, checked against it (see :func:`chunk_records`).

    Raises:
        Unreadable: the chunk does not match its index, does not decompress,
            fails its CRC or does not parse.
    """
    stream.seek(index.chunk_start_offset)
    raw = stream.read(index.chunk_length)
    if len(raw) < index.chunk_length:
        msg = "is cut (the file ends inside it)"
        raise Unreadable(msg)
    opcode, length = struct.unpack_from("<BQ", raw) if len(raw) >= 9 else (0, 0)
    if opcode != Opcode.CHUNK or length != index.chunk_length - 9:
        msg = "is not where its chunk index says (the record there is no chunk of that length)"
        raise Unreadable(msg)
    chunk = parse_chunk(raw[9:])
    differ = [
        name
        for name, got, want in (
            ("start time", chunk.message_start_time, index.message_start_time),
            ("end time", chunk.message_end_time, index.message_end_time),
            ("compression", chunk.compression, index.compression),
            ("size", len(chunk.data), index.compressed_size),
            ("uncompressed size", chunk.uncompressed_size, index.uncompressed_size),
        )
        if got != want
    ]
    if differ:
        msg = f"has a damaged header ({', '.join(differ)} differ from its chunk index)"
        raise Unreadable(msg)
    return chunk_records(chunk)


def chunk_counts(
    stream: IO[bytes], index: ChunkIndex, frame_channels: set[int]
) -> tuple[int | None, int | None]:
    """(messages, frames) of a chunk from its message index records; None when unreadable."""
    if not index.message_index_offsets:
        return None, None
    messages = frames = 0
    try:
        for channel_id, offset in index.message_index_offsets.items():
            stream.seek(offset)
            head = stream.read(9)
            opcode, length = struct.unpack("<BQ", head)
            if opcode != Opcode.MESSAGE_INDEX or length > index.message_index_length:
                return None, None
            record = MessageIndex.read(ReadDataStream(io.BytesIO(stream.read(length))))
            if record.channel_id != channel_id:
                return None, None
            messages += len(record.records)
            if channel_id in frame_channels:
                frames += len(record.records)
    except Exception:  # a damaged message index: the counts are unknown, not an error
        return None, None
    return messages, frames


def chunk_damage(
    stream: IO[bytes],
    summary: Summary,
    position: int,
    reason: str,
    *,
    frame_topic: str,
    frame_names: Sequence[tuple[str, int]] = (),
) -> Damage:
    """The :class:`Damage` of chunk ``position`` (0-based in the summary's chunk indexes).

    Args:
        frame_topic: the topic whose messages count as frames.
        frame_names: (name, stamp ns) of every frame, from ``rliac.index``.
    """
    index = summary.chunk_indexes[position]
    frame_channels = {cid for cid, c in summary.channels.items() if c.topic == frame_topic}
    messages, frames = chunk_counts(stream, index, frame_channels)
    inside = [  # every frame with a stamp in the range: its messages may be in this chunk
        n for n, s in frame_names if index.message_start_time <= s <= index.message_end_time
    ]
    return Damage(
        what="chunk",
        reason=reason,
        offset=index.chunk_start_offset,
        chunk=position + 1,
        chunks=len(summary.chunk_indexes),
        start_ns=index.message_start_time,
        end_ns=index.message_end_time,
        messages=messages,
        frames=len(inside) if frame_names else frames,
        frame_names=(inside[0], inside[-1]) if inside else (),
    )


def check_chunks(
    stream: IO[bytes],
    summary: Summary,
    *,
    frame_topic: str,
    frame_names: Sequence[tuple[str, int]] = (),
) -> list[Damage]:
    """Read every chunk of the summary once; the damaged ones (in file order)."""
    out: list[Damage] = []
    for position, index in enumerate(summary.chunk_indexes):
        try:
            read_chunk(stream, index)
        except Unreadable as err:
            out.append(
                chunk_damage(
                    stream,
                    summary,
                    position,
                    str(err),
                    frame_topic=frame_topic,
                    frame_names=frame_names,
                )
            )
    return out


# -- reading in order, without the summary ----------------------------------------------

_OPCODES = frozenset(int(o) for o in Opcode)
_DATA_RECORDS = {
    Opcode.HEADER: Header.read,
    Opcode.SCHEMA: Schema.read,
    Opcode.CHANNEL: Channel.read,
    Opcode.METADATA: Metadata.read,
    Opcode.ATTACHMENT: Attachment.read,
    Opcode.DATA_END: DataEnd.read,
}


def walk(
    stream: IO[bytes],
    size: int,
    *,
    summary: Summary | None = None,
    frame_names: Sequence[tuple[str, int]] = (),
) -> Iterator[McapRecord | Damage]:
    """The records of the data section in file order, and the damage met on the way.

    Reads record after record from the start, as ``mcap recover`` does: the
    Schema, Channel and Message records of every intact chunk, the records
    between chunks (Header, Metadata, Attachment, Schema, Channel, Message),
    then stops at DataEnd. A chunk that does not decompress, fails its CRC or
    does not parse is a :class:`Damage` and the walk goes on with the next
    record; a file cut short ends with a ``truncated`` Damage after the whole
    records of its last, cut chunk. With ``summary`` (an intact one), chunks
    are checked against their chunk indexes, and a record whose framing is
    lost is passed over up to the next chunk the summary knows.

    Args:
        stream: the file, any position.
        size: its size (bytes).
        summary: the file's summary when it is intact, else None.
        frame_names: (name, stamp ns) of every frame, from ``rliac.index``: a
            damaged chunk then names the frames it loses, as the reader does.
    """
    positions = {}
    if summary is not None:
        positions = {c.chunk_start_offset: k for k, c in enumerate(summary.chunk_indexes)}
    starts = sorted(positions)
    frame_topic = schema.FRAME.name
    pos = len(MAGIC)
    number = 0
    while True:
        if pos + 9 > size:
            yield Damage(
                "truncated",
                "no DataEnd, summary or footer: the recording was "
                "interrupted or the copy is incomplete",
                offset=pos,
            )
            return
        stream.seek(pos)
        opcode, length = struct.unpack("<BQ", stream.read(9))
        if opcode not in _OPCODES:
            later = [o for o in starts if o > pos]
            reason = f"the record at byte {pos} does not parse (opcode {opcode:#x})"
            if not later:
                yield Damage("records", reason + ": nothing after it can be read", offset=pos)
                return
            passed = [o for o in starts if pos <= o < later[0]]
            for o in passed:  # the chunk whose head is damaged
                assert summary is not None  # only a summary gives chunk starts
                yield chunk_damage(
                    stream,
                    summary,
                    positions[o],
                    "does not parse",
                    frame_topic=frame_topic,
                    frame_names=frame_names,
                )
            if not passed:
                yield Damage("records", reason + f": passed over up to byte {later[0]}", offset=pos)
            pos = later[0]
            continue
        if pos + 9 + length > size:
            if opcode == Opcode.CHUNK:
                number += 1
                stream.seek(pos + 9)
                partial: list[McapRecord] = []
                with contextlib.suppress(Unreadable):  # a cut chunk that gives nothing
                    partial = chunk_records(
                        parse_chunk(stream.read(size - pos - 9), partial=True), partial=True
                    )
                yield from partial
            yield Damage(
                "truncated",
                f"in a {_name(opcode)} record of {length} bytes: the recording was "
                "interrupted or the copy is incomplete",
                offset=size,
            )
            return
        body = stream.read(length)
        if opcode == Opcode.CHUNK:
            number += 1
            position = positions.get(pos)
            try:
                if summary is not None and position is not None:
                    records = read_chunk(stream, summary.chunk_indexes[position])
                else:
                    records = chunk_records(parse_chunk(body))
            except Unreadable as err:
                if summary is not None and position is not None:
                    yield chunk_damage(
                        stream,
                        summary,
                        position,
                        str(err),
                        frame_topic=frame_topic,
                        frame_names=frame_names,
                    )
                else:
                    yield _header_damage(body, pos, number, str(err))
            else:
                yield from records
        elif opcode == Opcode.MESSAGE:
            try:
                yield Message.read(ReadDataStream(io.BytesIO(body)), length)
            except Exception:  # a message between chunks that does not parse
                yield Damage("records", f"the message at byte {pos} does not parse", offset=pos)
        elif opcode in _DATA_RECORDS:
            try:
                record = _DATA_RECORDS[Opcode(opcode)](ReadDataStream(io.BytesIO(body)))
            except Exception:  # struct.error, UnicodeDecodeError, EndOfFile
                what = "metadata" if opcode == Opcode.METADATA else "records"
                yield Damage(
                    what, f"the {_name(opcode)} record at byte {pos} does not parse", offset=pos
                )
            else:
                yield record
                if opcode == Opcode.DATA_END:
                    return
        elif opcode == Opcode.FOOTER:
            return
        pos += 9 + length


def _name(opcode: int) -> str:
    return Opcode(opcode).name.lower().replace("_", " ") if opcode in _OPCODES else hex(opcode)


def _header_damage(body: bytes, offset: int, number: int, reason: str) -> Damage:
    """Damage of a chunk no summary describes: its times from its own header, if they parse."""
    start = end = None
    if len(body) >= 16:
        start, end = struct.unpack_from("<QQ", body)
        if start > end:
            start = end = None
    return Damage("chunk", reason, offset=offset, chunk=number, start_ns=start, end_ns=end)


# -- the end of a file ------------------------------------------------------------------


def check_end(stream: IO[bytes], size: int) -> Damage | None:
    """A cut-short file, or a footer or summary that fails its CRC; None when sound.

    The footer's summary CRC covers the summary section and the footer up to
    the CRC field.
    """
    if size < 2 * len(MAGIC) + FOOTER_SIZE:
        return Damage("truncated", "no footer: the file is too short to hold one", offset=size)
    stream.seek(size - len(MAGIC) - FOOTER_SIZE)
    tail = stream.read(FOOTER_SIZE + len(MAGIC))
    opcode, length, summary_start, offset_start, crc = struct.unpack_from("<BQQQI", tail)
    if tail[FOOTER_SIZE:] != MAGIC:
        return Damage(
            "truncated",
            "no footer and no summary: the recording was interrupted or the copy is incomplete",
            offset=size,
        )
    footer_at = size - len(MAGIC) - FOOTER_SIZE
    if (
        opcode != Opcode.FOOTER
        or length != FOOTER_SIZE - 9
        or summary_start > footer_at
        or (offset_start and not summary_start <= offset_start <= footer_at)
    ):
        return Damage("footer", "it does not parse", offset=footer_at)
    if crc != 0:
        begin = summary_start if summary_start else footer_at
        stream.seek(begin)
        covered = stream.read(footer_at + FOOTER_SIZE - 4 - begin)
        if zlib.crc32(covered) != crc:
            what = "summary" if summary_start else "footer"
            return Damage(what, "it fails its CRC", offset=begin)
    return None


__all__ = [
    "FOOTER_SIZE",
    "MAGIC",
    "SKIP_ENV",
    "Damage",
    "Unreadable",
    "check_chunks",
    "check_end",
    "chunk_counts",
    "chunk_damage",
    "chunk_records",
    "damaged_file_error",
    "note_lost",
    "parse_chunk",
    "read_chunk",
    "set_skip_default",
    "skip_default",
    "skip_inherited",
    "take_lost",
    "walk",
]
