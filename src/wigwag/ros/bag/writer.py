"""Recording a session as a ROS 2 bag: :class:`BagRecorder`, a pipeline tap.

The JSON lines come from :mod:`wigwag.codec.jsonl`, the ROS messages from
:mod:`wigwag.ros.codec` (the nodes' and :class:`~wigwag.robots.ros2.Ros2Robot`'s), stored
as their CDR bytes; the bag's schemas come from rosbags' Humble type store."""

from __future__ import annotations

import logging
import math
import shutil
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal

import cv2
import numpy as np

from wigwag import __version__
from wigwag.codec.jsonl import (
    automaton_line,
    command_line,
    event_change_line,
    gestures_message,
    recorded_frame_line,
)
from wigwag.errors import ConfigError, WigwagError
from wigwag.ros.bag.schema import (
    COMPRESSED_IMAGE,
    FORMAT,
    MARKER_ARRAY,
    POSE_ARRAY,
    POSE_STAMPED,
    STRING,
    TWIST,
    typestore,
)
from wigwag.ros.bagdir import BagWriter
from wigwag.ros.codec import (
    compressed_image,
    marker_array_from_skeletons,
    pose_array_from_skeleton,
    pose_stamped_from_navigate,
    string_from_json,
    time_from_ns,
    twist_from_command,
)
from wigwag.ros.messages import String
from wigwag.ros.names import resolve_topic
from wigwag.types import Command, Event, Frame, NavigateTo, Publish, Skeleton, Stop, Velocity

if TYPE_CHECKING:
    from cyclonedds.idl import IdlStruct

    from wigwag.pipeline import StageRecord

__all__ = ["BagRecorder"]

logger = logging.getLogger(__name__)

#: rosbag2 metadata version written (see :mod:`wigwag.ros.bag`).
_BAG_VERSION: Literal[8] = 8

_MAP_FRAME = "map"
_CMD_VEL = "/cmd_vel"
_GOAL_POSE = "/goal_pose"

# Markers: the operator in the codec's orange, everyone else grey. They vanish after half a
# second unless refreshed, and each array starts with DELETEALL, so nobody lingers.
_OTHER_COLOR = (0.6, 0.6, 0.6, 1.0)


def _canonical_type(name: str) -> str:
    """``std_msgs.msg.String``, ``std_msgs/String``, ``std_msgs::msg::String`` → ``std_msgs/msg/String``."""
    parts = [p for p in name.strip().replace("::", "/").replace(".", "/").split("/") if p]
    if len(parts) == 2:
        parts.insert(1, "msg")
    return "/".join(parts)


def _operator_index(skeletons: Sequence[Skeleton], operator: Skeleton | None) -> int | None:
    """Which of ``skeletons`` the tracker chose; it returns a masked copy, so match by position."""
    if operator is None or not skeletons:
        return None
    for i, skeleton in enumerate(skeletons):
        if skeleton is operator:
            return i

    def distance(skeleton: Skeleton) -> float:
        if skeleton.layout != operator.layout:
            return math.inf
        gaps = np.abs(skeleton.points[:, :2] - operator.points[:, :2])
        return float(np.nanmean(gaps)) if np.isfinite(gaps).any() else math.inf

    distances = [distance(s) for s in skeletons]
    best = int(np.argmin(distances))
    return best if math.isfinite(distances[best]) else None


def _is_bag_directory(path: Path) -> bool:
    """Only what a recorder (or a reindex) writes: metadata, storage and partial files, so
    that overwrite removes no more."""
    return all(
        p.is_file() and (p.name == "metadata.yaml" or p.suffix in {".mcap", ".db3", ".partial"})
        for p in path.iterdir()
    )


class BagRecorder:
    """A pipeline tap (:class:`~wigwag.pipeline.StageTap`) writing a session as a ROS 2 bag.

    ``path`` is the bag directory to create (see :mod:`wigwag.ros.bag`); an existing path is
    refused with a :class:`~wigwag.errors.WigwagError` unless ``overwrite`` is set, and
    even then only a previous bag (a directory of metadata and storage files, or an
    ``.mcap`` file) is removed. Nothing is written until the first record, so a run that
    fails before its first frame leaves nothing behind. ``images`` adds the frames' images
    as JPEG (``jpeg_quality`` 1–100); ``start_ns`` offsets every timestamp; ``namespace``
    prefixes wigwag's own topics; ``spec`` is the pipeline spec the session runs (JSON-ready,
    :mod:`wigwag.spec`), kept in its ``session`` line so that ``wigwag replay`` re-runs
    with what was recorded. Also a context manager; :meth:`close` is idempotent.

    A recording is on disk up to about ``flush_seconds`` (and a frame) before any moment:
    a process killed without :meth:`close` (SIGKILL, a crash, a power cut) leaves a bag
    that :func:`read_session` and :class:`BagSource` read back, with a warning, and that
    :func:`~wigwag.ros.bagdir.reindex` (``wigwag bag reindex``) makes whole again.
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
        self._writer: BagWriter | None = None
        self._connections: dict[tuple[str, str], int] = {}
        self._last_event: tuple[str, float] | None = None
        self._last_automaton: dict[str, Any] | None = None
        self._seq = 0
        self._closed = False

    def _topic(self, name: str) -> str:
        return f"{self.namespace.rstrip('/')}/{name}"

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

    def _write_json(self, name: str, stamp_ns: int, value: dict[str, Any]) -> None:
        self._write(self._topic(name), STRING, stamp_ns, string_from_json(value, strict=False))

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
                self._write_json("session", stamp_ns, self._header())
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
        frame = record.frame
        index = None if frame is None else frame.index
        if frame is not None:
            self._write_skeletons(record, frame, stamp_ns)
            self._write_gestures(record, frame.index, stamp_ns)
            if self.images and frame.image is not None:
                self._write_image(frame.image, stamp_ns)
            # Not on the final record: it is no frame, and its "no event" is not an ending.
            self._write_event(record.event, record.t, frame.index, stamp_ns)
        if record.automaton is not None:
            self._write_automaton(record.automaton, record.t, index, stamp_ns)
        for command in record.commands:
            self._write_command(command, record, index, stamp_ns)

    def _write_skeletons(self, record: StageRecord, frame: Frame, stamp_ns: int) -> None:
        skeletons = record.skeletons
        operator = _operator_index(skeletons, record.operator)
        self._write_json(
            "skeletons", stamp_ns, recorded_frame_line(record.t, frame.index, operator, skeletons)
        )
        order = list(range(len(skeletons)))
        if operator is not None:
            order.remove(operator)
            order.insert(0, operator)
        placed = [skeletons[i] for i in order]
        stamp = time_from_ns(stamp_ns)
        for skeleton in placed:
            self._write(
                self._topic("keypoints"), POSE_ARRAY, stamp_ns, pose_array_from_skeleton(skeleton, stamp)
            )
        markers = marker_array_from_skeletons(placed, stamp, other_color=_OTHER_COLOR, delete_all=True)
        self._write(self._topic("markers"), MARKER_ARRAY, stamp_ns, markers)

    def _write_gestures(self, record: StageRecord, index: int, stamp_ns: int) -> None:
        self._write_json(
            "gestures", stamp_ns, gestures_message(index, record.t, record.gestures, time_first=True)
        )

    def _write_event(self, event: Event | None, t: float, index: int, stamp_ns: int) -> None:
        key = None if event is None else (event.name, event.since)
        if key == self._last_event:
            return
        self._last_event = key
        self._write_json("events", stamp_ns, event_change_line(t, index, event))

    def _write_automaton(self, report: dict[str, Any], t: float, index: int | None, stamp_ns: int) -> None:
        # "Still in state s" every frame says nothing new; anything else (an accepted or
        # refused input, an ended task, a new state) is written.
        last = self._last_automaton
        if last is not None and report == {"state": last.get("state")}:
            return
        self._last_automaton = report
        self._write_json("automaton", stamp_ns, automaton_line(t, index, report))

    def _write_command(self, command: Command, record: StageRecord, index: int | None, stamp_ns: int) -> None:
        line = command_line(record.t, index, self._seq, record.final, command)
        self._seq += 1
        self._write(self._topic("commands"), STRING, stamp_ns, string_from_json(line, strict=False))
        if isinstance(command, Publish):
            self._write_publish(command, stamp_ns)
            return
        # Velocity and Stop go on cmd_vel too, a goal with coordinates on goal_pose, a Cancel
        # (or a goal by waypoint name) on the commands topic only.
        message: IdlStruct
        try:
            if isinstance(command, Velocity | Stop):
                topic, msgtype, message = _CMD_VEL, TWIST, twist_from_command(command)
            elif isinstance(command, NavigateTo) and command.x is not None and command.y is not None:
                goal = pose_stamped_from_navigate(command, time_from_ns(stamp_ns), frame_id=_MAP_FRAME)
                topic, msgtype, message = _GOAL_POSE, POSE_STAMPED, goal
            else:
                return
        except ValueError as err:
            # The codec's guard: no NaN reaches a robot's topic, so none is recorded on one.
            logger.warning("%s: %s; recorded on the commands topic only", self.path, err)
            return
        self._write(topic, msgtype, stamp_ns, message)

    def _write_publish(self, command: Publish, stamp_ns: int) -> None:
        if _canonical_type(command.type) != STRING:
            logger.debug("%s: %s on %s recorded as JSON only", self.path, command.type, command.topic)
            return
        data = command.data
        if isinstance(data, dict) and set(data) <= {"data"}:
            data = data.get("data", "")
        if data is None:
            data = ""
        if not isinstance(data, str):
            logger.warning("%s: std_msgs/String data must be text, got %r; JSON only", self.path, data)
            return
        try:
            topic = resolve_topic(command.topic, namespace="/")
        except ConfigError as err:
            logger.warning("%s: %s; recorded as JSON only", self.path, err)
            return
        self._write(topic, STRING, stamp_ns, String(data=data))

    def _write_image(self, image: np.ndarray, stamp_ns: int) -> None:
        try:
            ok, jpeg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        except cv2.error:
            ok = False
        if not ok:
            logger.warning("%s: could not encode a %s image as JPEG; skipped", self.path, image.shape)
            return
        message = compressed_image(np.asarray(jpeg).reshape(-1).tobytes(), time_from_ns(stamp_ns))
        self._write(self._topic("image/compressed"), COMPRESSED_IMAGE, stamp_ns, message)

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
        logger.info("recorded %s", self.path)

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
