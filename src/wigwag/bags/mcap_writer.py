"""MCAP files written so that a killed recorder loses at most a moment.

**Writing.** :class:`McapWriter` keeps the current chunk in memory and writes it out, with
its message indexes, as soon as its first record is ``chunk_seconds`` old (0.5 s by
default) or it holds ``chunk_bytes``; each chunk goes to the operating system at once,
which is all a process killed by SIGKILL needs: the kernel writes the page cache out
whatever happens to the process. A background thread does the same for a recording that
stalls (no frame for a while, so no write to close the chunk), and ``fsync``s what was
written (at most every ``chunk_seconds / 2``), so that a power cut or kernel crash also
loses only about a second; the fsync (a few milliseconds) runs off the recording thread,
so a slow disk never delays a frame. Chunks carry a CRC of their records. Schemas and
channels are written outside the chunks, ahead of the first chunk that uses them, so a
chunk never depends on a damaged neighbour. On :meth:`McapWriter.close` the summary
(schemas, channels, chunk indexes, metadata index, statistics) and the footer follow, as
in the spec (https://mcap.dev/spec).

**A file that is valid MCAP at every moment.** The spec wants every file to end with a
footer and the closing magic, and the `mcap` library's readers hold to it: its seeking
reader (``make_reader`` on a file) reads the last 37 bytes as the footer, and its streaming
reader raises ``EndOfFile`` where the records stop without one. So the file always ends
with an *open end*: a footer that points at no summary, then the magic. That footer tells
a seeking reader to read the records from the start, and every reader stops at the first
footer it meets. Each chunk (with any new schema and channel records before it) is added
in three writes at fixed offsets: a new open end past the end of the file, then the
chunk between the two ends, and last 9 bytes over the old end's opcode and length, which
make the old end one filler record (an application opcode, which readers skip). Until
that last write, readers stop at the old end, so a kill at any moment leaves magic,
header, whole records and a footer: the file opens as it is in the `mcap` libraries (the
Python one, and the TypeScript one whose stream reader Foxglove falls back to for a file
without a summary) and in rosbags, and gives every chunk written before the kill. Whatever a cut-short
write leaves lies after that first footer, where no reader looks. Linux copies a write
into the page cache page by page and a SIGKILL can stop it only between two pages,
so each open end is placed (with a filler record before the chunk when needed) within one
page, where it is written whole or not at all. A new file is written complete (magic,
header, open end) under a temporary name and then linked to its own, so it never exists
empty. A commit cut short by an exception (Ctrl-C's KeyboardInterrupt) is made again,
whole, by the next call. After a power cut the disk may hold the 9 bytes without the
chunk after them (the kernel writes pages out in any order): the file then ends without a
footer, which :func:`~wigwag.bags.mcap_reader.scan` reads all the same and ``wigwag bag reindex`` closes.

rosbags' own MCAP writer (rosbag2 ``Writer``) cannot do this: its chunk size is fixed at
1 MiB, it never flushes on time, and it writes no CRCs; a session killed after 17 s had
lost its last quarter. Nor can the `mcap` library's ``Writer``: its ``flush()`` closes a
chunk on time, but it writes the footer only in ``finish()``, so a killed file is a prefix
without one. Measured (``benchmarks/bench_mcap.py``): cut at 300 random bytes, its
``make_reader`` opened none of them (wigwag's files open at every moment), its stream
reader gave every whole chunk but then raised; it wrote a session 0.66 to 0.95 times as
fast as this writer (no images: 119,000 against 181,000 messages/s; with JPEG frames:
83,000 against 88,000).
"""

from __future__ import annotations

import logging
import os
import threading
import time
import zlib
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

from wigwag.bags import durable
from wigwag.bags.mcap import (
    CHUNK_HEAD,
    MAGIC,
    MAX_TIME,
    MESSAGE_HEAD,
    RECORD_HEAD,
    STATISTICS_HEAD,
    U16,
    U32,
    U64,
    Channel,
    Op,
    Schema,
    channel_record,
    encode_bytes,
    encode_record,
    encode_string,
    encode_string_map,
    schema_record,
)

if TYPE_CHECKING:
    from typing import Self

__all__ = ["FILLER", "ClosesOnExit", "McapWriter"]

logger = logging.getLogger(__name__)

#: The opcode of wigwag's filler records, which hold nothing: one of the opcodes that the spec
#: leaves to applications (0x80 to 0xFF) and that every reader skips.
FILLER = 0xF0
#: What ends the file between two writes: a footer pointing at no summary, and the closing
#: magic. Readers take the first footer as the end of the file.
_OPEN_END = encode_record(Op.FOOTER, bytes(20)) + MAGIC
#: Written over an open end's opcode and length, these 9 bytes make the whole 37-byte end one
#: filler record, so that the records written after it are read.
_FILLER_HEAD = RECORD_HEAD.pack(FILLER, len(_OPEN_END) - RECORD_HEAD.size)
_SUPERSEDED_END = _FILLER_HEAD + _OPEN_END[RECORD_HEAD.size :]
#: The kernel copies a write into the page cache page by page and a SIGKILL can stop it only
#: between two pages, so bytes within one page are written whole or not at all; every page
#: size is a multiple of 4096.
_PAGE = 4096


def _chunk_index(
    start: int, end: int, at: int, length: int, index_offsets: bytes, indexes_length: int, size: int
) -> bytes:
    """The body of a ChunkIndex record for an uncompressed chunk of ``size`` bytes of records,
    ``length`` bytes long at offset ``at``, holding messages from ``start`` to ``end``."""
    return (
        U64.pack(start)
        + U64.pack(end)
        + U64.pack(at)
        + U64.pack(length)
        + encode_bytes(index_offsets)
        + U64.pack(indexes_length)
        + encode_string("")  # no compression
        + U64.pack(size)  # compressed size
        + U64.pack(size)  # uncompressed size
    )


def _filler(size: int) -> bytes:
    """A filler record of ``size`` bytes (0, or at least 9: a record head)."""
    if not size:
        return b""
    return RECORD_HEAD.pack(FILLER, size - RECORD_HEAD.size) + bytes(size - RECORD_HEAD.size)


def _filler_before(start: int, size: int) -> int:
    """The size of the filler to put before ``size`` bytes of records written at ``start``
    so that the open end after them lies within one page (0 when it does already)."""
    end_in_page = (start + size) % _PAGE
    if end_in_page + len(_OPEN_END) <= _PAGE:
        return 0
    return max(RECORD_HEAD.size, _PAGE - end_in_page)


@dataclass(frozen=True)
class _Commit:
    """Records to add to the file, and the writer's state once they are in.

    ``at`` is where the file's open end starts; ``body`` (a filler, then records) goes right
    after that end and ``end`` (an open end, or at close the footer of the summary) after
    the body. Every write is at a fixed offset, so a commit cut short by an exception (a
    signal's KeyboardInterrupt) is simply made again, whole, by the next call.
    """

    at: int
    body: bytes
    end: bytes
    crc: int
    chunk_index: bytes | None = None
    index_slot: int = 0
    counts: Mapping[int, int] = field(default_factory=dict)
    start_time: int = MAX_TIME
    end_time: int = 0


class ClosesOnExit(ABC):
    """A writer as a context manager: a clean exit closes it, an exception aborts it, so
    that what an error interrupted is left as a killed writer leaves it (readable as far
    as it got, never finished as if it were complete)."""

    @abstractmethod
    def close(self) -> None: ...

    @abstractmethod
    def abort(self) -> None: ...

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


class McapWriter(ClosesOnExit):
    """Write an MCAP file that stays readable up to about ``chunk_seconds`` before a kill.

    ``path`` must not exist. ``profile`` and ``library`` go into the header. ``clock`` (a
    monotonic clock in seconds) only decides when chunks are written out, never what
    they hold. ``background`` starts the thread that writes out a stale chunk and fsyncs
    (see the module docstring); without it, chunks close only on :meth:`write`,
    :meth:`flush` and :meth:`close`, and only close fsyncs. Raises OSError when the file
    cannot be created or written (FileExistsError when ``path`` exists); an error of the
    background thread is raised by the next call. Meant to be fed by one thread (the
    background one shares its lock); a context manager.
    """

    def __init__(
        self,
        path: Path,
        *,
        profile: str = "ros2",
        library: str = "wigwag",
        chunk_seconds: float = 0.5,
        chunk_bytes: int = 1 << 20,
        background: bool = True,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not chunk_seconds > 0 or chunk_bytes <= 0:
            raise ValueError(
                f"chunk_seconds and chunk_bytes must be positive, got {chunk_seconds}, {chunk_bytes}"
            )
        self.path = path
        self.chunk_seconds = chunk_seconds
        self.chunk_bytes = chunk_bytes
        self._clock = clock
        self._lock = threading.Lock()
        start = MAGIC + encode_record(Op.HEADER, encode_string(profile) + encode_string(library))
        self._descriptor = durable.create_exclusive(path, start + _OPEN_END)
        self._open_at = len(start)  # where the open end starts
        self._crc = zlib.crc32(start)  # of the data section so far, for DataEnd
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._loose: list[bytes] = []  # schema and channel records not yet written
        self._counts: dict[int, int] = {}
        self._start_time = MAX_TIME
        self._end_time = 0
        # The chunk's messages (channel, log time, record head, data), joined once when the
        # chunk is written (a growing bytearray would copy itself over and over).
        self._chunk: list[tuple[int, int, bytes, bytes]] = []
        self._chunk_size = 0
        self._chunk_opened: float | None = None
        self._chunk_indexes: list[bytes] = []
        self._pending: _Commit | None = None
        self._unsynced = False
        self._failure: OSError | None = None
        self._closed = False
        self._stopping = threading.Event()
        self._thread: threading.Thread | None = None
        if background:
            self._thread = threading.Thread(target=self._background, name=f"mcap {path.name}", daemon=True)
            self._thread.start()

    def _check(self) -> None:
        if self._closed:
            raise ValueError(f"{self.path}: the MCAP writer is closed")
        if self._failure is not None:
            failure, self._failure = self._failure, None
            raise failure
        self._apply()

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema; returns its id. Written outside any chunk, with the next one."""
        with self._lock:
            self._check()
            schema = Schema(len(self._schemas) + 1, name, encoding, data)
            self._schemas.append(schema)
            self._loose.append(schema_record(schema))
            return schema.id

    def add_channel(
        self, topic: str, *, schema_id: int, message_encoding: str, metadata: Mapping[str, str]
    ) -> int:
        """Register a channel; returns its id. Written outside any chunk, with the next one."""
        with self._lock:
            self._check()
            if not 0 <= schema_id <= len(self._schemas):
                raise ValueError(f"{self.path}: no schema {schema_id}")
            channel = Channel(len(self._channels) + 1, schema_id, topic, message_encoding, dict(metadata))
            self._channels.append(channel)
            self._counts[channel.id] = 0
            self._loose.append(channel_record(channel))
            return channel.id

    def write(
        self,
        channel_id: int,
        log_time: int,
        data: bytes,
        *,
        publish_time: int | None = None,
        sequence: int = 0,
    ) -> None:
        """Add one message to the current chunk, writing the chunk out when it is due."""
        publish_time = log_time if publish_time is None else publish_time
        head = MESSAGE_HEAD.pack(Op.MESSAGE, 22 + len(data), channel_id, sequence, log_time, publish_time)
        with self._lock:
            self._check()
            if channel_id not in self._counts:
                raise ValueError(f"{self.path}: no channel {channel_id}")
            if self._chunk_opened is None:
                self._chunk_opened = self._clock()
            # One append is the whole change, so a KeyboardInterrupt between two lines here
            # cannot leave the chunk half updated; indexes and counts are made from it later.
            self._chunk.append((channel_id, log_time, head, data))
            self._chunk_size += len(head) + len(data)
            if (
                self._chunk_size >= self.chunk_bytes
                or self._clock() - self._chunk_opened >= self.chunk_seconds
            ):
                self._write_chunk()

    def flush(self) -> None:
        """Write the current chunk (and any new schema or channel) out now."""
        with self._lock:
            self._check()
            self._write_chunk()

    def flush_stale(self) -> bool:
        """Write the current chunk out if its first record is ``chunk_seconds`` old; whether it was."""
        with self._lock:
            self._check()
            if self._chunk_opened is None or self._clock() - self._chunk_opened < self.chunk_seconds:
                return False
            self._write_chunk()
            return True

    def _write_chunk(self) -> None:
        if self._chunk or self._loose:
            self._pending = self._chunk_commit()
            self._apply()

    def _chunk_commit(self) -> _Commit:
        """The new schema and channel records, then the chunk and its message indexes."""
        loose = b"".join(self._loose)
        crc = size = 0
        start, end = MAX_TIME, 0
        entries: dict[int, list[bytes]] = {}
        for channel_id, log_time, head, data in self._chunk:
            entries.setdefault(channel_id, []).append(U64.pack(log_time) + U64.pack(size))
            crc = zlib.crc32(data, zlib.crc32(head, crc))
            size += len(head) + len(data)
            start, end = min(start, log_time), max(end, log_time)
        chunk = b""
        indexes = bytearray()
        offsets: list[tuple[int, int]] = []  # channel, its index's place after the chunk
        if self._chunk:
            chunk_head = CHUNK_HEAD.pack(start, end, size, crc) + encode_string("") + U64.pack(size)
            pieces = [RECORD_HEAD.pack(Op.CHUNK, len(chunk_head) + size), chunk_head]
            for _, _, head, data in self._chunk:
                pieces += (head, data)
            chunk = b"".join(pieces)
            for channel_id in sorted(entries):
                offsets.append((channel_id, len(indexes)))
                indexes += encode_record(
                    Op.MESSAGE_INDEX, U16.pack(channel_id) + encode_bytes(b"".join(entries[channel_id]))
                )
        records_at = self._open_at + len(_OPEN_END)
        filler = _filler(_filler_before(records_at, len(loose) + len(chunk) + len(indexes)))
        body = filler + loose + chunk + bytes(indexes)
        commit = _Commit(
            at=self._open_at,
            body=body,
            end=_OPEN_END,
            crc=zlib.crc32(body, zlib.crc32(_SUPERSEDED_END, self._crc)),
            counts=self._counts,
            start_time=self._start_time,
            end_time=self._end_time,
        )
        if not chunk:
            return commit
        chunk_start = records_at + len(filler) + len(loose)
        index_offsets = b"".join(
            U16.pack(channel_id) + U64.pack(chunk_start + len(chunk) + offset)
            for channel_id, offset in offsets
        )
        counts = dict(self._counts)
        for channel_id, rows in entries.items():
            counts[channel_id] += len(rows)
        return replace(
            commit,
            chunk_index=_chunk_index(start, end, chunk_start, len(chunk), index_offsets, len(indexes), size),
            index_slot=len(self._chunk_indexes),
            counts=counts,
            start_time=min(self._start_time, start),
            end_time=max(self._end_time, end),
        )

    def _apply(self) -> None:
        """Make the pending commit: the new open end first, then the body before it, then
        (at close) the real footer, and last the old end made a filler, so that the file
        on disk ends with a footer at every moment and readers stop at the first footer,
        which is the old end until the new records are whole. Then the state to match."""
        commit = self._pending
        if commit is None:
            return
        records_at = commit.at + len(_OPEN_END)
        end_at = records_at + len(commit.body)
        durable.write_at(self._descriptor, _OPEN_END, end_at)
        durable.write_at(self._descriptor, commit.body, records_at)
        if commit.end != _OPEN_END:
            durable.write_at(self._descriptor, commit.end, end_at)
        durable.write_at(self._descriptor, _FILLER_HEAD, commit.at)
        # Each an assignment of the commit's values, so that making it twice does no harm.
        self._open_at = end_at
        self._crc = commit.crc
        self._loose = []
        self._chunk = []
        self._chunk_size = 0
        self._chunk_opened = None
        if commit.chunk_index is not None:
            self._chunk_indexes[commit.index_slot :] = [commit.chunk_index]
        self._counts = dict(commit.counts)
        self._start_time, self._end_time = commit.start_time, commit.end_time
        self._unsynced = True
        self._pending = None

    def _background(self) -> None:
        # Wakes often enough that a stalled recording's chunk is out within 1.5 chunk_seconds
        # (but not more than a hundred times a second, whatever chunk_seconds is).
        while not self._stopping.wait(max(self.chunk_seconds / 2, 0.01)):
            try:
                with self._lock:
                    if self._closed:
                        return
                    self._apply()
                    if (
                        self._chunk_opened is not None
                        and self._clock() - self._chunk_opened >= self.chunk_seconds
                    ):
                        self._write_chunk()
                    unsynced, self._unsynced = self._unsynced, False
                if unsynced:
                    # Outside the lock: the recording thread never waits for the disk.
                    os.fsync(self._descriptor)
            except OSError as err:
                logger.warning("%s: cannot write the recording out: %s", self.path, err)
                self._failure = err
                return

    def _stop_background(self) -> None:
        self._stopping.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()
        self._thread = None

    def close(self, *, metadata: Mapping[str, Mapping[str, str]] | None = None) -> None:
        """Write the last chunk, ``metadata`` (name → string map) records, the summary
        and the footer; fsync and close. Idempotent."""
        self._end(summary=metadata or {})

    def abort(self) -> None:
        """Stop, writing the last chunk but no summary (the file ends as after any chunk)."""
        self._end(summary=None)

    def _end(self, *, summary: Mapping[str, Mapping[str, str]] | None) -> None:
        """Write the last chunk, then (unless ``summary`` is None) the summary with those
        metadata records and the footer; fsync and close the file. Idempotent."""
        if self._closed:
            return
        self._stop_background()
        with self._lock:
            self._closed = True
            try:
                self._apply()
                self._write_chunk()
                if summary is not None:
                    self._pending = self._closing_commit(summary)
                    self._apply()
                os.fsync(self._descriptor)
            finally:
                os.close(self._descriptor)

    def _closing_commit(self, metadata: Mapping[str, Mapping[str, str]]) -> _Commit:
        """Metadata records and DataEnd (the data section's end), the summary (schemas,
        channels, chunk indexes, metadata index, statistics) with its offsets, and the
        footer pointing at them."""
        records = [
            encode_record(Op.METADATA, encode_string(name) + encode_string_map(values))
            for name, values in metadata.items()
        ]

        def indexes(at: int) -> list[bytes]:
            found = []
            for name, record in zip(metadata, records, strict=True):
                found.append(U64.pack(at) + U64.pack(len(record)) + encode_string(name))
                at += len(record)
            return found

        records_at = self._open_at + len(_OPEN_END)
        # Offsets are of fixed width: the lengths do not depend on where things go.
        size = sum(map(len, records)) + RECORD_HEAD.size + 4 + len(self._summary(0, indexes(0))[0])
        filler = _filler(_filler_before(records_at, size))
        data = filler + b"".join(records)
        crc = zlib.crc32(data, zlib.crc32(_SUPERSEDED_END, self._crc))
        data += encode_record(Op.DATA_END, U32.pack(crc))
        summary, footer = self._summary(records_at + len(data), indexes(records_at + len(filler)))
        return _Commit(
            at=self._open_at,
            body=data + summary,
            end=footer,
            crc=crc,
            counts=self._counts,
            start_time=self._start_time,
            end_time=self._end_time,
        )

    def _summary(self, summary_start: int, metadata_indexes: list[bytes]) -> tuple[bytes, bytes]:
        """The summary and its offsets, written at ``summary_start``, and the footer (with
        the closing magic) to follow them."""
        groups: list[tuple[Op, bytes]] = [
            (Op.SCHEMA, b"".join(schema_record(s) for s in self._schemas)),
            (Op.CHANNEL, b"".join(channel_record(c) for c in self._channels)),
            (Op.CHUNK_INDEX, b"".join(encode_record(Op.CHUNK_INDEX, c) for c in self._chunk_indexes)),
            (Op.METADATA_INDEX, b"".join(encode_record(Op.METADATA_INDEX, m) for m in metadata_indexes)),
        ]
        counts = b"".join(U16.pack(k) + U64.pack(v) for k, v in sorted(self._counts.items()))
        statistics = STATISTICS_HEAD.pack(
            sum(self._counts.values()),
            len(self._schemas),
            len(self._channels),
            0,
            len(metadata_indexes),
            len(self._chunk_indexes),
            self._start_time if any(self._counts.values()) else 0,
            self._end_time,
        ) + encode_bytes(counts)
        groups.append((Op.STATISTICS, encode_record(Op.STATISTICS, statistics)))
        summary = bytearray()
        offsets = bytearray()
        for op, data in groups:
            if data:
                offsets += encode_record(
                    Op.SUMMARY_OFFSET,
                    bytes([op]) + U64.pack(summary_start + len(summary)) + U64.pack(len(data)),
                )
                summary += data
        summary_offset_start = summary_start + len(summary)
        summary += offsets
        footer_head = (
            RECORD_HEAD.pack(Op.FOOTER, 20) + U64.pack(summary_start) + U64.pack(summary_offset_start)
        )
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        return bytes(summary), footer_head + U32.pack(crc) + MAGIC
