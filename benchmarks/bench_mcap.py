"""wigwag's MCAP writer against the `mcap` library's: write speed, and what a kill leaves.

Records one session of the synthetic operator (30 fps, the bag recorder's topics; with
``--images`` its JPEG frames too), then writes its messages again, in order, through:

- ``wigwag``: :class:`wigwag.bags.mcap_writer.McapWriter`, as the recorder uses it (a chunk every
  0.5 s of session time or 1 MiB; no compression);
- ``library``: ``mcap.writer.Writer`` with the same chunks (``flush()`` every 0.5 s of
  session time, ``chunk_size`` 1 MiB, no compression), which is what bounding a kill's loss
  needs;
- ``library_default``: ``mcap.writer.Writer`` as it comes (1 MiB zstd chunks, no timed
  flush), for reference.

Session time stands in for the clock, so both writers cut the same chunks, and each run
ends with an fsync. The figure is the median of ``--repeats`` runs, in messages per second,
and the ratio library / wigwag.

**A kill.** The library writes its file front to back and its footer only in ``finish()``,
so what a SIGKILL leaves is a prefix of the finished file. The file written by ``library``
is cut at ``--cuts`` seeded random byte offsets, and each cut is read by the library's
seeking reader (``make_reader(...).iter_messages()``), its stream reader (``StreamReader``,
no summary; records up to its first error) and :func:`wigwag.bags.mcap_reader.scan`, and repaired
by :func:`wigwag.bags.bagdir.reindex`; each is counted against the messages of the chunks
wholly before the cut. Last, one byte inside its middle chunk is changed, and the same
readers count what they still give. Prints JSON.

    .venv/bin/python benchmarks/bench_mcap.py [--repeats 5] [--cuts 200] [--images] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from wigwag.app import build_pipeline
from wigwag.bags import BagRecorder
from wigwag.bags.bagdir import reindex
from wigwag.bags.mcap import McapError, Schema
from wigwag.bags.mcap_reader import messages, scan
from wigwag.bags.mcap_writer import McapWriter
from wigwag.sources.synthetic import SyntheticOperator

CHUNK_SECONDS = 0.5
CHUNK_BYTES = 1 << 20
#: A session's message: (channel id, log time in ns, data).
Recorded = tuple[int, int, bytes]


class Session:
    """The schemas, channels and messages of one recorded session."""

    def __init__(self, path: Path) -> None:
        found = scan(path)
        self.schemas: list[Schema] = list(found.schemas.values())
        self.channels = list(found.channels.values())
        self.messages: list[Recorded] = [
            (c.id, m.log_time, m.data) for c, m in messages(path, found.channels)
        ]
        self.messages.sort(key=lambda message: message[1])
        self.bytes = sum(len(data) for _, _, data in self.messages)


def record_session(folder: Path, *, images: bool) -> Session:
    path = folder / "session.mcap"
    recorder = BagRecorder(path, images=images)
    build_pipeline(SyntheticOperator(fps=30.0), gestures="marshalling", robot="sim", taps=[recorder]).run()
    return Session(path)


def write_wigwag(session: Session, path: Path) -> None:
    now = [0.0]
    writer = McapWriter(path, background=False, clock=lambda: now[0])
    schema_ids = {s.id: writer.add_schema(s.name, s.encoding, s.data) for s in session.schemas}
    channel_ids = {
        c.id: writer.add_channel(
            c.topic,
            schema_id=schema_ids.get(c.schema_id, 0),
            message_encoding=c.message_encoding,
            metadata=c.metadata,
        )
        for c in session.channels
    }
    for channel, log_time, data in session.messages:
        now[0] = log_time / 1e9
        writer.write(channel_ids[channel], log_time, data)
    writer.close()


def write_library(session: Session, path: Path, *, timed: bool) -> None:
    from mcap.writer import CompressionType, Writer

    with path.open("wb") as file:
        compression = CompressionType.NONE if timed else CompressionType.ZSTD
        writer = Writer(file, chunk_size=CHUNK_BYTES, compression=compression)
        writer.start(profile="ros2", library="wigwag")
        schema_ids = {s.id: writer.register_schema(s.name, s.encoding, s.data) for s in session.schemas}
        channel_ids = {
            c.id: writer.register_channel(
                c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
            )
            for c in session.channels
        }
        opened: int | None = None
        for channel, log_time, data in session.messages:
            if timed and opened is not None and log_time - opened >= CHUNK_SECONDS * 1e9:
                writer.flush()  # ends the chunk and hands it to the OS, as wigwag's writer does
                opened = None
            opened = log_time if opened is None else opened
            writer.add_message(channel_ids[channel], log_time, data, log_time)
        writer.finish()
        file.flush()
        os.fsync(file.fileno())


def median_rate(
    write: Callable[[Session, Path], None], session: Session, folder: Path, repeats: int
) -> float:
    """Messages per second, the median of ``repeats`` runs."""
    rates = []
    for run in range(repeats):
        path = folder / f"out{run}.mcap"
        started = time.perf_counter()
        write(session, path)
        rates.append(len(session.messages) / (time.perf_counter() - started))
        path.unlink()
    return statistics.median(rates)


def chunk_ends(path: Path) -> list[tuple[int, int]]:
    """(end offset of each chunk's message indexes, messages up to and with that chunk)."""
    from mcap.records import Chunk, MessageIndex
    from mcap.stream_reader import StreamReader

    ends: list[tuple[int, int]] = []
    total = 0
    with path.open("rb") as file:
        reader = StreamReader(file, emit_chunks=True)
        for record in reader.records:
            if isinstance(record, Chunk):
                total += _chunk_messages(record)
                ends.append((file.tell(), total))
            elif isinstance(record, MessageIndex) and ends:
                ends[-1] = (file.tell(), total)
    return ends


def _chunk_messages(chunk: Any) -> int:
    from mcap.records import Message
    from mcap.stream_reader import breakup_chunk

    return sum(isinstance(record, Message) for record in breakup_chunk(chunk))


def read_cut(cut: Path) -> dict[str, int | None]:
    """Messages each reader gets from ``cut`` (None: it raised before giving any)."""
    from mcap.reader import make_reader
    from mcap.records import Message
    from mcap.stream_reader import StreamReader

    counts: dict[str, int | None] = {}
    with cut.open("rb") as file:
        try:
            counts["seeking"] = sum(1 for _ in make_reader(file).iter_messages())
        except Exception:  # any failure of the library's reader is the finding
            counts["seeking"] = None
    with cut.open("rb") as file:
        got = 0
        try:
            for record in StreamReader(file, validate_crcs=True).records:
                got += isinstance(record, Message)
        except Exception:  # the stream reader stops at the cut by raising
            pass
        counts["stream"] = got
    try:
        counts["scan"] = scan(cut).message_count
    except McapError:
        counts["scan"] = None
    return counts


def cut_file(source: Path, folder: Path, cuts: int, seed: int) -> dict[str, Any]:
    """Cut ``source`` at ``cuts`` random offsets; how many cuts each reader read in full."""
    data = source.read_bytes()
    ends = chunk_ends(source)
    rng = random.Random(seed)
    tally = {"seeking_opens": 0, "stream_all": 0, "scan_all": 0, "reindex_all": 0}
    for number in range(cuts):
        offset = rng.randrange(8, len(data))
        expected = max((count for end, count in ends if end <= offset), default=0)
        cut = folder / f"cut{number}.mcap"
        cut.write_bytes(data[:offset])
        counts = read_cut(cut)
        tally["seeking_opens"] += counts["seeking"] is not None
        tally["stream_all"] += (counts["stream"] or 0) >= expected
        tally["scan_all"] += (counts["scan"] or 0) >= expected
        try:
            repaired = reindex(cut)
            tally["reindex_all"] += (
                repaired.messages >= expected and read_cut(cut)["seeking"] == repaired.messages
            )
        except Exception:  # a failed repair counts as not repaired
            pass
        cut.unlink()
    return {"cuts": cuts, **tally}


def damaged_chunk(source: Path, folder: Path) -> dict[str, Any]:
    """One byte changed inside the middle chunk of ``source``: what each reader still gives,
    of the messages outside that chunk."""
    ends = chunk_ends(source)
    middle = len(ends) // 2
    start = ends[middle - 1][0] if middle else 8
    lost = ends[middle][1] - (ends[middle - 1][1] if middle else 0)
    data = bytearray(source.read_bytes())
    data[(start + ends[middle][0]) // 2] ^= 0xFF
    damaged = folder / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    counts = read_cut(damaged)
    damaged.unlink()
    return {"messages_outside_the_chunk": ends[-1][1] - lost, **counts}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cuts", type=int, default=200)
    parser.add_argument("--images", action="store_true", help="record the JPEG frames too")
    parser.add_argument("--json", type=Path, help="also write the result here")
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="bench_mcap_"))
    try:
        session = record_session(folder, images=args.images)
        rates = {
            "wigwag": median_rate(write_wigwag, session, folder, args.repeats),
            "library": median_rate(
                lambda s, p: write_library(s, p, timed=True), session, folder, args.repeats
            ),
            "library_default": median_rate(
                lambda s, p: write_library(s, p, timed=False), session, folder, args.repeats
            ),
        }
        library_file = folder / "library.mcap"
        write_library(session, library_file, timed=True)
        result = {
            "messages": len(session.messages),
            "message_bytes": session.bytes,
            "images": args.images,
            "messages_per_second": {name: round(rate) for name, rate in rates.items()},
            "ratio_library_to_wigwag": round(rates["library"] / rates["wigwag"], 3),
            "library_file_cut": cut_file(library_file, folder, args.cuts, seed=25),
            "library_file_one_damaged_chunk": damaged_chunk(library_file, folder),
        }
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    text = json.dumps(result, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")


if __name__ == "__main__":
    main()
