"""GIFs: damaged or hostile ones are read with every frame within the sizes MediaPipe takes,
or refused with a SourceError naming the file, before a frame is decoded.

MediaPipe's OpenCV aborts the whole process (SIGABRT, an assertion in ``remap``) on an
image with a side of 32767 pixels or more, which a GIF of a few hundred bytes can hold:
its logical screen, or any one frame's rectangle, which Pillow grows the image to fit.
The input is a short clip of a real video (``../shared/data``'s thumbs-up, three frames
made small) when it is there, else three plain frames.
"""

from __future__ import annotations

import io
import logging
import random
import struct
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from tests.conftest import SHARED_DATA
from tests.fuzzing import FUZZ_CASES, Case, byte_mutations, fuzz_file, fuzz_special_files
from wigwag.estimators import create_estimator
from wigwag.image_files import MAX_IMAGE_FILE_BYTES, MAX_IMAGE_SIDE, gif_frame_rectangles
from wigwag.sources import GifSource
from wigwag.types import Frame

VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
#: Values written into the size fields: nothing, the limit and one past it, OpenCV's limit
#: and one past it, the largest a GIF can say.
SIZES = (0, 1, MAX_IMAGE_SIDE, MAX_IMAGE_SIDE + 1, 32767, 32768, 65535)


def _frames() -> list[Image.Image]:
    capture = cv2.VideoCapture(str(VIDEO))
    images = []
    while len(images) < 3:
        ok, bgr = capture.read()
        if not ok:
            break
        images.append(Image.fromarray(cv2.resize(bgr, (64, 36))[..., ::-1].copy()))
    capture.release()
    if len(images) < 3:
        images = [Image.new("RGB", (64, 36), (60 * i, 120, 200 - 60 * i)) for i in range(3)]
    return images


def _clip() -> bytes:
    frames = _frames()
    out = io.BytesIO()
    frames[0].save(out, format="GIF", save_all=True, append_images=frames[1:], duration=100, loop=0)
    return out.getvalue()


def _frame_block(image: Image.Image) -> bytes:
    """One frame as a GIF image block with its own colour table, taken from a GIF of it alone."""
    out = io.BytesIO()
    image.save(out, format="GIF")
    data = out.getvalue()
    bits = data[10] & 0x07
    table = data[13 : 13 + 3 * 2 ** (bits + 1)]
    at = 13 + len(table)
    while data[at] == 0x21:  # extensions before the frame
        at = _after_sub_blocks(data, at + 2)
    end = _after_sub_blocks(data, at + 11)
    return b"," + data[at + 1 : at + 9] + bytes([0x80 | bits]) + table + data[at + 10 : end]


def _after_sub_blocks(data: bytes, at: int) -> int:
    while data[at]:
        at += data[at] + 1
    return at + 1


def _gif(screen: tuple[int, int], images: list[Image.Image]) -> bytes:
    """A GIF of ``images``, each at (0, 0), on a logical screen of ``screen``: the frames
    may be larger than the screen, as Pillow's writer never makes them."""
    blocks = [b"!\xf9\x04\x00\x0a\x00\x00\x00" + _frame_block(image) for image in images]
    return b"GIF89a" + struct.pack("<2H", *screen) + b"\x00\x00\x00" + b"".join(blocks) + b";"


def _descriptors(data: bytes) -> list[int]:
    """Where each image descriptor starts."""
    at = 13 + (3 * 2 ** ((data[10] & 0x07) + 1) if data[10] & 0x80 else 0)
    found = []
    while at < len(data) and data[at] in (0x21, 0x2C):
        if data[at] == 0x21:
            at = _after_sub_blocks(data, at + 2)
            continue
        found.append(at)
        flags = data[at + 9]
        at += 10 + (3 * 2 ** ((flags & 0x07) + 1) if flags & 0x80 else 0)
        at = _after_sub_blocks(data, at + 1)
    return found


def gif_mutations(data: bytes, *, seed: int, count: int) -> Iterator[Case]:
    """Copies of a GIF with one size or position field (the screen's, or a frame's left,
    top, width or height) set to one of :data:`SIZES`, the same for a seed."""
    rng = random.Random(seed)
    fields = [("screen width", 6), ("screen height", 8)] + [
        (f"frame {i} {name}", at + offset)
        for i, at in enumerate(_descriptors(data))
        for name, offset in (("left", 1), ("top", 3), ("width", 5), ("height", 7))
    ]
    for index in range(count):
        name, at = rng.choice(fields)
        value = rng.choice(SIZES)
        yield Case(f"#{index}: {name} = {value}", data[:at] + struct.pack("<H", value) + data[at + 2 :])


def _read_all(path: Path) -> None:
    with GifSource(path) as source:
        for frame in source:
            assert frame.image is not None
            height, width = frame.image.shape[:2]
            assert max(width, height) <= MAX_IMAGE_SIDE, f"frame {frame.index} is {width} x {height}"


@pytest.mark.realdata
def test_the_frame_scan_finds_every_frame_of_a_clip_and_one_beyond_its_screen(tmp_path: Path) -> None:
    path = tmp_path / "clip.gif"
    path.write_bytes(_clip())
    assert list(gif_frame_rectangles(path)) == [(64, 36)] * 3
    path.write_bytes(_gif((64, 36), [Image.new("RGB", (64, 36)), Image.new("RGB", (300, 20))]))
    assert list(gif_frame_rectangles(path)) == [(64, 36), (300, 20)]


@pytest.mark.realdata
@pytest.mark.parametrize("kind", ["bytes", "size fields"])
def test_a_damaged_gif_is_read_within_the_limits_or_refused_naming_it(kind: str, tmp_path: Path) -> None:
    data = _clip()
    (tmp_path / "clip.gif").write_bytes(data)
    _read_all(tmp_path / "clip.gif")  # the undamaged clip reads
    if kind == "bytes":
        cases = byte_mutations(data, seed=15)
    else:
        cases = gif_mutations(data, seed=15, count=FUZZ_CASES)
    outcomes = fuzz_file(cases, _read_all, folder=tmp_path, name="clip.gif")
    assert sum(outcomes.values()) == FUZZ_CASES
    assert outcomes["refused"] > 0 and outcomes["accepted"] > 0, outcomes


def test_a_fifo_a_device_or_an_oversized_file_as_a_gif_is_refused_unread(tmp_path: Path) -> None:
    outcomes = fuzz_special_files(_read_all, folder=tmp_path, name="clip.gif", limit=MAX_IMAGE_FILE_BYTES)
    assert outcomes["refused"] == 3


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "shape",
    [((32768, 2), [(32768, 2)]), ((64, 36), [(64, 36), (32768, 36)])],
    ids=["its logical screen", "its second frame"],
)
def test_a_gif_wider_than_opencv_takes_is_refused_before_mediapipe_aborts_the_process(
    shape: tuple[tuple[int, int], list[tuple[int, int]]], tmp_path: Path
) -> None:
    screen, sizes = shape
    path = tmp_path / "wide.gif"
    path.write_bytes(_gif(screen, [Image.new("RGB", size, (200, 120, 10)) for size in sizes]))
    command = [sys.executable, "-m", "wigwag", "run", "--source", str(path), "--robot", "log"]

    done = subprocess.run(command, capture_output=True, text=True, timeout=120)

    said = " ".join(done.stderr.split())
    assert done.returncode == 2, done.stderr  # was -6 / 134: SIGABRT inside OpenCV's remap
    assert "wide.gif" in said and f"longer than the limit of {MAX_IMAGE_SIDE} pixels" in said, said


def test_a_frame_with_a_side_past_the_limit_never_reaches_mediapipe_and_is_skipped(
    caplog: pytest.LogCaptureFixture,
) -> None:
    # A video or camera frame may be that wide too; MediaPipe would abort at 32767. The
    # frame is skipped with a warning and the run goes on (it ended the run before).
    estimator = create_estimator("pose")
    wide = Frame(t=0.0, index=7, image=np.zeros((2, MAX_IMAGE_SIDE + 1, 3), np.uint8), source="wide.mp4")
    try:
        with caplog.at_level(logging.WARNING):
            assert estimator.estimate(wide) == []
        said = caplog.text
        assert "wide.mp4 frame 7:" in said and f"limit of {MAX_IMAGE_SIDE} pixels" in said, said
        assert "skipping it" in said
        assert estimator.estimate(Frame(t=0.1, index=8, image=np.zeros((36, 64, 3), np.uint8))) == []
    finally:
        estimator.close()
