"""Video files and cameras, read through OpenCV."""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import cv2
import numpy as np

from wigwag.errors import SourceError
from wigwag.sources.base import SourceBase, fit_image
from wigwag.types import Frame

__all__ = ["CameraSource", "VideoFileSource"]

logger = logging.getLogger(__name__)


def _sane_fps(value: float) -> bool:
    # Broken containers report 0, NaN or absurd rates such as 90000 (the time base).
    return math.isfinite(value) and 0.0 < value <= 1000.0


class _CaptureSource(SourceBase):
    """What a video file and a camera share: an OpenCV capture read one frame at a time,
    each fitted to ``image_size``, released on ``close`` or when a read fails.

    Subclasses open the capture and say how one image is grabbed (``_grab``, None to end
    the stream, having logged why) and when a frame is (``_time``, called after the grab).
    """

    def __init__(
        self, name: str, capture: cv2.VideoCapture, image_size: tuple[int, int] | None, *, cannot_open: str
    ) -> None:
        """Keep ``capture``; release it and raise SourceError(``cannot_open``) when it did not open."""
        self.name = name
        self._image_size = image_size
        self._index = 0
        self._capture: cv2.VideoCapture | None = capture
        if not capture.isOpened():
            self.close()
            raise SourceError(cannot_open)

    def _grab(self, capture: cv2.VideoCapture) -> np.ndarray | None:
        raise NotImplementedError

    def _time(self) -> float:
        raise NotImplementedError

    def read(self) -> Frame | None:
        if self._capture is None:
            return None
        image = self._grab(self._capture)
        if image is None:
            self.close()
            return None
        frame = Frame(
            t=self._time(),
            index=self._index,
            image=fit_image(image, self._image_size),
            source=self.name,
        )
        self._index += 1
        return frame

    def close(self) -> None:
        if self._capture is not None:
            self._capture.release()
            self._capture = None


class VideoFileSource(_CaptureSource):
    """Frames of a video file; t = index / fps.

    ``fps`` overrides the container's rate (for files whose header is wrong). Opening
    decodes the first frame, so an unreadable or truncated file fails here with a
    :class:`SourceError`; a frame that fails to decode later ends the stream with a warning.
    """

    def __init__(
        self, path: Path, *, fps: float | None = None, image_size: tuple[int, int] | None = None
    ) -> None:
        capture = cv2.VideoCapture(str(path))
        super().__init__(
            str(path),
            capture,
            image_size,
            cannot_open=f"{path}: cannot open as a video (corrupt, truncated or unsupported format)",
        )
        ok, first = capture.read()
        if not ok or first is None:
            self.close()
            raise SourceError(f"{path}: video opened but its first frame cannot be decoded")
        self._pending: np.ndarray | None = first
        container_fps = float(capture.get(cv2.CAP_PROP_FPS))
        if fps is None and not _sane_fps(container_fps):
            self.close()
            raise SourceError(f"{path}: video reports no usable frame rate ({container_fps}); pass fps")
        self._rate = fps or container_fps
        self.fps: float | None = self._rate
        self._frame_count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        self.frame_count = self._frame_count if self._frame_count > 0 else None

    def _grab(self, capture: cv2.VideoCapture) -> np.ndarray | None:
        image, self._pending = self._pending, None
        if image is not None:
            return image
        try:
            ok, image = capture.read()
        except cv2.error as err:
            ok, image = False, None
            logger.debug("%s: %s", self.name, err)
        if not ok or image is None:
            if self._index < self._frame_count:
                logger.warning(
                    "%s: frame %d of %d failed to decode; ending the stream",
                    self.name,
                    self._index,
                    self._frame_count,
                )
            return None
        return image

    def _time(self) -> float:
        return self._index / self._rate


class CameraSource(_CaptureSource):
    """A live camera by OpenCV index; t = seconds since opening (time.monotonic).

    ``fps`` and ``image_size`` are requests to the driver; frames are resized to
    ``image_size`` when the camera delivers another size. A failed grab (camera
    unplugged) ends the stream with a warning.
    """

    live = True
    newest_only = True

    def __init__(
        self, index: int, *, fps: float | None = None, image_size: tuple[int, int] | None = None
    ) -> None:
        capture = cv2.VideoCapture(index)
        super().__init__(
            f"camera:{index}",
            capture,
            image_size,
            cannot_open=f"camera {index}: cannot be opened (no such device, or it is busy)",
        )
        if image_size is not None:
            capture.set(cv2.CAP_PROP_FRAME_WIDTH, image_size[0])
            capture.set(cv2.CAP_PROP_FRAME_HEIGHT, image_size[1])
        if fps is not None:
            capture.set(cv2.CAP_PROP_FPS, fps)
        reported = float(capture.get(cv2.CAP_PROP_FPS))
        self.fps: float | None = reported if _sane_fps(reported) else fps
        # The one place wigwag reads the wall clock: a live camera has no media clock.
        self._t0 = time.monotonic()

    def _grab(self, capture: cv2.VideoCapture) -> np.ndarray | None:
        ok, image = capture.read()
        if not ok or image is None:
            logger.warning("%s: grab failed after %d frames; ending the stream", self.name, self._index)
            return None
        return image

    def _time(self) -> float:
        return time.monotonic() - self._t0
