"""Writing video files that play anywhere: H.264 in MP4, through PyAV.

:class:`VideoSink` is the one video writer of wigwag: ``run --save``, the demo's
``demo.mp4`` and the simulator's animations (:func:`wigwag.robots.sim_render.write_frames`) all
write through it. It encodes H.264 (``libx264``, pixel format ``yuv420p``) into an MP4 whose
index (``moov``) comes first, so browsers, phones, chat apps and slide software play the
file, and a browser starts playing it before it has the whole file. OpenCV's own writer
cannot do that: its pip wheel has no H.264 encoder, only MPEG-4 Part 2 (``mp4v``), which
browsers refuse. Without PyAV (``pip install av``) the sink falls back to ``mp4v`` and logs
a warning saying so.
"""

from __future__ import annotations

import logging
import math
import os
from fractions import Fraction
from types import ModuleType, TracebackType
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt

from wigwag.errors import WigwagError
from wigwag.output_paths import prepare_output

__all__ = ["VideoSink", "as_bgr"]

log = logging.getLogger(__name__)

Image = npt.NDArray[np.uint8]

#: libx264's speed/size trade-off. On the demo ``ultrafast`` costs about 1.5 ms of CPU a
#: frame (OpenCV's mp4v 1.3, ``veryfast`` 4) and still gives a third smaller files than mp4v
#: at a higher PSNR; ``veryfast`` files are a quarter of ``ultrafast``'s but would add a
#: quarter to the demo's CPU time.
PRESET = "ultrafast"
#: Constant quality (lower is better, 23 is libx264's default): overlays and text stay sharp.
CRF = 23


def as_bgr(image: Image, what: str) -> Image:
    """A new contiguous 3-channel uint8 copy of ``image`` (grey and BGRA are converted).

    Raises ValueError, naming ``what``, for other types and shapes."""
    if image.dtype != np.uint8 or image.size == 0:
        raise ValueError(f"{what} must be a non-empty uint8 image, got {image.dtype} {image.shape}")
    if image.ndim == 2:
        return np.asarray(cv2.cvtColor(image, cv2.COLOR_GRAY2BGR), dtype=np.uint8)
    if image.ndim == 3 and image.shape[2] == 4:
        return np.asarray(cv2.cvtColor(image, cv2.COLOR_BGRA2BGR), dtype=np.uint8)
    if image.ndim == 3 and image.shape[2] == 3:
        return np.ascontiguousarray(image).copy()
    raise ValueError(f"{what} must be (H, W), (H, W, 3) or (H, W, 4), got {image.shape}")


def _pyav() -> ModuleType | None:
    """PyAV when it is installed and has the libx264 encoder (its wheels do), else None."""
    try:
        import av
    except ImportError:
        log.warning(
            "PyAV is not installed: writing MPEG-4 Part 2 (mp4v) video, which browsers do not play; "
            "pip install av for H.264"
        )
        return None
    try:
        av.codec.Codec("libx264", "w")
    except av.codec.codec.UnknownCodecError:
        log.warning(
            "this PyAV (%s) has no libx264 encoder: writing MPEG-4 Part 2 (mp4v) video, which browsers "
            "do not play; pip install --force-reinstall av for a wheel with H.264",
            av.__version__,
        )
        return None
    return av


class VideoSink:
    """Writes BGR frames to an MP4 file: H.264 (yuv420p) through PyAV, else OpenCV's mp4v.

    The folder is created and the path checked when the sink is made (:func:`prepare_output`),
    so an unwritable path fails before any frame is processed; the file itself opens on the
    first :meth:`write` and takes that frame's size. Later frames of another size are resized
    to it. H.264 in yuv420p needs an even width and height: an odd size is padded by one
    row or column (a copy of the last), so the file can be one pixel wider or taller than the
    frames. The file is always an MP4 container whatever the suffix (use ``.mp4``). ``fps``
    is the frame rate written into the file: pass the source's own.

    Use as a context manager or call :meth:`close`, without which the file is unreadable.
    Raises :class:`WigwagError` when the file cannot be written.
    """

    def __init__(
        self, path: str | os.PathLike[str], *, fps: float = 30.0, preset: str = PRESET, crf: int = CRF
    ) -> None:
        if not (math.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number, got {fps}")
        self.path = prepare_output(path, what="video")
        if self.path.suffix.lower() not in {".mp4", ".m4v", ".mov"}:
            log.warning("%s: writing an MP4 file whatever the suffix; name it .mp4", self.path)
        self.fps = fps
        self.frames_written = 0
        self._av = _pyav()
        #: The codec the file gets: ``h264``, or ``mp4v`` without PyAV.
        self.codec = "h264" if self._av is not None else "mp4v"
        self._options = {"preset": preset, "crf": str(crf)}
        self._container: Any = None  # av.container.OutputContainer
        self._stream: Any = None  # av.video.stream.VideoStream
        self._cv_writer: cv2.VideoWriter | None = None
        self._size: tuple[int, int] | None = None  # (width, height) of the frames
        self._closed = False

    def write(self, image: Image) -> None:
        """Append one frame (BGR, grey or BGRA uint8)."""
        if self._closed:
            raise WigwagError(f"video {self.path} is already closed")
        frame = as_bgr(image, "frame")
        size = (frame.shape[1], frame.shape[0])
        if self._size is None:
            self._open(size)
        elif size != self._size:
            frame = np.asarray(cv2.resize(frame, self._size, interpolation=cv2.INTER_AREA), dtype=np.uint8)
        if self._cv_writer is not None:
            self._cv_writer.write(frame)
        else:
            self._encode(_even(frame))
        self.frames_written += 1

    def _open(self, size: tuple[int, int]) -> None:
        width, height = size
        if self._av is None:
            writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, size)
            if not writer.isOpened():
                raise WigwagError(
                    f"Could not open video {self.path} for writing ({width}x{height}, mp4v, {self.fps} fps)"
                )
            self._cv_writer = writer
        else:
            rate = Fraction(self.fps).limit_denominator(1001)  # 29.97 stays 30000/1001
            try:
                # faststart: the index goes before the frames, so players can stream the file.
                container = self._av.open(
                    str(self.path), mode="w", format="mp4", container_options={"movflags": "+faststart"}
                )
                stream = container.add_stream("libx264", rate=rate)
                stream.width, stream.height = width + width % 2, height + height % 2
                stream.pix_fmt = "yuv420p"
                stream.options = self._options
            except (self._av.FFmpegError, OSError, ValueError) as err:
                raise WigwagError(f"Could not open video {self.path} for writing: {err}") from err
            self._container, self._stream = container, stream
            self._time_base = 1 / rate
        self._size = size
        log.debug("writing %s at %dx%d, %.3g fps, %s", self.path, width, height, self.fps, self.codec)

    def _encode(self, frame: Image) -> None:
        assert self._av is not None
        # OpenCV's BGR -> I420 (BT.601, limited range, as swscale's default) costs a fifth of
        # letting PyAV convert the frame with swscale, more than the encoding itself saves.
        yuv = cv2.cvtColor(frame, cv2.COLOR_BGR2YUV_I420)
        picture = self._av.VideoFrame.from_ndarray(yuv, format="yuv420p")
        picture.pts, picture.time_base = self.frames_written, self._time_base
        try:
            for packet in self._stream.encode(picture):
                self._container.mux(packet)
        except (self._av.FFmpegError, OSError) as err:
            raise WigwagError(f"Could not write video {self.path}: {err}") from err

    def close(self) -> None:
        """Finish the file (flush the encoder, write the index); calling it again does nothing."""
        if self._cv_writer is not None:
            self._cv_writer.release()
            self._cv_writer = None
        if self._container is not None:
            container, self._container = self._container, None
            try:
                for packet in self._stream.encode(None):
                    container.mux(packet)
            finally:
                container.close()
        self._closed = True

    def __enter__(self) -> VideoSink:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def _even(frame: Image) -> Image:
    """``frame`` padded to an even width and height by repeating its last column or row."""
    pad_rows, pad_cols = frame.shape[0] % 2, frame.shape[1] % 2
    if not (pad_rows or pad_cols):
        return frame
    return np.pad(frame, ((0, pad_rows), (0, pad_cols), (0, 0)), mode="edge")
