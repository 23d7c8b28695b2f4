"""The size limits of an image wigwag decodes, and OpenCV's own decoder held to them.

:mod:`wigwag.image_files` checks an image's size from its header (with Pillow) before
OpenCV decodes it. OpenCV has limits of its own, checked by ``imread`` and ``imdecode``
from what its decoder reads (a 1,048,576-pixel side and a gigapixel by default), which it
takes from the environment once, when ``cv2`` is loaded (``OPENCV_IO_MAX_IMAGE_WIDTH``,
``OPENCV_IO_MAX_IMAGE_HEIGHT``, ``OPENCV_IO_MAX_IMAGE_PIXELS``). Importing ``wigwag`` sets
them to wigwag's limits (or keeps smaller ones already set), so that an image whose header
Pillow reads one way and OpenCV another is still refused, with an exception
(``cv2.error``) rather than decoded, even in a recording (``imdecode``). This module
imports nothing heavy: it must run before ``cv2`` is loaded.
"""

from __future__ import annotations

import os
import sys

__all__ = ["MAX_IMAGE_PIXELS", "MAX_IMAGE_SIDE", "OPENCV_LIMITS", "limit_opencv_decoding"]

#: Largest image decoded, in pixels: an 8K frame (7680 x 4320) fits, with room to spare.
MAX_IMAGE_PIXELS = 40_000_000
#: Longest side of an image decoded, in pixels: twice an 8K frame's width, and half the
#: 32767 at which OpenCV's ``remap`` inside MediaPipe aborts the process.
MAX_IMAGE_SIDE = 16_384

#: OpenCV's environment variables for its decoders' limits, and wigwag's value for each.
OPENCV_LIMITS = {
    "OPENCV_IO_MAX_IMAGE_WIDTH": MAX_IMAGE_SIDE,
    "OPENCV_IO_MAX_IMAGE_HEIGHT": MAX_IMAGE_SIDE,
    "OPENCV_IO_MAX_IMAGE_PIXELS": MAX_IMAGE_PIXELS,
}


def limit_opencv_decoding() -> bool:
    """Set :data:`OPENCV_LIMITS` in the environment, keeping a smaller value already set;
    True when ``cv2`` is not loaded yet (so that it reads them), False when it is (they
    then apply to child processes only, and wigwag's header checks alone to this one)."""
    for name, limit in OPENCV_LIMITS.items():
        current = os.environ.get(name, "")
        if not (current.isdigit() and 0 < int(current) <= limit):
            os.environ[name] = str(limit)
    return "cv2" not in sys.modules
