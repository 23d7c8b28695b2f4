"""Image folders and animated GIFs."""

from __future__ import annotations

import logging
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from wigwag.errors import SourceError
from wigwag.image_files import checked_size, read_image
from wigwag.sources.base import SourceBase, fit_image
from wigwag.types import Frame

__all__ = ["GifSource", "ImageFolderSource"]

logger = logging.getLogger(__name__)


class ImageFolderSource(SourceBase):
    """The given image files in order; t = position / fps.

    An image that cannot be decoded, or whose header declares more than
    :data:`~wigwag.image_files.MAX_IMAGE_PIXELS` pixels (checked before decoding), is
    skipped with a warning; its position still counts, so t stays tied to the file it
    belongs to. The images are taken as unrelated photos (``stills``): ``wigwag run``
    reads each on its own, without tracking.
    """

    stills = True

    def __init__(
        self,
        paths: Sequence[Path],
        *,
        name: str,
        fps: float = 10.0,
        image_size: tuple[int, int] | None = None,
    ) -> None:
        self.name = name
        self.fps: float | None = fps
        self._rate = fps
        self._paths = list(paths)
        self.frame_count = len(self._paths)
        self._image_size = image_size
        self._next = 0

    def read(self) -> Frame | None:
        while self._next < len(self._paths):
            index = self._next
            path = self._paths[index]
            self._next += 1
            try:
                image = read_image(path, cv2.IMREAD_COLOR)
            except ValueError as err:
                logger.warning("%s: %s; skipping it", path, err)
                continue
            return Frame(
                t=index / self._rate, index=index, image=fit_image(image, self._image_size), source=self.name
            )
        return None

    def close(self) -> None:
        self._next = len(self._paths)


class GifSource(SourceBase):
    """Frames of an animated GIF; t is the sum of the durations of the frames before.

    A frame without a duration (or with 0, which browsers also replace) lasts 1 / fps.
    A GIF whose header declares frames of more than
    :data:`~wigwag.image_files.MAX_IMAGE_PIXELS` pixels is refused before any is decoded.
    """

    def __init__(self, path: Path, *, fps: float = 10.0, image_size: tuple[int, int] | None = None) -> None:
        import imageio.v3 as iio

        self.name = str(path)
        self.fps: float | None = None
        self._default_duration = 1.0 / fps
        self._image_size = image_size
        self._index = 0
        self._t = 0.0
        try:
            checked_size(path)
        except ValueError as err:
            raise SourceError(f"{path}: cannot open as a GIF: {err}") from err
        try:
            self._file: Any = iio.imopen(path, "r", plugin="pillow")
            self._frames: Iterator[np.ndarray] | None = iter(self._file.iter(mode="RGB"))
        except Exception as err:  # imageio and Pillow raise many unrelated types here
            raise SourceError(f"{path}: cannot open as a GIF: {err}") from err

    def read(self) -> Frame | None:
        if self._frames is None:
            return None
        try:
            rgb = next(self._frames)
            duration_ms = float(self._file.metadata(index=self._index).get("duration") or 0.0)
        except StopIteration:
            self.close()
            return None
        except Exception as err:  # a damaged frame mid-file: end like a video does
            logger.warning(
                "%s: frame %d failed to decode (%s); ending the stream", self.name, self._index, err
            )
            self.close()
            return None
        image = fit_image(np.ascontiguousarray(rgb[..., ::-1]), self._image_size)
        frame = Frame(t=self._t, index=self._index, image=image, source=self.name)
        self._t += duration_ms / 1000.0 if duration_ms > 0 else self._default_duration
        self._index += 1
        return frame

    def close(self) -> None:
        if self._frames is not None:
            self._frames = None
            self._file.close()
