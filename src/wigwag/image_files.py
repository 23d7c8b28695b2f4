"""Image files decoded only once their header says they are of a sensible size.

A PNG of a few hundred bytes can declare 60000 x 60000 pixels, which OpenCV would try to
allocate (gigabytes) before finding the data missing. The header is read first, with
Pillow (which reads no pixel data to get the size), and an image larger than the limit
is refused before anything is decoded. OpenCV also allocates whatever length a PNG chunk
declares (one flipped bit made a 104-byte file cost 2 GB), so a PNG's chunks must fit in
its file before OpenCV sees it.

A side is limited as well as the area: a 32768 x 2 image has few pixels, but MediaPipe's
OpenCV aborts the whole process on an image with a side of 32767 pixels or more (an
assertion in ``remap``, which no ``except`` can catch). A GIF gives the size of its
logical screen in its header and then each frame's own rectangle, which may reach beyond
the screen (Pillow then enlarges the image), so every frame's rectangle is read from the
file, without decoding anything, before the first frame is decoded. A path that is no
regular file (a pipe, a device) or is larger than :data:`MAX_IMAGE_FILE_BYTES` is refused
before it is opened.
"""

from __future__ import annotations

import io
import os
import re
import struct
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import cv2
import numpy as np

from wigwag.image_limits import MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE
from wigwag.user_files import file_problem

__all__ = [
    "MAX_IMAGE_FILE_BYTES",
    "MAX_IMAGE_PIXELS",
    "MAX_IMAGE_SIDE",
    "check_image_shape",
    "checked_size",
    "gif_frame_rectangles",
    "read_image",
]

#: Largest image or GIF file opened, in bytes (an 8K PNG stored uncompressed is 100 MB).
MAX_IMAGE_FILE_BYTES = 1024**3


def check_image_shape(width: int, height: int, *, max_pixels: int = MAX_IMAGE_PIXELS) -> None:
    """Raise ValueError, giving the size and the limit, when a ``width`` x ``height`` image
    has a side longer than :data:`MAX_IMAGE_SIDE` or more than ``max_pixels`` pixels."""
    if max(width, height) > MAX_IMAGE_SIDE:
        raise ValueError(
            f"image of {width} x {height} pixels has a side longer than the limit of {MAX_IMAGE_SIDE} pixels"
        )
    if width * height > max_pixels:
        raise ValueError(
            f"image of {width} x {height} = {width * height} pixels is larger than the limit of "
            f"{max_pixels} pixels"
        )


def checked_size(path: Path, *, max_pixels: int = MAX_IMAGE_PIXELS) -> tuple[int, int]:
    """(width, height) from the file's header, without decoding it; for a GIF, every
    frame's rectangle is checked too (see :func:`gif_frame_rectangles`).

    Raises ValueError saying why when the path is no regular file or is larger than
    :data:`MAX_IMAGE_FILE_BYTES`, when the header cannot be read, or when it (or a GIF
    frame) declares a side longer than :data:`MAX_IMAGE_SIDE` or more than ``max_pixels``
    pixels (the message gives the size and the limit).
    """
    # Pillow is imported here, not with the module: a run on a video or a camera opens no
    # image file and need not load it.
    from PIL import Image

    problem = file_problem(path, max_bytes=MAX_IMAGE_FILE_BYTES)
    if problem is not None:
        raise ValueError(problem)
    try:
        with warnings.catch_warnings():
            # Pillow warns above its own, larger, limit; ours is checked below.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as image:
                width, height = image.size
                kind = image.format
    except Image.DecompressionBombError as err:
        found = re.search(r"\((\d+) pixels\)", str(err))
        declared = f"{found.group(1)} pixels" if found else "more pixels than Pillow opens"
        raise ValueError(
            f"its header declares {declared}, more than the limit of {max_pixels} pixels"
        ) from err
    except FileNotFoundError as err:
        raise ValueError("no such file") from err
    except Exception as err:  # Pillow raises many types for damaged or unknown headers
        raise ValueError(f"cannot read its image header ({type(err).__name__})") from err
    check_image_shape(width, height, max_pixels=max_pixels)
    if kind == "GIF":
        for index, (right, bottom) in enumerate(gif_frame_rectangles(path)):
            # Pillow grows the image to hold a frame that reaches beyond the screen.
            try:
                check_image_shape(max(width, right), max(height, bottom), max_pixels=max_pixels)
            except ValueError as err:
                raise ValueError(f"GIF frame {index}: {err}") from None
    return int(width), int(height)


def gif_frame_rectangles(path: Path) -> Iterator[tuple[int, int]]:
    """(right, bottom) edge of every frame of a GIF, in file order, from its image
    descriptors (each frame's left, top, width and height), read without decoding a pixel.

    Stops quietly where the file stops making sense (the decoder then ends the stream)."""
    with path.open("rb", buffering=1 << 16) as reader:  # buffered: the seeks are short
        head = reader.read(13)
        if len(head) < 13 or head[:6] not in (b"GIF87a", b"GIF89a"):
            return
        packed = head[10]
        if packed & 0x80:  # a global colour table follows
            reader.seek(3 * 2 ** ((packed & 0x07) + 1), io.SEEK_CUR)
        while True:
            introducer = reader.read(1)
            if introducer == b"!":  # an extension: its label, then data sub-blocks
                reader.read(1)
            elif introducer == b",":  # an image descriptor: one frame
                descriptor = reader.read(9)
                if len(descriptor) < 9:
                    return
                left, top, width, height = struct.unpack("<4H", descriptor[:8])
                yield left + width, top + height
                if descriptor[8] & 0x80:  # a local colour table
                    reader.seek(3 * 2 ** ((descriptor[8] & 0x07) + 1), io.SEEK_CUR)
                reader.read(1)  # the LZW minimum code size, before the data sub-blocks
            else:  # the trailer (;), the file's end, or damage
                return
            if not _skip_sub_blocks(reader):
                return


def _skip_sub_blocks(reader: BinaryIO) -> bool:
    """Skip data sub-blocks up to their terminator; False when the file ends first."""
    while True:
        size = reader.read(1)
        if not size:
            return False
        if size == b"\x00":
            return True
        reader.seek(size[0], io.SEEK_CUR)


def read_image(
    path: Path, flags: int = cv2.IMREAD_COLOR, *, max_pixels: int = MAX_IMAGE_PIXELS
) -> np.ndarray:
    """Decode ``path`` with OpenCV (``flags`` as for ``cv2.imread``) when its header gives
    at most ``max_pixels``; raises ValueError saying why not (too large, with the limit;
    unreadable header; a damaged PNG; undecodable data)."""
    checked_size(path, max_pixels=max_pixels)
    _check_png_chunks(path)
    try:
        pixels = cv2.imread(str(path), flags)
    except cv2.error:  # OpenCV's own limits (wigwag.image_limits), past Pillow's reading
        raise ValueError("OpenCV's decoder finds it larger than the image limits") from None
    if pixels is None:
        raise ValueError("cannot decode the image")
    return np.asarray(pixels)


_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _check_png_chunks(path: Path) -> None:
    """Raise ValueError when ``path`` is a PNG one of whose chunks runs past the file's end
    (a damaged length field); other files pass unread."""
    with path.open("rb") as handle:
        if handle.read(len(_PNG_SIGNATURE)) != _PNG_SIGNATURE:
            return
        size = os.fstat(handle.fileno()).st_size
        offset = len(_PNG_SIGNATURE)
        while offset < size:
            head = handle.read(8)
            if len(head) < 8:
                raise ValueError("damaged PNG: it ends inside a chunk header")
            length = int.from_bytes(head[:4], "big")
            offset += 12 + length  # length, type, data, CRC
            if offset > size:
                kind = head[4:].decode("latin-1")
                raise ValueError(
                    f"damaged PNG: its {kind!r} chunk declares {length} bytes, more than the file holds"
                )
            if head[4:] == b"IEND":
                return
            handle.seek(offset)
