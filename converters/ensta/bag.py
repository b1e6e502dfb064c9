"""Opening robot recordings: ROS 1 bags, ROS 2 bags (folders or bare storage files).

:class:`BagReader` reads them through rosbags' low-level readers and builds
the message types from the definitions the recording carries, one topic at a
time: a topic whose definition cannot be parsed (a service event of ``ros2
bag record --services``, say) is set aside and named
(:attr:`BagReader.unparsed`) instead of failing the whole recording, as
rosbags' ``AnyReader`` does. A ROS 2 bag without definitions (rosbag2 before
Iron) is read with rosbags' type store of its ROS distribution (Humble when
it names none).

Every failure is one :class:`ConversionError` line: an empty recording is
"no messages", a damaged one names the full path and the reindex command of
its ROS version.
"""

from __future__ import annotations

import contextlib
import heapq
import queue
import struct
import threading
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

from rliac_data.errors import ConversionError
from rliac_data.mcap.reader import MCAP_MAGIC

ROS1_MAGIC = b"#ROSBAG V2.0\n"
#: Bare ROS 2 storage files rosbags reads without their bag folder.
ROS2_FILES = (".mcap", ".db3")

_REINDEX_1 = (
    "it is corrupt, truncated or was not closed properly (unindexed). Reindex it with "
    "`rosbag reindex {path}` (it writes the fixed bag and keeps a .orig.bag backup), "
    "then convert again"
)
_REINDEX_2 = (
    "it is corrupt, truncated or was not closed properly. Reindex it with "
    "`ros2 bag reindex {path}` (add `-s mcap` or `-s sqlite3` for its storage), then convert again"
)


def bag_paths(source: Path) -> list[Path]:
    """The recording files of ``source``.

    A ``.bag`` file, ROS 1 split bags in a folder, a ROS 2 bag folder (with
    ``metadata.yaml``) or a bare ROS 2 storage file (``.mcap``, ``.db3``).

    Raises:
        ConversionError: ``source`` is none of these.
    """
    source = Path(source)
    if source.is_file():
        return [source]
    if source.is_dir():
        if (source / "metadata.yaml").is_file():
            return [source]
        bags = sorted(source.glob("*.bag"))
        if bags:
            return bags
    if not source.exists():
        msg = f"{source}: no such file or folder"
        raise ConversionError(msg)
    msg = (
        f"{source}: expected a ROS 1 .bag file, a ROS 2 bag folder (with metadata.yaml) or "
        "a ROS 2 .mcap / .db3 file"
    )
    raise ConversionError(msg)


def is_ros2(paths: Sequence[Path]) -> bool:
    """Whether ``paths`` (from :func:`bag_paths`) is a ROS 2 recording."""
    return any(p.suffix != ".bag" for p in paths)


def bag_error(source: Path, err: BaseException, *, ros2: bool) -> ConversionError:
    """The one-line error of a recording that cannot be read, with how to reindex it."""
    detail = " ".join(str(a) for a in err.args).strip() or type(err).__name__
    detail = detail.splitlines()[0]
    hint = (_REINDEX_2 if ros2 else _REINDEX_1).format(path=Path(source).resolve())
    return ConversionError(f"{source}: cannot read the bag ({detail}); {hint}")


def reader_errors() -> tuple[type[BaseException], ...]:
    """What a damaged bag raises: rosbags' errors, and decompressors' / sqlite's on garbage."""
    import sqlite3

    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError

    return (
        Reader1Error,
        Reader2Error,
        SerdeError,
        OSError,  # bz2 on corrupt data
        EOFError,
        struct.error,
        sqlite3.DatabaseError,
        KeyError,  # rosbags' mcap reader on a chunk that names an unknown channel
        ValueError,
    )


def mcap_encodings(path: Path) -> dict[str, str] | None:
    """Topic -> message encoding of an MCAP file that is not a unified dataset, else None.

    None for a unified rliac dataset (it has the ``rliac`` metadata record) or
    a file the mcap library cannot read (rosbags then says what is wrong).
    """
    from mcap.reader import make_reader

    from rliac_data import schema

    try:
        with path.open("rb") as f:
            if f.read(8) != MCAP_MAGIC:
                return None
            f.seek(0)
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                return None
            if any(m.name == schema.METADATA_NAME for m in summary.metadata_indexes):
                return None
            return {c.topic: c.message_encoding for c in summary.channels.values()}
    except Exception:  # the mcap library raises assorted errors on garbage
        return None


def _check_mcap(path: Path) -> None:
    """Refuse an MCAP file rosbags cannot read as a ROS 2 bag, naming why."""
    encodings = mcap_encodings(path)
    if encodings is None:
        return
    if not encodings:
        return  # no channel: read as an empty bag
    if "cdr" not in encodings.values():
        shown = ", ".join(f"{t} ({e})" for t, e in sorted(encodings.items())[:4])
        msg = (
            f"{path}: an MCAP file without ROS 2 (cdr) messages: {shown}; the ensta converter "
            "reads ROS 1 and ROS 2 recordings (Foxglove's json / protobuf schemas are not ROS)"
        )
        raise ConversionError(msg)


class BagReader:
    """An open recording: the topics it can parse, their messages, decoded on demand.

    Args:
        source: what the user named (for messages).
        paths: its files (:func:`bag_paths`).

    Attributes:
        is2: True for ROS 2.
        connections: connections whose messages can be decoded.
        unparsed: topic -> why its messages cannot be decoded (they are left out).
        message_count: messages in the recording, all topics.
        reindexed: one line per ROS 1 bag read without its index (cut short or
            never indexed), saying how much was read.
    """

    def __init__(self, source: Path, paths: Sequence[Path]) -> None:
        self.source = Path(source)
        self.paths = list(paths)
        self.is2 = is_ros2(self.paths)
        self._readers: list[Any] = []
        self.connections: list[Any] = []
        self.unparsed: dict[str, str] = {}
        self.message_count = 0
        self.reindexed: list[str] = []
        self._store: Any = None

    def open(self) -> BagReader:
        """Open the files and build the message types (see the module docstring)."""
        from rosbags.rosbag1 import Reader as Reader1
        from rosbags.rosbag2 import Reader as Reader2

        try:
            if self.is2:
                for p in self.paths:
                    if p.suffix == ".mcap":
                        _check_mcap(p)
                self._readers = [Reader2(p) for p in self.paths]
                for reader in self._readers:
                    reader.open()
            else:
                self._readers = [self._open_ros1(Reader1, p) for p in self.paths]
            self.message_count = sum(int(r.message_count) for r in self._readers)
            if self.message_count == 0:
                kind = "ROS 2 bag" if self.is2 else "ROS 1 bag"
                msg = f"{self.source}: the {kind} holds no messages (an empty recording)"
                raise ConversionError(msg)
            self._build_types()
        except ConversionError:
            self.close()
            raise
        except reader_errors() as err:
            self.close()
            raise bag_error(self.source, err, ros2=self.is2) from err
        return self

    def _open_ros1(self, reader_class: Any, path: Path) -> Any:
        """rosbags' reader of ``path``; for a bag cut short or never indexed, the reindexing one.

        The bag is then read in order up to its last whole record, as
        ``rosbag reindex`` would, and :attr:`reindexed` says so.
        """
        from rliac_data.converters.ensta.reindex import ReindexingReader

        reader = reader_class(path)
        try:
            reader.open()
        except reader_errors() as err:
            again = ReindexingReader(path)
            try:
                again.open()
            except reader_errors():
                with contextlib.suppress(Exception):
                    again.close()
                raise err from None
            if again.message_count == 0:
                again.close()
                raise
            if again.cut:
                line = (
                    f"{path}: cut short at byte {again.size}, without its index; read the "
                    f"{again.message_count} whole messages before the cut in order"
                )
            else:
                line = (
                    f"{path}: not indexed (its recorder never closed it); read its "
                    f"{again.message_count} messages in order"
                )
            self.reindexed.append(line + ", as `rosbag reindex` would")
            return again
        return reader

    def _build_types(self) -> None:
        from rosbags.interfaces import MessageDefinitionFormat
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.EMPTY)
        default = None
        every = [c for r in self._readers for c in r.connections]
        for conn in every:
            if conn.msgdef.format == MessageDefinitionFormat.NONE:
                if default is None:
                    default = get_typestore(self._default_store(Stores))
                if conn.msgtype not in default.fielddefs:
                    self.unparsed[conn.topic] = (
                        f"{conn.msgtype}: the bag has no definition of it and rosbags does not know it"
                    )
                    continue
                typs = dict(default.fielddefs)
            else:
                try:
                    typs = _definition_types(conn)
                except Exception as err:  # rosbags' parsers raise several kinds
                    first = str(err).splitlines()[0] if str(err) else type(err).__name__
                    what = " (a service event)" if "/srv/" in conn.msgtype else ""
                    self.unparsed[conn.topic] = (
                        f"{conn.msgtype}{what}: its definition cannot be parsed ({first})"
                    )
                    continue
            new = {k: v for k, v in typs.items() if k not in store.fielddefs}
            try:
                store.register(new)
            except Exception as err:
                self.unparsed[conn.topic] = f"{conn.msgtype}: {err}"
                continue
            self.connections.append(conn)
        self._store = store

    def _default_store(self, stores: Any) -> Any:
        if not self.is2:
            return stores.ROS1_NOETIC
        distro = str(getattr(self._readers[0], "ros_distro", "") or "humble").lower()
        return getattr(stores, f"ROS2_{distro.upper()}", stores.ROS2_HUMBLE)

    def messages(
        self, connections: Iterable[Any], *, read_ahead: int = 0
    ) -> Iterator[tuple[Any, int, bytes]]:
        """(connection, log time ns, raw bytes) of ``connections``, in log-time order.

        Args:
            connections: the connections to read.
            read_ahead: messages a reader thread may read ahead of the caller
                (0 = none): the file reads and decompression of the bag's
                chunks release the GIL and overlap the caller's decoding.
        """
        wanted = list(connections)
        if not wanted:
            return
        owners: dict[int, tuple[Any, list[Any]]] = {}
        for conn in wanted:  # rosbags: a connection's owner is the reader that yields it
            owners.setdefault(id(conn.owner), (conn.owner, []))[1].append(conn)
        streams = [owner.messages(connections=conns) for owner, conns in owners.values()]
        merged = heapq.merge(*streams, key=lambda m: m[1])
        yield from (_read_ahead(merged, read_ahead) if read_ahead > 0 else merged)

    def deserialize(self, raw: bytes | memoryview, msgtype: str) -> Any:
        """The message of type ``msgtype`` in ``raw`` (CDR for ROS 2, ROS 1 serialisation)."""
        if self.is2:
            return self._store.deserialize_cdr(raw, msgtype)
        return self._store.deserialize_ros1(raw, msgtype)

    def close(self) -> None:
        """Close every file (safe twice)."""
        readers, self._readers = self._readers, []
        for reader in readers:
            try:
                reader.close()
            except Exception:  # a reader that failed to open has nothing to close
                continue

    def __enter__(self) -> BagReader:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


_END = object()


def _read_ahead(items: Iterator[Any], depth: int, batch: int = 16) -> Iterator[Any]:
    """``items``, produced by a thread up to ``depth`` batches ahead; its errors re-raised here.

    Items travel in lists of ``batch``: every hand-over between the threads
    costs a GIL switch, one a batch instead of one an item.
    """
    buffer: queue.Queue[Any] = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def put(value: Any) -> bool:
        while not stop.is_set():
            try:
                buffer.put(value, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def produce() -> None:
        try:
            chunk: list[Any] = []
            for item in items:
                chunk.append(item)
                if len(chunk) >= batch:
                    if not put(chunk):
                        return
                    chunk = []
            if chunk and not put(chunk):
                return
            put(_END)
        except BaseException as err:  # handed to the consumer, which raises it
            put(err)

    thread = threading.Thread(target=produce, name="bag-read-ahead", daemon=True)
    thread.start()
    try:
        while True:
            got = buffer.get()
            if got is _END:
                return
            if isinstance(got, BaseException):
                raise got
            yield from got
    finally:
        stop.set()
        while thread.is_alive():  # let a blocked put finish
            try:
                buffer.get_nowait()
            except queue.Empty:
                thread.join(timeout=0.05)


def _definition_types(conn: Any) -> dict[str, Any]:
    """The types of one connection's message definition (msg or idl)."""
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    if conn.msgdef.format == MessageDefinitionFormat.MSG:
        return dict(get_types_from_msg(conn.msgdef.data, conn.msgtype))
    sep = "=" * 80 + "\n"
    data = conn.msgdef.data
    typs: dict[str, Any] = {}
    if data.startswith(f"{sep}IDL: "):
        for part in data.split(sep)[1:]:
            _, idl = part.split("\n", 1)
            typs.update(get_types_from_idl(idl))
    else:
        typs.update(get_types_from_idl(data))
    return typs


def open_bag(source: Path) -> BagReader:
    """An open :class:`BagReader` of ``source`` (close it), with one-line errors.

    Raises:
        ConversionError: not a recording, a ``.bag`` without the ROS 1 header,
            an MCAP file of another kind, a damaged or unindexed bag.
    """
    paths = bag_paths(source)
    if not is_ros2(paths):
        for p in paths:
            with p.open("rb") as f:
                if f.read(13) != ROS1_MAGIC:
                    msg = f"{p}: not a ROS 1 bag (it does not start with '#ROSBAG V2.0')"
                    raise ConversionError(msg)
    return BagReader(source, paths).open()


__all__ = [
    "ROS1_MAGIC",
    "ROS2_FILES",
    "BagReader",
    "bag_error",
    "bag_paths",
    "is_ros2",
    "mcap_encodings",
    "open_bag",
    "reader_errors",
]
