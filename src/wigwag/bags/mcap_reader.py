"""MCAP files read record by record, so that a file that was never finished, or is
damaged, still gives what it holds.

:func:`scan` walks the records from the start, checking every chunk's CRC and
every record's length against the file, and stops at the first footer, as every reader
does, or where the file stops making sense: a record cut off, or a length that runs past
the end. A file is complete when that footer ends it and a DataEnd record came before (an
open end has none: the recording was not closed). A chunk whose CRC or size
does not match is skipped and reading goes on after it. What it found, and every problem
on the way, is in the returned :class:`Scan`; :func:`messages` then yields the messages of
the channels asked for, walking the file again the same way. Neither raises for damaged
content: only for a file that cannot be opened or is not MCAP at all
(:class:`~wigwag.bags.mcap.McapError`).
"""

from __future__ import annotations

import mmap
import os
import struct
import zlib
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from wigwag.bags.mcap import (
    MAGIC,
    RECORD_HEAD,
    U16,
    U32,
    U64,
    Channel,
    McapError,
    Message,
    Op,
    Schema,
)
from wigwag.user_files import open_user_file

__all__ = ["Scan", "messages", "scan"]


@dataclass
class Scan:
    """What a record-by-record read of one MCAP file found.

    ``complete``: the file ends in a footer and the closing magic, so it was closed.
    ``counts``: messages per channel id that :func:`messages` yields; ``orphans``: messages
    whose channel was never defined (not yielded). ``problems``: each thing that was wrong,
    with its byte offset; ``end``: where reading stopped; ``size``: the file's length.
    """

    path: Path
    size: int
    profile: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)
    orphans: int = 0
    start_time: int | None = None
    end_time: int | None = None
    complete: bool = False
    end: int = 0
    problems: list[str] = field(default_factory=list)

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())


def scan(path: Path) -> Scan:
    """Read ``path`` record by record (see the module docstring). Raises McapError only for
    a file that cannot be read or does not start as MCAP."""
    result: Scan | None = None
    for item in _walk(path):
        if isinstance(item, Scan):
            result = item
    assert result is not None
    return result


def messages(path: Path, channel_ids: Collection[int]) -> Iterator[tuple[Channel, Message]]:
    """The messages of ``channel_ids`` that :func:`scan` counts, in file order (each chunk's
    sorted by log time), with their channel."""
    wanted = set(channel_ids)
    for item in _walk(path, wanted=wanted):
        if isinstance(item, tuple):
            yield item


def _walk(path: Path, *, wanted: set[int] | None = None) -> Iterator[Scan | tuple[Channel, Message]]:
    """One pass over the file: yields the wanted messages as found, then the Scan."""
    try:
        # A pipe or a device as a recording: refused, not waited on (no size limit: a
        # session with images runs to gigabytes, and is mapped, not read).
        with open_user_file(path, what="recording", error=McapError) as file:
            size = os.fstat(file.fileno()).st_size
            if size < len(MAGIC) or file.read(len(MAGIC)) != MAGIC:
                raise McapError(f"{path}: not an MCAP file (it does not start with the MCAP magic)")
            with mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ) as data:
                found = Scan(path, size)
                yield from _Walker(data, found, wanted).run()
    except OSError as err:
        raise McapError(f"{path}: cannot read: {err}") from err
    yield found


class _Walker:
    def __init__(self, data: mmap.mmap, found: Scan, wanted: set[int] | None) -> None:
        self.data = data
        self.found = found
        self.wanted = wanted
        self.header_end = len(MAGIC)

    def problem(self, text: str) -> None:
        self.found.problems.append(text)

    def run(self) -> Iterator[tuple[Channel, Message]]:
        data, found = self.data, self.found
        size = len(data)
        position = len(MAGIC)
        first = True
        data_end = False
        while position < size:
            if size - position < RECORD_HEAD.size:
                self.problem(f"byte {position}: the file ends inside a record header")
                break
            op, length = RECORD_HEAD.unpack_from(data, position)
            start = position + RECORD_HEAD.size
            if length > size - start:
                self.problem(
                    f"byte {position}: a record ({_op_name(op)}) of {length} bytes, "
                    f"but only {size - start} remain: cut off"
                )
                break
            end = start + length
            if first and op != Op.HEADER:
                self.problem(f"byte {position}: no header record")
            first = False
            if op == Op.FOOTER:
                self.footer(data[start:end], position)
                position = min(end + len(MAGIC), size)
                break
            if op == Op.DATA_END:
                data_end = True
                self.check_data(data[start:end], position)
            elif op == Op.HEADER:
                found.profile = _read_header(data[start:end])
                self.header_end = end
            elif op == Op.CHUNK:
                yield from self.chunk(data[start:end], position)
            else:
                yield from self.record(op, data[start:end], position)
            position = end
        else:  # no footer, and no broken record either: the writer stopped between two
            self.problem(f"no footer (the file ends at byte {position}: it was not closed)")
        found.end = position
        if found.complete and not data_end:
            # What McapWriter leaves after every chunk: readable as it is, but not closed.
            found.complete = False
            self.problem(f"no summary (the file ends at byte {position}: it was not closed)")

    def footer(self, body: bytes, position: int) -> None:
        """The first footer ends the file, as in every reader; what follows it is ignored."""
        data, found = self.data, self.found
        end = position + RECORD_HEAD.size + len(body)
        closing = bytes(data[end : end + len(MAGIC)])
        found.complete = closing == MAGIC and end + len(MAGIC) == len(data)
        if closing != MAGIC:
            self.problem(f"byte {position}: a footer not followed by the closing magic")
        elif not found.complete:
            after = len(data) - end - len(MAGIC)
            self.problem(f"byte {end + len(MAGIC)}: {after} bytes after the footer, ignored")
        self.check_summary(body, position)

    def check_data(self, body: bytes, position: int) -> None:
        """The data section's CRC, when the writer gave one: damage outside the chunks."""
        (crc,) = U32.unpack_from(body) if len(body) >= 4 else (0,)
        if not crc:
            return
        with memoryview(self.data) as view:
            whole = zlib.crc32(view[:position])
            # Writers differ on whether the magic and header count; accept either.
            after_header = zlib.crc32(view[self.header_end : position])
        if crc not in (whole, after_header):
            self.problem(
                f"byte {position}: the data section's CRC does not match (damage outside the chunks)"
            )

    def check_summary(self, body: bytes, position: int) -> None:
        """The summary's CRC, when the writer gave one: other tools read the indexes there."""
        if len(body) < 20:
            self.problem(f"byte {position}: a short footer")
            return
        summary_start, _, crc = struct.unpack_from("<QQI", body)
        if not crc:
            return
        if summary_start and not len(MAGIC) <= summary_start <= position:
            self.problem(f"byte {position}: the footer points outside the file")
            return
        computed = 0
        if summary_start:
            with memoryview(self.data) as view:
                computed = zlib.crc32(view[summary_start:position])
        computed = zlib.crc32(RECORD_HEAD.pack(Op.FOOTER, 20) + body[:16], computed)
        if computed != crc:
            self.problem(f"byte {summary_start}: the summary's CRC does not match (its indexes are damaged)")

    def record(self, op: int, body: bytes, position: int) -> Iterator[tuple[Channel, Message]]:
        """A schema, channel or message record (anything else is skipped, as the spec says)."""
        found = self.found
        try:
            if op == Op.SCHEMA:
                schema = _read_schema(body)
                if schema.id:  # id 0 is "no schema", never a record
                    found.schemas[schema.id] = schema
            elif op == Op.CHANNEL:
                channel = _read_channel(body)
                known = found.channels.setdefault(channel.id, channel)
                if known != channel:  # the summary repeats the channels: the first one counts
                    self.problem(f"byte {position}: channel {channel.id} redefined differently; ignored")
            elif op == Op.MESSAGE:
                message = _read_message(body)
                sender = found.channels.get(message.channel_id)
                if sender is None:
                    found.orphans += 1
                    return
                found.counts[sender.id] = found.counts.get(sender.id, 0) + 1
                t = message.log_time
                found.start_time = t if found.start_time is None else min(found.start_time, t)
                found.end_time = t if found.end_time is None else max(found.end_time, t)
                if self.wanted is not None and sender.id in self.wanted:
                    yield sender, message
        except (struct.error, ValueError) as err:  # UnicodeDecodeError is a ValueError
            self.problem(f"byte {position}: a bad {_op_name(op)} record ({err}); skipped")

    def chunk(self, body: bytes, position: int) -> Iterator[tuple[Channel, Message]]:
        try:
            records = _read_chunk(body)
        except (struct.error, ValueError) as err:
            self.problem(f"byte {position}: a damaged chunk ({err}); skipped")
            return
        inner: list[tuple[int, bytes, int]] = []
        at = 0
        while at < len(records):
            if len(records) - at < RECORD_HEAD.size:
                self.problem(f"byte {position}: a chunk ends inside a record; the rest of it skipped")
                break
            op, length = RECORD_HEAD.unpack_from(records, at)
            start = at + RECORD_HEAD.size
            if length > len(records) - start:
                self.problem(f"byte {position}: a record inside a chunk runs past it; the rest skipped")
                break
            inner.append((op, records[start : start + length], at))
            at = start + length
        pending: list[tuple[int, int, tuple[Channel, Message]]] = []
        for op, record, offset in inner:
            for item in self.record(op, record, position):
                pending.append((item[1].log_time, offset, item))
        pending.sort(key=lambda p: (p[0], p[1]))
        for _, _, item in pending:
            yield item


def _op_name(op: int) -> str:
    try:
        return Op(op).name.lower().replace("_", " ")
    except ValueError:
        return f"unknown (opcode {op:#04x})"


class _Fields:
    """Reads the fields of one record body, raising ValueError past its end."""

    def __init__(self, body: bytes) -> None:
        self.body = body
        self.at = 0

    def take(self, size: int) -> bytes:
        if size > len(self.body) - self.at:
            raise ValueError(f"a field of {size} bytes runs past the record")
        value = self.body[self.at : self.at + size]
        self.at += size
        return value

    def u16(self) -> int:
        return int(U16.unpack(self.take(2))[0])

    def u32(self) -> int:
        return int(U32.unpack(self.take(4))[0])

    def u64(self) -> int:
        return int(U64.unpack(self.take(8))[0])

    def sized(self) -> bytes:
        return self.take(self.u32())

    def sized_u64(self) -> bytes:
        return self.take(self.u64())

    def string(self) -> str:
        return self.sized().decode()

    def string_map(self) -> dict[str, str]:
        inner = _Fields(self.sized())
        values = {}
        while inner.at < len(inner.body):
            key = inner.string()
            values[key] = inner.string()
        return values

    def rest(self) -> bytes:
        value = self.body[self.at :]
        self.at = len(self.body)
        return value


def _read_header(body: bytes) -> str:
    try:
        return _Fields(body).string()
    except ValueError:
        return ""


def _read_schema(body: bytes) -> Schema:
    fields = _Fields(body)
    return Schema(fields.u16(), fields.string(), fields.string(), fields.sized())


def _read_channel(body: bytes) -> Channel:
    fields = _Fields(body)
    return Channel(fields.u16(), fields.u16(), fields.string(), fields.string(), fields.string_map())


def _read_message(body: bytes) -> Message:
    fields = _Fields(body)
    channel, sequence, log_time, publish_time = fields.u16(), fields.u32(), fields.u64(), fields.u64()
    return Message(channel, log_time, publish_time, sequence, fields.rest())


def _read_chunk(body: bytes) -> bytes:
    """The records of a chunk, checked against its size and CRC; ValueError when damaged."""
    fields = _Fields(body)
    fields.take(16)  # start and end time: the messages' own times are what counts
    size, crc = fields.u64(), fields.u32()
    compression = fields.string()
    compressed = fields.sized_u64()
    records = _decompress(compressed, compression, size)
    if len(records) != size:
        raise ValueError(f"{len(records)} bytes of records, {size} announced")
    if crc and zlib.crc32(records) != crc:
        raise ValueError("CRC mismatch")
    return records


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    if compression == "":
        return data
    # Other writers' chunks (ros2 bag compresses with zstd or lz4): rosbags has the codecs.
    try:
        from rosbags.rosbag2.storage_mcap import decompress
    except ImportError as err:
        raise ValueError(f"{compression} compression cannot be read here: {err}") from err
    try:
        return bytes(decompress(data, compression, size, 0))
    except Exception as err:  # each codec has its own errors for corrupt input
        raise ValueError(f"cannot decompress ({compression}): {err}") from err
