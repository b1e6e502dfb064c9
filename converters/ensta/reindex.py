"""ROS 1 bags cut short or never indexed, read in order as ``rosbag reindex`` does.

A robot losing power leaves a bag whose header says ``index_pos=0`` (or
points past the end) and whose last chunk is cut; rosbags' reader refuses
it. :class:`ReindexingReader` is that reader with another ``open``: it
walks the records from the bag header on (rosbags' own record parsers:
``Header.read``, ``read_connection``), rebuilds the connections, chunk
infos and message index from the chunks, and stops at the first record
that is not whole. The messages of the cut chunk are kept up to the last
whole one (bz2 and lz4 decompress a prefix). Everything else (``messages``,
``topics``, ``message_count``) is rosbags' code.
"""

from __future__ import annotations

import bz2
import os
from collections import defaultdict
from collections.abc import Callable
from io import BytesIO
from typing import Any

from rosbags.rosbag1 import Reader, ReaderError
from rosbags.rosbag1.reader import (
    Chunk,
    ChunkInfo,
    Header,
    IndexData,
    RecordType,
    decompressors,
    read_bytes,
    read_uint32,
)


def _prefix(compression: str) -> Callable[[bytes], bytes]:
    """A decompressor of a chunk's cut data: what its prefix gives."""
    if compression == "bz2":
        return lambda data: bz2.BZ2Decompressor().decompress(data)
    if compression == "lz4":
        import lz4.frame

        return lambda data: bytes(lz4.frame.LZ4FrameDecompressor().decompress(data))
    return lambda data: data


class ReindexingReader(Reader):
    """rosbags' ROS 1 reader for a bag without a usable index (see the module docstring).

    Attributes:
        read_up_to: byte offset where the whole records end.
        size: the file's size (bytes).
        cut: True when the file ends inside a record.
    """

    def open(self) -> None:
        """Open the bag and rebuild its index from the records."""
        if self.bio is not None:
            msg = "Reader is already open."
            raise ReaderError(msg)
        self.bio = self.path.open("rb")
        self.size = os.fstat(self.bio.fileno()).st_size
        self.cut = False
        self.bio.readline()  # '#ROSBAG V2.0', checked by the caller
        Header.read(self.bio, RecordType.BAGHEADER)
        self.bio.seek(read_uint32(self.bio), os.SEEK_CUR)  # the bag header's padding
        connections: dict[int, Any] = {}
        indexes: dict[int, list[IndexData]] = defaultdict(list)
        while True:
            pos = self.bio.tell()
            self.read_up_to = pos
            if pos >= self.size:
                break
            try:
                header = Header.read(self.bio)
                op = header.get_uint8("op")
                length = read_uint32(self.bio)
            except ReaderError:
                self.cut = True
                break
            if op != RecordType.CHUNK:
                if self.bio.seek(length, os.SEEK_CUR) > self.size:
                    self.cut = True
                    break
                continue
            compression = header.get_string("compression")
            if compression not in decompressors:
                msg = f"Compression {compression!r} is not supported."
                raise ReaderError(msg)
            datapos = self.bio.tell()
            available = min(length, self.size - datapos)
            whole = available == length
            decompress = decompressors[compression] if whole else _prefix(compression)
            chunk = Chunk(available, datapos, decompress)
            try:
                data = decompress(read_bytes(self.bio, available))
            except Exception:  # a cut or damaged chunk that gives nothing
                self.cut = True
                break
            counts = self._index_chunk(pos, BytesIO(data), connections, indexes)
            if counts:
                self.chunks[pos] = chunk
                times = [e.time for c in counts for e in indexes[c] if e.chunk_pos == pos]
                self.chunk_infos.append(ChunkInfo(pos, min(times), max(times) + 1, counts))
            if not whole:
                self.cut = True
                self.read_up_to = datapos + available
                break
        self.connections = [
            type(conn)(*conn[0:5], len(indexes[conn.id]), *conn[6:])
            for conn in connections.values()
        ]
        self.indexes = {c.id: sorted(indexes[c.id]) for c in self.connections}

    def _index_chunk(
        self,
        pos: int,
        chunk: BytesIO,
        connections: dict[int, Any],
        indexes: dict[int, list[IndexData]],
    ) -> dict[int, int]:
        """Index the whole message records of one chunk's records; connection -> count."""
        counts: dict[int, int] = {}
        end = len(chunk.getbuffer())
        bio, self.bio = self.bio, chunk  # rosbags' read_connection reads from self.bio
        try:
            while chunk.tell() < end:
                offset = chunk.tell()
                try:
                    header = Header.read(chunk)
                    op = header.get_uint8("op")
                    if op == RecordType.CONNECTION:
                        chunk.seek(offset)
                        conn = self.read_connection()
                        connections.setdefault(conn.id, conn)
                        continue
                    length = read_uint32(chunk)
                    read_bytes(chunk, length)
                except ReaderError:
                    break  # the record the cut went through
                if op == RecordType.MSGDATA:
                    conn_id = header.get_uint32("conn")
                    if conn_id not in connections:
                        continue  # its connection record was lost
                    indexes[conn_id].append(IndexData(header.get_time("time"), pos, offset))
                    counts[conn_id] = counts.get(conn_id, 0) + 1
        finally:
            self.bio = bio
        return counts


__all__ = ["ReindexingReader"]
