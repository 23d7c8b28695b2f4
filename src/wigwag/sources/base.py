"""The ``Source`` protocol and :func:`open_source`, which picks a source from a spec string.

Every source yields :class:`~wigwag.types.Frame` objects whose ``t`` comes from the media
clock (frame index / fps, or the GIF's own frame durations), so a file replays to the same
timestamps every time. Only a live camera reads the wall clock.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import TracebackType
from typing import Protocol, TypeVar, runtime_checkable

import cv2
import numpy as np

from wigwag.errors import SourceError
from wigwag.types import Frame

__all__ = [
    "IMAGE_SUFFIXES",
    "VIDEO_SUFFIXES",
    "PacedSource",
    "Source",
    "SourceBase",
    "fit_image",
    "open_source",
    "parse_image_size",
]

logger = logging.getLogger(__name__)

VIDEO_SUFFIXES = frozenset({".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv", ".flv"})
IMAGE_SUFFIXES = frozenset({".jpg", ".jpeg", ".png", ".bmp"})

_S = TypeVar("_S", bound="SourceBase")


@runtime_checkable
class Source(Protocol):
    """Anything that yields frames: ``read()`` until it returns None, then ``close()``.

    ``fps`` is the nominal frame rate, or None when the source has none (a GIF's frames
    carry their own durations). ``live`` says frames arrive in real time (a camera, a
    paced file), which is when a stalled pipeline must stop a robot itself; ``keypoints``
    that frames carry skeletons already (OpenPose JSON, a bag, the synthetic operator), so
    no pose model is needed. Sources are context managers and iterables of frames.
    """

    name: str
    fps: float | None
    live: bool
    keypoints: bool

    def read(self) -> Frame | None: ...

    def close(self) -> None: ...

    def __enter__(self) -> Source: ...

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None: ...

    def __iter__(self) -> Iterator[Frame]: ...


class SourceBase:
    """Context-manager and iterator plumbing shared by the concrete sources."""

    name: str
    fps: float | None
    live: bool = False
    keypoints: bool = False

    def read(self) -> Frame | None:
        raise NotImplementedError

    def close(self) -> None:
        """Release the underlying file or device; reading afterwards returns None."""

    def __enter__(self: _S) -> _S:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def __iter__(self) -> Iterator[Frame]:
        while (frame := self.read()) is not None:
            yield frame


class PacedSource(SourceBase):
    """Plays a recorded source at its own speed, as a camera would deliver it.

    Each frame is handed out once as much wall time has passed since the first frame as
    media time has; a frame already late is handed out at once. Frame times stay the media
    times, so the decisions are those of an unpaced run; only when they are made changes.
    For driving a real robot from a recording (``wigwag run --realtime``).
    """

    live = True

    def __init__(
        self,
        source: Source,
        *,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.name = source.name
        self.fps = source.fps
        self.keypoints = source.keypoints
        #: The source being paced.
        self.source = source
        self._clock = clock
        self._sleep = sleep
        self._origin: tuple[float, float] | None = None  # (wall, media) time of the first frame

    def read(self) -> Frame | None:
        frame = self.source.read()
        if frame is None:
            return None
        if self._origin is None:
            self._origin = (self._clock(), frame.t)
        else:
            wall0, media0 = self._origin
            delay = (frame.t - media0) - (self._clock() - wall0)
            if delay > 0:
                self._sleep(delay)
        return frame

    def close(self) -> None:
        self.source.close()


def parse_image_size(text: str | None) -> tuple[int, int] | None:
    """``"1280x720"`` as (1280, 720); None stays None. Raises SourceError for anything else."""
    if text is None:
        return None
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise SourceError(f"--image-size must look like 1280x720, got {text!r}") from None
    return width, height


def fit_image(image: np.ndarray, image_size: tuple[int, int] | None) -> np.ndarray:
    """``image`` resized to ``image_size`` (width, height) when one is asked for and differs."""
    if image_size is None or (image.shape[1], image.shape[0]) == tuple(image_size):
        return image
    return np.asarray(cv2.resize(image, tuple(image_size), interpolation=cv2.INTER_AREA))


def open_source(spec: str, *, fps: float | None = None, image_size: tuple[int, int] | None = None) -> Source:
    """Open the source ``spec`` names.

    - an integer (``"0"``): that camera, through OpenCV; ``fps`` and ``image_size`` are
      requested from the driver and t is seconds since opening;
    - a video file (``.mp4``, ``.avi``, ``.mov``, ``.mkv``, ``.webm``, …; other suffixes
      are tried as video too): t = index / fps, ``fps`` overriding the container's rate;
    - a ``.gif``: t from the GIF's frame durations (``fps``, default 10, where a frame has none);
    - a folder holding ``*_keypoints.json``: OpenPose ``--write_json`` output (frames
      carry skeletons, no image; ``image_size`` is the size the keypoints were measured
      in, guessed when not given; ``fps`` default 30);
    - a folder of images (or one image file): sorted by name, t = index / fps (default 10);
    - a wigwag session bag (``--record``: a rosbag2 folder, or its ``.mcap``): the recorded
      skeletons at the recorded times (``fps`` re-times them).

    Images are BGR uint8, resized to ``image_size`` (width, height) when it is given.
    Raises :class:`~wigwag.errors.SourceError` naming the path when it cannot be opened.
    """
    # Imported here because the concrete sources build on SourceBase from this module.
    from wigwag.sources.images import GifSource, ImageFolderSource
    from wigwag.sources.openpose import OpenPoseSource
    from wigwag.sources.video import CameraSource, VideoFileSource

    if fps is not None and not fps > 0:
        raise SourceError(f"{spec}: fps must be positive, got {fps}")
    if spec.strip().isdigit():
        return CameraSource(int(spec), fps=fps, image_size=image_size)
    path = Path(spec).expanduser()
    if not path.exists():
        raise SourceError(f"{path}: no such file or directory")
    from wigwag.ros.bag import BagSource, is_bag

    if is_bag(path):
        return BagSource(path, fps=fps)
    if path.is_dir():
        if any(path.glob("*_keypoints.json")):
            return OpenPoseSource(path, fps=fps or 30.0, image_size=image_size)
        images = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not images:
            raise SourceError(
                f"{path}: folder holds no images ({', '.join(sorted(IMAGE_SUFFIXES))}) "
                "and no OpenPose *_keypoints.json files"
            )
        return ImageFolderSource(images, name=str(path), fps=fps or 10.0, image_size=image_size)
    suffix = path.suffix.lower()
    if suffix == ".gif":
        return GifSource(path, fps=fps or 10.0, image_size=image_size)
    if suffix in IMAGE_SUFFIXES:
        return ImageFolderSource([path], name=str(path), fps=fps or 10.0, image_size=image_size)
    if suffix not in VIDEO_SUFFIXES:
        logger.info("%s: unknown suffix %r, trying it as a video", path, suffix)
    return VideoFileSource(path, fps=fps, image_size=image_size)
