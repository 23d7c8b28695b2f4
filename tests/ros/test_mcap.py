"""The MCAP writer keeps what is written on disk within a moment; the scanner reads
whatever a file still holds, however it was cut or damaged."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from wigwag.ros.mcap import McapError, McapWriter, messages, scan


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
