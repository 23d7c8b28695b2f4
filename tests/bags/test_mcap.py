"""The MCAP writer keeps what is written on disk within a moment; the scanner reads
whatever a file still holds, however it was cut or damaged."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from wigwag.bags import durable
from wigwag.bags.mcap import McapError
from wigwag.bags.mcap_reader import messages, scan
from wigwag.bags.mcap_writer import McapWriter


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _writer(path: Path, clock: FakeClock | None = None, **options: object) -> tuple[McapWriter, int]:
    writer = McapWriter(path, background=False, clock=clock or FakeClock(), **options)  # type: ignore[arg-type]
    schema = writer.add_schema("std_msgs/msg/String", "ros2msg", b"string data")
    channel = writer.add_channel("/chatter", schema_id=schema, message_encoding="cdr", metadata={"a": "b"})
    return writer, channel


def _on_disk(path: Path) -> list[bytes]:
    """What a reader sees of ``path`` now, as after a SIGKILL of the writing process."""
    found = scan(path)
    return [message.data for _, message in messages(path, list(found.channels))]


def test_a_chunk_goes_to_disk_once_its_first_message_is_chunk_seconds_old(tmp_path: Path) -> None:
    clock = FakeClock()
    path = tmp_path / "x.mcap"
    writer, channel = _writer(path, clock, chunk_seconds=0.5)
    writer.write(channel, 0, b"first")
    clock.now = 0.4
    writer.write(channel, 1, b"second")
    assert _on_disk(path) == []
    clock.now = 0.5
    writer.write(channel, 2, b"third")
    assert _on_disk(path) == [b"first", b"second", b"third"]
    writer.close()


def test_a_full_chunk_goes_to_disk_whatever_its_age(tmp_path: Path) -> None:
    path = tmp_path / "x.mcap"
    writer, channel = _writer(path, chunk_bytes=1000)
    for i in range(10):
        writer.write(channel, i, bytes(200))
    assert len(_on_disk(path)) >= 8
    writer.close()


def test_a_stalled_chunk_is_written_out_without_another_message(tmp_path: Path) -> None:
    clock = FakeClock()
    path = tmp_path / "stalled.mcap"
    writer, channel = _writer(path, clock, chunk_seconds=0.5)
    writer.write(channel, 0, b"last before the stall")
    assert not writer.flush_stale()
    clock.now = 0.6
    assert writer.flush_stale()
    assert _on_disk(path) == [b"last before the stall"]
    writer.close()


def test_the_background_thread_writes_a_stalled_recording_out_by_itself(tmp_path: Path) -> None:
    path = tmp_path / "thread.mcap"
    writer = McapWriter(path, chunk_seconds=0.05)
    channel = writer.add_channel("/chatter", schema_id=0, message_encoding="cdr", metadata={})
    writer.write(channel, 0, b"alone")
    deadline = time.monotonic() + 5
    while not _on_disk(path) and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _on_disk(path) == [b"alone"]
    writer.close()
    assert scan(path).complete


def test_a_closed_file_is_complete_and_rosbags_reads_it(tmp_path: Path) -> None:
    pytest.importorskip("rosbags", reason="rosbags is not installed")
    from rosbags.rosbag2 import Reader

    path = tmp_path / "closed.mcap"
    with McapWriter(path, background=False) as writer:
        schema = writer.add_schema("std_msgs/msg/String", "ros2msg", b"string data")
        channel = writer.add_channel("/a", schema_id=schema, message_encoding="cdr", metadata={})
        for i in range(5):
            writer.write(channel, 10 * i, b"\x00\x01\x00\x00\x02\x00\x00\x00x\x00")
            writer.flush()
    found = scan(path)
    assert found.complete and not found.problems and found.counts == {channel: 5}
    with Reader(path) as reader:
        assert reader.message_count == 5 and [c.topic for c in reader.connections] == ["/a"]
        assert [stamp for _, stamp, _ in reader.messages()] == [0, 10, 20, 30, 40]


def _three_chunks(path: Path) -> list[int]:
    """Three chunks of two messages; returns where each chunk's payload starts."""
    writer, channel = _writer(path)
    for chunk in range(3):
        writer.write(channel, 2 * chunk, f"chunk {chunk} a".encode())
        writer.write(channel, 2 * chunk + 1, f"chunk {chunk} b".encode())
        writer.flush()
    writer.close()
    data = path.read_bytes()
    return [data.index(f"chunk {chunk} a".encode()) for chunk in range(3)]


def test_a_chunk_with_a_bad_crc_is_skipped_and_reading_goes_on(tmp_path: Path) -> None:
    path = tmp_path / "flipped.mcap"
    starts = _three_chunks(path)
    data = bytearray(path.read_bytes())
    data[starts[1]] ^= 0x01
    path.write_bytes(bytes(data))
    assert _on_disk(path) == [b"chunk 0 a", b"chunk 0 b", b"chunk 2 a", b"chunk 2 b"]
    assert any("CRC mismatch" in problem for problem in scan(path).problems)


@pytest.mark.slow
def test_a_file_cut_at_any_byte_gives_every_chunk_before_the_cut(tmp_path: Path) -> None:
    whole = tmp_path / "whole.mcap"
    _three_chunks(whole)
    data = whole.read_bytes()
    ends = [data.index(f"chunk {chunk} b".encode()) + len(b"chunk 0 b") for chunk in range(3)]
    cut = tmp_path / "cut.mcap"
    for length in range(8, len(data)):
        cut.write_bytes(data[:length])
        found = scan(cut)
        expected = 2 * sum(end <= length for end in ends)
        assert found.message_count == expected, length
        assert not found.complete and found.problems, length


@pytest.mark.parametrize("content", [b"", b"\x89MCA", b"not an mcap file at all"])
def test_a_file_that_is_not_mcap_is_an_error_naming_it(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "junk.mcap"
    path.write_bytes(content)
    with pytest.raises(McapError, match=r"junk\.mcap: not an MCAP file"):
        scan(path)


# --- What the independent `mcap` library reads of a file cut at any moment ----------------

Read = list[tuple[str, int, bytes]]


def _read_with_mcap(path: Path) -> Read:
    """The messages of ``path`` as the `mcap` package's readers give them: the seeking
    reader (``make_reader`` on a file, as Foxglove's tools and most scripts use it) for
    messages and summary, the non-seeking one in log-time order, and the raw stream with
    every CRC checked. Each must read without an error, and they must agree."""
    from mcap.reader import NonSeekingReader, make_reader
    from mcap.records import Message as McapMessage
    from mcap.stream_reader import StreamReader

    with path.open("rb") as file:
        seeking = [(c.topic, m.log_time, m.data) for _, c, m in make_reader(file).iter_messages()]
    with path.open("rb") as file:
        make_reader(file).get_summary()
    with path.open("rb") as file:
        streamed = [(c.topic, m.log_time, m.data) for _, c, m in NonSeekingReader(file).iter_messages()]
    with path.open("rb") as file:
        raw = [r for r in StreamReader(file, validate_crcs=True).records if isinstance(r, McapMessage)]
    assert streamed == seeking and len(raw) == len(seeking)
    return seeking


def _logged_writes(monkeypatch: pytest.MonkeyPatch) -> list[tuple[int, bytes]]:
    """Every write the writer makes from now on, as (offset, bytes), in order (each still made)."""
    made: list[tuple[int, bytes]] = []
    real = durable.write_at

    def logged(descriptor: int, data: bytes, offset: int) -> None:
        made.append((offset, bytes(data)))
        real(descriptor, data, offset)

    monkeypatch.setattr(durable, "write_at", logged)
    return made


def _cut_states(writes: list[tuple[int, bytes]], page: int = 4096) -> Iterator[tuple[int, bytes]]:
    """The file as a SIGKILL could leave it during ``writes``: after any number of them,
    and inside any one after any number of its pages (the kernel copies a write page by
    page and checks for a kill between pages). Yields (writes completed, content)."""
    content = bytearray()
    for number, (offset, data) in enumerate(writes):
        cuts = [offset + len(data)]
        cuts[:0] = range((offset // page + 1) * page, offset + len(data), page)
        for cut in cuts:
            state = bytearray(content)
            piece = data[: cut - offset]
            state[len(state) : offset + len(piece)] = bytes(max(0, offset + len(piece) - len(state)))
            state[offset : offset + len(piece)] = piece
            yield number + (cut == offset + len(data)), bytes(state)
        content[len(content) : offset + len(data)] = bytes(max(0, offset + len(data) - len(content)))
        content[offset : offset + len(data)] = data


def test_a_file_still_being_written_reads_in_the_mcap_library_as_a_killed_one_would(tmp_path: Path) -> None:
    path = tmp_path / "open.mcap"
    writer, channel = _writer(path)
    assert _read_with_mcap(path) == []
    writer.write(channel, 5, b"written out")
    writer.flush()
    writer.write(channel, 6, b"still in memory")
    assert _read_with_mcap(path) == [("/chatter", 5, b"written out")]
    writer.close()
    assert _read_with_mcap(path) == [("/chatter", 5, b"written out"), ("/chatter", 6, b"still in memory")]


def test_a_file_killed_inside_any_write_reads_in_the_mcap_library_with_every_message_written(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    made = _logged_writes(monkeypatch)
    path = tmp_path / "live.mcap"
    writer, first = _writer(path)
    written: Read = []
    committed = {len(made): 0}  # writes made → messages whole on disk once they are done
    for chunk in range(7):
        if chunk == 3:  # a topic that appears mid-recording
            writer.add_channel("/late", schema_id=1, message_encoding="cdr", metadata={})
        for i in range(3):
            channel, topic = (2, "/late") if chunk >= 3 and i == 2 else (first, "/chatter")
            data = bytes([chunk, i]) * (700 + 97 * chunk)  # chunks across page boundaries
            writer.write(channel, 10 * chunk + i, data)
            written.append((topic, 10 * chunk + i, data))
        writer.flush()
        committed[len(made)] = len(written)
    writer.close()
    assert len(made) > 7 * 3, "each chunk in three writes or more"

    cut = tmp_path / "cut.mcap"
    states = 0
    for done, content in _cut_states(made):
        cut.write_bytes(content)
        whole = max(n for writes, n in committed.items() if writes <= done)
        assert _read_with_mcap(cut) == written[:whole], (done, len(content))
        states += 1
    assert states > len(made), "some writes were cut inside"
    from mcap.reader import make_reader

    with path.open("rb") as file:
        summary = make_reader(file).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(written) and len(summary.chunk_indexes) == 7


def test_a_chunk_cut_short_by_ctrl_c_is_written_whole_by_the_next_call(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = durable.write_at
    calls = 0

    def interrupted(descriptor: int, data: bytes, offset: int) -> None:
        nonlocal calls
        calls += 1
        if calls == 2:  # the second write of the first chunk: its records
            raise KeyboardInterrupt
        real(descriptor, data, offset)

    path = tmp_path / "x.mcap"
    writer, channel = _writer(path)
    monkeypatch.setattr(durable, "write_at", interrupted)
    writer.write(channel, 0, b"before")
    with pytest.raises(KeyboardInterrupt):
        writer.flush()
    writer.write(channel, 1, b"after")
    writer.close()
    assert _read_with_mcap(path) == [("/chatter", 0, b"before"), ("/chatter", 1, b"after")]
    found = scan(path)
    assert found.complete and not found.problems
