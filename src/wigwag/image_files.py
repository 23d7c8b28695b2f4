"""Image files decoded only once their header says they are of a sensible size.

A PNG of a few hundred bytes can declare 60000 x 60000 pixels, which OpenCV would try to
allocate (gigabytes) before finding the data missing. The header is read first, with
Pillow (which reads no pixel data to get the size), and an image larger than the limit
is refused before anything is decoded. OpenCV also allocates whatever length a PNG chunk
declares (one flipped bit made a 104-byte file cost 2 GB), so a PNG's chunks must fit in
its file before OpenCV sees it.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path

import cv2
import numpy as np

__all__ = ["MAX_IMAGE_PIXELS", "checked_size", "read_image"]

#: Largest image decoded, in pixels: an 8K frame (7680 x 4320) fits, with room to spare.
MAX_IMAGE_PIXELS = 40_000_000


def checked_size(path: Path, *, max_pixels: int = MAX_IMAGE_PIXELS) -> tuple[int, int]:
    """(width, height) from the file's header, without decoding it.

    Raises ValueError saying why when the header cannot be read or declares more than
    ``max_pixels`` pixels (the message gives the size and the limit).
    """
    # Pillow is imported here, not with the module: a run on a video or a camera opens no
    # image file and need not load it.
    from PIL import Image

    try:
        with warnings.catch_warnings():
            # Pillow warns above its own, larger, limit; ours is checked below.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(path) as image:
                width, height = image.size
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
    if width * height > max_pixels:
        raise ValueError(
            f"image of {width} x {height} = {width * height} pixels is larger than the limit of "
            f"{max_pixels} pixels"
        )
    return int(width), int(height)


def read_image(
    path: Path, flags: int = cv2.IMREAD_COLOR, *, max_pixels: int = MAX_IMAGE_PIXELS
) -> np.ndarray:
    """Decode ``path`` with OpenCV (``flags`` as for ``cv2.imread``) when its header gives
    at most ``max_pixels``; raises ValueError saying why not (too large, with the limit;
    unreadable header; a damaged PNG; undecodable data)."""
    checked_size(path, max_pixels=max_pixels)
    _check_png_chunks(path)
    pixels = cv2.imread(str(path), flags)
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
