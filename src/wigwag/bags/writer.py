"""Recording a session as a ROS 2 bag: :class:`BagRecorder`, a pipeline tap.

The JSON lines come from :mod:`wigwag.codec.jsonl`, the ROS messages from
:mod:`wigwag.ros.codec` (the nodes' and :class:`~wigwag.robots.ros2.Ros2Robot`'s), stored
as their CDR bytes; the bag's schemas come from rosbags' Humble type store."""

from __future__ import annotations

import logging
import shutil
import struct
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal

from wigwag import __version__
from wigwag.bags.bagdir import BagWriter
from wigwag.bags.schema import FORMAT, typestore
from wigwag.bags.topics import SessionTopics
from wigwag.errors import ConfigError, WigwagError
from wigwag.ros.names import resolve_topic

if TYPE_CHECKING:
    from cyclonedds.idl import IdlStruct

    from wigwag.pipeline import StageRecord

__all__ = ["BagRecorder"]

logger = logging.getLogger(__name__)

#: rosbag2 metadata version written (see :mod:`wigwag.bags`).
_BAG_VERSION: Literal[8] = 8


def _is_bag_directory(path: Path) -> bool:
    """Only what a recorder (or a reindex) writes: metadata, storage and partial files, so
    that overwrite removes no more."""
    return all(
        p.is_file() and (p.name == "metadata.yaml" or p.suffix in {".mcap", ".db3", ".partial"})
        for p in path.iterdir()
    )


class BagRecorder:
    """A pipeline tap (:class:`~wigwag.pipeline.StageTap`) writing a session as a ROS 2 bag.

    ``path`` is the bag to create (see :mod:`wigwag.bags`): an MCAP file when it ends in
    ``.mcap``, else a bag directory. An existing path is refused with a
    :class:`~wigwag.errors.WigwagError` unless ``overwrite`` is set, and even then only a
    previous bag (a directory of metadata and storage files, or an ``.mcap`` file) is
    removed. After :meth:`close`, :attr:`files` and :attr:`message_count` say what was
    written. Nothing is written until the first record, so a run that
    fails before its first frame leaves nothing behind. ``images`` adds the frames' images
    as JPEG (``jpeg_quality`` 1–100); ``start_ns`` offsets every timestamp; ``namespace``
    prefixes wigwag's own topics; ``spec`` is the pipeline spec the session runs (JSON-ready,
    :mod:`wigwag.spec`), kept in its ``session`` line so that ``wigwag replay`` re-runs
    with what was recorded. Also a context manager; :meth:`close` is idempotent.

    A recording is on disk up to about ``flush_seconds`` (and a frame) before any moment:
    a process killed without :meth:`close` (SIGKILL, a crash, a power cut) leaves a bag
    that :func:`read_session` and :class:`BagSource` read back, with a warning, and that
    :func:`~wigwag.bags.bagdir.reindex` (``wigwag bag reindex``) makes whole again.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        images: bool = False,
        jpeg_quality: int = 80,
        namespace: str = "/wigwag",
        start_ns: int = 0,
        overwrite: bool = False,
        flush_seconds: float = 0.5,
        spec: Mapping[str, Any] | None = None,
    ) -> None:
        self.path = Path(path).expanduser()
        self.spec = dict(spec) if spec is not None else None
        if not 0 < flush_seconds <= 60:
            raise ConfigError(f"flush_seconds must be above 0 and at most 60, got {flush_seconds}")
        self.flush_seconds = flush_seconds
        if not 1 <= jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality must be 1 to 100, got {jpeg_quality}")
        if isinstance(start_ns, bool) or not isinstance(start_ns, int) or start_ns < 0:
            raise ConfigError(f"start_ns must be a non-negative integer of nanoseconds, got {start_ns!r}")
        self.namespace = resolve_topic(namespace.rstrip("/") or "/", namespace="/")
        self.images = images
        self.jpeg_quality = jpeg_quality
        self.start_ns = start_ns
        self.overwrite = overwrite
        self._check_target()
        self._topics = SessionTopics(
            namespace=self.namespace, jpeg_quality=jpeg_quality, where=str(self.path)
        )
        self._writer: BagWriter | None = None
        self._connections: dict[tuple[str, str], int] = {}
        self._closed = False
        #: What :meth:`close` left: the files (none when no record came) and the messages in them.
        self.files: tuple[Path, ...] = ()
        self.message_count = 0

    def _check_target(self) -> None:
        if not (self.path.exists() or self.path.is_symlink()):
            return
        if not self.overwrite:
            raise WigwagError(
                f"{self.path} exists already; not overwriting it (overwrite=True replaces a bag)"
            )
        if self.path.is_dir() and not self.path.is_symlink():
            if not _is_bag_directory(self.path):
                raise WigwagError(f"{self.path} is a directory that is not a ROS 2 bag; not removing it")
        elif self.path.suffix != ".mcap":
            raise WigwagError(f"{self.path} exists and is not a bag; not overwriting it")

    def _open(self) -> BagWriter:
        self._check_target()
        try:
            if self.path.is_dir() and not self.path.is_symlink():
                shutil.rmtree(self.path)
            elif self.path.exists() or self.path.is_symlink():
                self.path.unlink()
            return BagWriter(self.path, version=_BAG_VERSION, chunk_seconds=self.flush_seconds)
        except OSError as err:
            raise WigwagError(f"{self.path}: cannot create the bag: {err}") from err

    def _write(self, topic: str, msgtype: str, stamp_ns: int, message: IdlStruct) -> None:
        assert self._writer is not None
        key = (topic, msgtype)
        connection = self._connections.get(key)
        if connection is None:
            connection = self._writer.add_typed_connection(topic, msgtype, typestore())
            self._connections[key] = connection
        # Cyclone DDS' CDR is what rosbag2 stores: byte for byte rosbags' (tests/ros/test_messages.py).
        self._writer.write(connection, stamp_ns, message.serialize())

    def write(self, record: StageRecord) -> None:
        """Write one frame's record (or the run's final record, with the exit commands)."""
        if self._closed:
            raise WigwagError(f"{self.path}: the recorder is closed")
        first = self._writer is None
        if self._writer is None:
            self._writer = self._open()
        try:
            stamp_ns = self.start_ns + round(record.t * 1e9)
            if first:
                session = self._topics.session(self._header())
                self._write(session.topic, session.msgtype, stamp_ns, session.message)
            self._write_record(record, stamp_ns)
        except (OSError, struct.error) as err:
            raise WigwagError(f"{self.path}: cannot write the recording: {err}") from err

    def _header(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "wigwag": __version__,
            "namespace": self.namespace,
            "start_ns": self.start_ns,
            "images": self.images,
        } | ({} if self.spec is None else {"spec": self.spec})

    def _write_record(self, record: StageRecord, stamp_ns: int) -> None:
        for message in self._topics.messages(record, stamp_ns, images=self.images):
            self._write(message.topic, message.msgtype, stamp_ns, message.message)

    def close(self) -> None:
        """Finish the bag (indexes and ``metadata.yaml``); a recorder never written creates nothing."""
        if self._closed:
            return
        self._closed = True
        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        try:
            writer.close()
        except OSError as err:
            raise WigwagError(f"{self.path}: cannot finish the bag: {err}") from err
        self.files, self.message_count = writer.files, writer.message_count
        logger.info("recorded %s", self.path)

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
