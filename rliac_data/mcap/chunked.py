"""An MCAP writer whose chunks are compressed, checksummed and hashed on worker threads.

The mcap library's ``Writer`` compresses each chunk where the messages are
added, at zstd's default level 3, and copies every record twice; on a
conversion that is most of the time. :class:`ChunkedWriter` writes the same
records (MCAP 0, chunked, with message indexes, a summary of schemas,
channels, statistics, chunk and metadata indexes, summary offsets and a
footer CRC) but hands each finished chunk to worker threads while the
caller goes on decoding the next frames: :data:`WORKERS` threads join,
checksum and compress chunks (zstd level :data:`ZSTD_LEVEL`, lz4, or none),
one more feeds their messages to the content hash in file order, and the
caller writes the finished chunks in order with their message indexes.
zstandard, lz4, zlib, hashlib and file writes release the GIL. At most
:data:`MAX_PENDING` chunks wait, so memory stays flat.

The data section CRC of the DataEnd record is 0 ("not computed", as the MCAP
specification allows): every chunk carries the CRC of its content and the
summary its own.
"""

from __future__ import annotations

import hashlib
import struct
import threading
import zlib
from collections import deque
from collections.abc import Callable, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import IO

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from rliac_data.errors import DatasetError

MAGIC = b"\x89MCAP0\r\n"
#: Chunk compressions ``DatasetWriter`` / ``rliac-data convert --compression`` take.
COMPRESSIONS = ("zstd", "lz4", "none")
#: zstd level of the chunks: 1 compresses these images 2.5x faster than the default 3
#: for 5% larger chunks (ratio 1.92 against 2.02 on 320x240 rgb + depth).
ZSTD_LEVEL = 1
#: Threads compressing chunks (each joins, checksums and compresses one chunk).
WORKERS = 2
#: Finished chunks that may wait for the workers before ``add_message`` blocks.
MAX_PENDING = 3

_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish
_CHUNK = struct.Struct("<BQQQQI")  # opcode, length, start, end, uncompressed size, crc


def check_chunking(compression: str, chunk_size: int) -> None:
    """Refuse an unknown compression or a non-positive chunk size (bytes).

    Raises:
        DatasetError: naming the value and what was expected.
    """
    if compression not in COMPRESSIONS:
        msg = f"Expected a compression among {', '.join(COMPRESSIONS)}, but got {compression!r}"
        raise DatasetError(msg)
    if chunk_size <= 0:
        msg = f"Expected a positive chunk size (bytes), but got {chunk_size}"
        raise DatasetError(msg)


def _compressor(compression: str) -> Callable[[bytes], bytes]:
    """The chunk compression; one zstd context per thread (a context is not thread-safe)."""
    if compression == "zstd":
        import zstandard

        local = threading.local()

        def zstd(data: bytes) -> bytes:
            context = getattr(local, "context", None)
            if context is None:
                context = local.context = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
            return bytes(context.compress(data))

        return zstd
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.compress
    return bytes


@dataclass
class _Chunk:
    """The records of the chunk being filled (pieces joined once when it is finished)."""

    pieces: list[bytes] = field(default_factory=list)
    size: int = 0
    start: int | None = None
    end: int = 0
    index: dict[int, list[tuple[int, int]]] = field(default_factory=dict)
    hashed: list[bytes] = field(default_factory=list)  # topic, stamp, data of each message


class ChunkedWriter:
    """Writes an MCAP file into ``stream`` (see the module docstring).

    Args:
        stream: a binary stream positioned at 0 (a file, ``io.BytesIO``).
        compression: ``zstd``, ``lz4`` or ``none``.
        chunk_size: bytes of records after which a chunk is finished.
        content_hash: feed ``topic, log time (int64 LE), data`` of every
            message, in order, to a SHA-256 (:attr:`content_hash`).

    Raises:
        DatasetError: unknown compression or non-positive chunk size.
    """

    def __init__(
        self,
        stream: IO[bytes],
        *,
        compression: str = "zstd",
        chunk_size: int = 4 * 1024 * 1024,
        content_hash: bool = False,
    ) -> None:
        check_chunking(compression, chunk_size)
        self._stream = stream
        self._offset = 0  # bytes written so far (tell() of a buffered file costs a syscall)
        self._compression = compression
        self._compress = _compressor(compression)
        self._chunk_size = chunk_size
        self._hash = hashlib.sha256() if content_hash else None
        self._pool = ThreadPoolExecutor(max_workers=WORKERS, thread_name_prefix="mcap-chunks")
        self._hasher = ThreadPoolExecutor(max_workers=1, thread_name_prefix="mcap-hash")
        self._pending: deque[tuple[_Chunk, Future[tuple[bytes, bytes, int]]]] = deque()
        self._hashing: deque[Future[None]] = deque()
        self._chunk = _Chunk()
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._topics: dict[int, bytes] = {}
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._messages = 0
        self._start: int | None = None
        self._end = 0
        self._chunks = 0
        self._metadata = 0
        self._finished = False

    # -- records -------------------------------------------------------------------

    def _put(self, data: bytes) -> None:
        self._stream.write(data)
        self._offset += len(data)

    def start(self, *, profile: str, library: str) -> None:
        """Write the magic and the Header record."""
        builder = RecordBuilder()
        Header(profile=profile, library=library).write(builder)
        self._put(MAGIC + builder.end())

    def register_schema(self, *, name: str, encoding: str, data: bytes) -> int:
        """A new schema's id (from 1); its record goes into the current chunk."""
        schema_id = len(self._schemas) + 1
        record = Schema(id=schema_id, name=name, encoding=encoding, data=data)
        self._schemas[schema_id] = record
        self._add_record(record)
        return schema_id

    def register_channel(
        self, *, topic: str, message_encoding: str, schema_id: int, metadata: Mapping[str, str]
    ) -> int:
        """A new channel's id (from 1); its record goes into the current chunk."""
        channel_id = len(self._channels) + 1
        record = Channel(
            id=channel_id,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata),
        )
        self._channels[channel_id] = record
        self._topics[channel_id] = topic.encode()
        self._counts[channel_id] = 0
        self._add_record(record)
        return channel_id

    def _add_record(self, record: Schema | Channel) -> None:
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._chunk.pieces.append(data)
        self._chunk.size += len(data)

    def add_message(
        self, channel_id: int, *, log_time: int, data: bytes, publish_time: int
    ) -> None:
        """Add a message (time in ns) to the current chunk; a full chunk goes to the worker."""
        chunk = self._chunk
        chunk.index.setdefault(channel_id, []).append((log_time, chunk.size))
        head = _MESSAGE.pack(Opcode.MESSAGE, 22 + len(data), channel_id, 0, log_time, publish_time)
        chunk.pieces += (head, data)
        chunk.size += len(head) + len(data)
        if self._hash is not None:  # what the content hash takes, in order
            chunk.hashed += (
                self._topics[channel_id],
                log_time.to_bytes(8, "little", signed=True),
                data,
            )
        chunk.start = log_time if chunk.start is None else min(chunk.start, log_time)
        chunk.end = max(chunk.end, log_time)
        self._start = log_time if self._start is None else min(self._start, log_time)
        self._end = max(self._end, log_time)
        self._counts[channel_id] += 1
        self._messages += 1
        if chunk.size >= self._chunk_size:
            self._finish_chunk()

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """A Metadata record (after the chunks written so far)."""
        self.flush()
        offset = self._offset
        builder = RecordBuilder()
        Metadata(name=name, metadata=dict(data)).write(builder)
        record = builder.end()
        self._put(record)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record), name=name))
        self._metadata += 1

    # -- chunks --------------------------------------------------------------------

    def _hash_chunk(self, chunk: _Chunk) -> None:
        """On the hashing thread, chunk after chunk in file order.

        One ``update`` of the joined pieces (the same digest as one update a
        piece) takes the GIL twice a chunk instead of three times a message.
        """
        assert self._hash is not None
        self._hash.update(b"".join(chunk.hashed))

    def _pack(self, pieces: list[bytes]) -> tuple[bytes, bytes, int]:
        """On a compression thread: (records, compressed records, CRC of the records)."""
        data = b"".join(pieces)
        return data, self._compress(data), zlib.crc32(data)

    def _finish_chunk(self) -> None:
        chunk = self._chunk
        if not chunk.pieces:
            return
        self._chunk = _Chunk()
        if self._hash is not None:
            self._hashing.append(self._hasher.submit(self._hash_chunk, chunk))
        self._pending.append((chunk, self._pool.submit(self._pack, chunk.pieces)))
        chunk.pieces = []
        while self._pending and (len(self._pending) > MAX_PENDING or self._pending[0][1].done()):
            self._write_next()
        while self._hashing and self._hashing[0].done():
            self._hashing.popleft().result()

    def _write_next(self) -> None:
        chunk, future = self._pending.popleft()
        data, compressed, crc = future.result()  # re-raises a worker's error
        self._write_chunk(chunk, data, compressed, crc)

    def _write_chunk(self, chunk: _Chunk, data: bytes, compressed: bytes, crc: int) -> None:
        name = "" if self._compression == "none" else self._compression
        start_offset = self._offset
        encoded = name.encode()
        length = 8 + 8 + 8 + 4 + 4 + len(encoded) + 8 + len(compressed)
        assert chunk.start is not None or chunk.hashed == []
        begin = chunk.start if chunk.start is not None else 0
        self._put(_CHUNK.pack(Opcode.CHUNK, length, begin, chunk.end, len(data), crc))
        self._put(struct.pack("<I", len(encoded)) + encoded)
        self._put(struct.pack("<Q", len(compressed)))
        self._put(compressed)
        chunk_length = self._offset - start_offset
        index_start = self._offset
        builder = RecordBuilder()
        offsets: dict[int, int] = {}
        for channel_id, entries in chunk.index.items():
            offsets[channel_id] = index_start + builder.count
            MessageIndex(channel_id=channel_id, records=entries).write(builder)
        indexes = builder.end()
        self._put(indexes)
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=begin,
                message_end_time=chunk.end,
                chunk_start_offset=start_offset,
                chunk_length=chunk_length,
                message_index_offsets=offsets,
                message_index_length=len(indexes),
                compression=name,
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        self._chunks += 1

    def flush(self) -> None:
        """Finish the current chunk and write every chunk waiting for the worker."""
        self._finish_chunk()
        while self._pending:
            self._write_next()
        while self._hashing:
            self._hashing.popleft().result()

    @property
    def content_hash(self) -> str:
        """Hex SHA-256 of the messages so far (after :meth:`flush`; "" without hashing)."""
        if self._hash is None:
            return ""
        if self._pending or self._hashing or self._chunk.hashed:
            msg = "content_hash needs flush() first: chunks are still being hashed"
            raise DatasetError(msg)
        return self._hash.hexdigest()

    # -- end -----------------------------------------------------------------------

    def finish(self) -> None:
        """Write the last chunk, DataEnd, the summary and the footer (safe twice)."""
        if self._finished:
            return
        self.flush()
        self._pool.shutdown()
        self._hasher.shutdown()
        self._finished = True
        builder = RecordBuilder()
        DataEnd(data_section_crc=0).write(builder)
        self._put(builder.end())
        summary_start = self._offset
        summary = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: Opcode, records: list[object]) -> None:
            begin = summary.count
            for record in records:
                record.write(summary)  # type: ignore[attr-defined]
            if records:
                offsets.append(
                    SummaryOffset(
                        group_opcode=opcode,
                        group_start=summary_start + begin,
                        group_length=summary.count - begin,
                    )
                )

        group(Opcode.SCHEMA, list(self._schemas.values()))
        group(Opcode.CHANNEL, list(self._channels.values()))
        stats = Statistics(
            message_count=self._messages,
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=self._metadata,
            chunk_count=self._chunks,
            message_start_time=self._start or 0,
            message_end_time=self._end,
            channel_message_counts=dict(self._counts),
        )
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, list(self._chunk_indexes))
        group(Opcode.METADATA_INDEX, list(self._metadata_indexes))
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(data))
        builder = RecordBuilder()
        Footer(
            summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc
        ).write(builder)
        self._put(data + builder.end() + MAGIC)

    def abort(self) -> None:
        """Stop the worker without writing more (the caller drops the file)."""
        self._pending.clear()
        self._hashing.clear()
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._hasher.shutdown(wait=True, cancel_futures=True)
        self._finished = True


__all__ = [
    "COMPRESSIONS",
    "MAX_PENDING",
    "WORKERS",
    "ZSTD_LEVEL",
    "ChunkedWriter",
    "check_chunking",
]
