"""Replaying a recorded session as a wigwag source: :class:`BagSource`, the ``SOURCES``
entry for a bag folder or ``.mcap`` file (the bag itself is read by :mod:`wigwag.bags`)."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from wigwag.bags.bagdir import open_bag
from wigwag.bags.reader import BAD_MESSAGE, Session, read_session
from wigwag.bags.schema import COMPRESSED_IMAGE, deserialize
from wigwag.errors import SourceError
from wigwag.sources.base import SourceBase
from wigwag.types import Frame

__all__ = ["BagSource"]

logger = logging.getLogger(__name__)


class BagSource(SourceBase):
    """A wigwag source replaying the skeletons of a recorded session (:func:`read_session`).

    ``path`` is the bag, or a :class:`Session` already read from one (so that a caller
    that read it first does not read it twice). Frames carry the recorded skeletons (so
    the pass-through estimator applies) at the recorded times, which replays a session to
    the same commands at the same times; with ``fps`` they are re-timed to
    ``position / fps`` instead. ``fps`` (the attribute) is the given rate, else the median
    recorded one. With ``images`` the recorded JPEG frames are decoded into ``Frame.image``
    (BGR); frames recorded without one have None.
    """

    keypoints = True

    def __init__(
        self,
        path: str | Path | Session,
        *,
        fps: float | None = None,
        images: bool = False,
        namespace: str | None = None,
    ) -> None:
        if fps is not None and not fps > 0:
            raise SourceError(f"{path}: fps must be positive, got {fps}")
        self.session = path if isinstance(path, Session) else read_session(path, namespace=namespace)
        self.name = str(self.session.path)
        self.frame_count = len(self.session.frames)
        self._rate = fps
        self.fps: float | None = fps or self._recorded_fps()
        self._next = 0
        self._images: Iterator[tuple[Path, str, int, bytes]] | None = None
        self._pending: tuple[Path, str, int, bytes] | None = None
        if images and self.session.images == 0:
            logger.info("%s: no images were recorded; frames carry skeletons only", self.name)
        elif images:
            topic = f"{self.session.namespace.rstrip('/')}/image/compressed"
            self._images = open_bag(self.session.path).messages({topic})

    def _recorded_fps(self) -> float | None:
        times = np.array([f.t for f in self.session.frames])
        steps = np.diff(times)
        steps = steps[steps > 0]
        return float(1.0 / np.median(steps)) if len(steps) else None

    def _image_at(self, stamp_ns: int) -> np.ndarray | None:
        """The recorded image stamped ``stamp_ns``: both streams run in time order, so merge."""
        if self._images is None:
            return None
        try:
            while self._pending is None or self._pending[2] < stamp_ns:
                self._pending = next(self._images)
        except StopIteration:
            self._images = None
            return None
        file, _, stamp, raw = self._pending
        if stamp != stamp_ns:
            return None
        try:
            data = np.asarray(deserialize(raw, COMPRESSED_IMAGE).data, dtype=np.uint8)
        except BAD_MESSAGE as err:
            raise SourceError(f"{file}: bad image at {stamp_ns} ns: {err}") from err
        try:
            image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        except cv2.error:  # past OpenCV's decoding limits (wigwag.image_limits)
            raise SourceError(f"{file}: the image at {stamp_ns} ns is larger than the image limits") from None
        if image is None:
            raise SourceError(f"{file}: the image at {stamp_ns} ns is not a decodable JPEG")
        return np.asarray(image)

    def read(self) -> Frame | None:
        frames = self.session.frames
        if self._next >= len(frames):
            return None
        position = self._next
        self._next += 1
        recorded = frames[position]
        t = recorded.t if self._rate is None else position / self._rate
        return Frame(
            t=t,
            index=recorded.index,
            image=self._image_at(recorded.stamp_ns),
            skeletons=recorded.skeletons,
            source=self.name,
        )

    def close(self) -> None:
        self._next = len(self.session.frames)
        self._images = None
