"""Sessions recorded as ROS 2 bags (MCAP storage), read back and replayed.

:class:`BagRecorder` is a pipeline tap: it writes what every stage produced, frame by frame,
into a rosbag2 directory that ``ros2 bag info/play``, Foxglove and rosbags read as they are.
:func:`read_session` reads one back, and :class:`BagSource` replays its keypoints as a
wigwag source, so ``build_pipeline(BagSource(bag), estimator="passthrough", ...)`` re-runs
recognition and control on exactly the recorded skeletons and gives the same commands at
the same times.

**The path.** ``path`` names the bag *directory*, as ``ros2 bag record -o`` does:
``BagRecorder("session.mcap")`` creates ``session.mcap/`` holding ``metadata.yaml`` and
``session.mcap.mcap`` (the storage file is named after the directory, as rosbags does).
``ros2 bag info session.mcap`` and ``wigwag`` read the directory; Foxglove and MCAP tools
open the ``.mcap`` file inside, which is complete on its own (schemas included). The
readers here accept either the directory or any rosbag2 ``.mcap`` file.

**A killed recording.** The recorder keeps no more than about half a second of the
session in memory (:mod:`wigwag.ros.mcap`), so a run killed by SIGKILL, a crash or a power
cut leaves a bag holding everything up to that moment, but no footer and no
``metadata.yaml``. :func:`read_session` and :class:`BagSource` read such a bag (and a
damaged one) record by record (:mod:`wigwag.ros.bagdir`), keep every complete record and
log one warning saying what was wrong and how much was recovered; ``wigwag bag reindex``
(:func:`~wigwag.ros.bagdir.reindex`) rewrites it complete for ``ros2 bag`` and Foxglove.

**Topics** (``/wigwag`` is the ``namespace`` option; ``/cmd_vel`` and ``/goal_pose`` are
the robot's own topics and stay absolute):

======================== ============================== ===================================
topic                    type                           what
======================== ============================== ===================================
/wigwag/session          std_msgs/String                JSON header, once: format, options
/wigwag/skeletons        std_msgs/String                JSON per frame, lossless: every
                                                        skeleton (layout, points with NaN
                                                        as null, scores, world, handedness,
                                                        track_id, image_size), frame index,
                                                        which one is the operator
/wigwag/keypoints        geometry_msgs/PoseArray        per skeleton, operator first
/wigwag/markers          visualization_msgs/MarkerArray per frame, for RViz and Foxglove
/wigwag/gestures         std_msgs/String                JSON per frame: names and scores
/wigwag/events           std_msgs/String                JSON when the stable gesture starts,
                                                        changes or ends (name null)
/wigwag/automaton        std_msgs/String                JSON when the sequencer's report
                                                        says more than "still in state s"
/wigwag/commands         std_msgs/String                JSON per command, every one
/cmd_vel                 geometry_msgs/Twist            Velocity and Stop
/goal_pose               geometry_msgs/PoseStamped      NavigateTo with coordinates
(the command's topic)    std_msgs/String                Publish of a std_msgs/String
/wigwag/image/compressed sensor_msgs/CompressedImage    JPEG frames, with ``images=True``
======================== ============================== ===================================

Replay reads only the JSON topics, which carry the frame times as exact floats; the other
topics are for ROS tools. Keypoints and markers are in frame ``camera``: metric ``world``
points where the estimator gives them, else the image-normalised ones (x right, y down), as
in :mod:`wigwag.ros.convert`. **Timestamps** (bag time and header stamps) are ``start_ns`` plus
the frame time in nanoseconds; the default ``start_ns=0`` keeps recordings reproducible,
while ``time.time_ns()`` taken at the start of a live session gives stamps that ROS tools
show as dates.

Messages are built and serialised with the ROS 2 Humble type store of ``rosbags``, not with
wigwag's Cyclone DDS types (which are byte-equal): the type store supplies the message
definitions and type hashes the bag's schemas need from the same store that serialises,
and recording or replaying then needs no Cyclone DDS C library. The MCAP bytes are
wigwag's own (:mod:`wigwag.ros.mcap`: rosbags' writer cannot bound what a kill loses); the
metadata is rosbag2 version 8, as rosbags writes it (9 changed the QoS encoding, which
older rosbag2 releases cannot parse). Humble's ``ros2 bag`` also opens a lone storage file,
so pointing it at the ``.mcap`` inside sidesteps ``metadata.yaml`` altogether.
"""

from __future__ import annotations

import json
import logging
import math
import shutil
import struct
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from functools import cache
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import cv2
import numpy as np

from wigwag import __version__
from wigwag.errors import ConfigError, SourceError, WigwagError
from wigwag.ros.bagdir import Bag, BagWriter, is_bag, open_bag
from wigwag.ros.names import resolve_topic
from wigwag.ros.skeleton_msgs import skeleton_from_json, skeleton_json
from wigwag.sources.base import SourceBase
from wigwag.types import (
    NOTHING,
    Cancel,
    Command,
    Event,
    Frame,
    Gesture,
    NavigateTo,
    Publish,
    Skeleton,
    Stop,
    Velocity,
    command_as_dict,
)

if TYPE_CHECKING:
    from rosbags.typesys.store import Msg, Typestore

    from wigwag.learn.metrics import Evaluation
    from wigwag.pipeline import StageRecord
    from wigwag.recognizers.base import Recognizer
    from wigwag.tracking import OperatorTracker

__all__ = [
    "FORMAT",
    "BagRecorder",
    "BagSource",
    "RecordedFrame",
    "Session",
    "commands_from_log",
    "compare_commands",
    "is_bag",
    "read_session",
    "recognize_session",
    "recorded_labels",
    "score_session",
]

logger = logging.getLogger(__name__)

_T = TypeVar("_T")

#: Version of the JSON carried on the wigwag topics; readers refuse newer ones.
FORMAT = 1

#: rosbag2 metadata version written (see the module docstring).
_BAG_VERSION: Literal[8] = 8

_STRING = "std_msgs/msg/String"
_TWIST = "geometry_msgs/msg/Twist"
_POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
_POSE_ARRAY = "geometry_msgs/msg/PoseArray"
_MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
_COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"

_CAMERA_FRAME = "camera"
_MAP_FRAME = "map"
_CMD_VEL = "/cmd_vel"
_GOAL_POSE = "/goal_pose"

# Markers: the operator orange, everyone else grey; bones cyan. They vanish after half a
# second unless refreshed, and each array starts with DELETEALL, so nobody lingers.
_OPERATOR_COLOR = (1.0, 0.5, 0.0, 1.0)
_OTHER_COLOR = (0.6, 0.6, 0.6, 1.0)
_BONE_COLOR = (0.0, 0.75, 1.0, 1.0)
_JOINT_SIZE = 0.02
_BONE_WIDTH = 0.01
_MARKER_LIFETIME_NS = 500_000_000
# visualization_msgs/Marker constants.
_ARROW, _LINE_LIST, _SPHERE_LIST = 0, 5, 7
_ADD, _DELETEALL = 0, 3


@cache
def _typestore() -> Typestore:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _plain(value: Any) -> Any:
    """``value`` with non-finite floats as None and numpy scalars as Python ones: strict JSON."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _json(value: Any) -> str:
    # Foxglove and most tools parse strict JSON only; anything else becomes its str().
    return json.dumps(_plain(value), separators=(",", ":"), allow_nan=False, default=str)


def _finite(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def _canonical_type(name: str) -> str:
    """``std_msgs.msg.String``, ``std_msgs/String``, ``std_msgs::msg::String`` → ``std_msgs/msg/String``."""
    parts = [p for p in name.strip().replace("::", "/").replace(".", "/").split("/") if p]
    if len(parts) == 2:
        parts.insert(1, "msg")
    return "/".join(parts)


# --- Skeletons as JSON and back ----------------------------------------------------------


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


# --- ROS messages through the rosbags type store -----------------------------------------


class _Messages:
    """Builders for the few ROS 2 Humble messages a recording holds, ROS defaults filled in."""

    def __init__(self, store: Typestore) -> None:
        self.store = store
        self.types = store.types

    def serialize(self, message: Msg, msgtype: str) -> bytes:
        return bytes(self.store.serialize_cdr(message, msgtype))

    def header(self, stamp_ns: int, frame_id: str) -> Msg:
        sec, nanosec = divmod(stamp_ns, 1_000_000_000)
        time = self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
        return self.types["std_msgs/msg/Header"](stamp=time, frame_id=frame_id)

    def vector3(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Msg:
        return self.types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def point(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Msg:
        return self.types["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))

    def pose(self, x: float = 0.0, y: float = 0.0, z: float = 0.0, yaw: float = 0.0) -> Msg:
        orientation = self.types["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
        )
        return self.types["geometry_msgs/msg/Pose"](position=self.point(x, y, z), orientation=orientation)

    def string(self, text: str) -> Msg:
        return self.types[_STRING](data=text)

    def twist(self, command: Velocity | Stop) -> Msg:
        linear = 0.0 if isinstance(command, Stop) else command.linear
        angular = 0.0 if isinstance(command, Stop) else command.angular
        return self.types[_TWIST](linear=self.vector3(x=linear), angular=self.vector3(z=angular))

    def pose_stamped(self, command: NavigateTo, stamp_ns: int) -> Msg:
        assert command.x is not None and command.y is not None
        pose = self.pose(command.x, command.y, yaw=command.yaw or 0.0)
        return self.types[_POSE_STAMPED](header=self.header(stamp_ns, _MAP_FRAME), pose=pose)

    def pose_array(self, xyz: np.ndarray, stamp_ns: int) -> Msg:
        poses = [self.pose(x, y, z) for x, y, z in xyz]
        return self.types[_POSE_ARRAY](header=self.header(stamp_ns, _CAMERA_FRAME), poses=poses)

    def compressed_image(self, jpeg: np.ndarray, stamp_ns: int) -> Msg:
        return self.types[_COMPRESSED_IMAGE](
            header=self.header(stamp_ns, _CAMERA_FRAME), format="jpeg", data=jpeg.astype(np.uint8)
        )

    def _marker(
        self,
        stamp_ns: int,
        *,
        marker_id: int,
        kind: int,
        action: int,
        size: tuple[float, float, float],
        color: tuple[float, float, float, float],
        points: list[Msg],
    ) -> Msg:
        types = self.types
        empty = np.empty(0, dtype=np.uint8)
        sec, nanosec = divmod(_MARKER_LIFETIME_NS, 1_000_000_000)
        return types["visualization_msgs/msg/Marker"](
            header=self.header(stamp_ns, _CAMERA_FRAME),
            ns="wigwag",
            id=marker_id,
            type=kind,
            action=action,
            pose=self.pose(),
            scale=self.vector3(*size),
            color=types["std_msgs/msg/ColorRGBA"](*color),
            lifetime=types["builtin_interfaces/msg/Duration"](sec=sec, nanosec=nanosec),
            frame_locked=False,
            points=points,
            colors=[],
            texture_resource="",
            texture=types[_COMPRESSED_IMAGE](header=self.header(0, ""), format="", data=empty),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=types["visualization_msgs/msg/MeshFile"](filename="", data=empty),
            mesh_use_embedded_materials=False,
        )

    def marker_array(self, skeletons: Sequence[tuple[Skeleton, np.ndarray]], stamp_ns: int) -> Msg:
        """DELETEALL, then per skeleton (operator first) a SPHERE_LIST of its present joints
        (ids 2i) and a LINE_LIST of the bones with both ends present (ids 2i + 1)."""
        markers = [
            self._marker(
                stamp_ns, marker_id=0, kind=_ARROW, action=_DELETEALL,
                size=(0.0, 0.0, 0.0), color=(0.0, 0.0, 0.0, 0.0), points=[],
            )
        ]  # fmt: skip
        for i, (skeleton, xyz) in enumerate(skeletons):
            present = np.isfinite(xyz).all(axis=1)
            joints = [self.point(*xyz[j]) for j in np.flatnonzero(present)]
            bones: list[Msg] = []
            for a, b in skeleton.layout.bones:
                ja, jb = skeleton.layout.index(a), skeleton.layout.index(b)
                if present[ja] and present[jb]:
                    bones += [self.point(*xyz[ja]), self.point(*xyz[jb])]
            markers.append(
                self._marker(
                    stamp_ns, marker_id=2 * i, kind=_SPHERE_LIST, action=_ADD,
                    size=(_JOINT_SIZE,) * 3, color=_OPERATOR_COLOR if i == 0 else _OTHER_COLOR,
                    points=joints,
                )
            )  # fmt: skip
            markers.append(
                self._marker(
                    stamp_ns, marker_id=2 * i + 1, kind=_LINE_LIST, action=_ADD,
                    size=(_BONE_WIDTH, 0.0, 0.0), color=_BONE_COLOR, points=bones,
                )
            )  # fmt: skip
        return self.types[_MARKER_ARRAY](markers=markers)


def _positions(skeleton: Skeleton) -> np.ndarray:
    # As wigwag.ros.convert: metric world points where the estimator gives them, else image ones.
    source = skeleton.world if skeleton.world is not None else skeleton.points
    return np.asarray(source, dtype=float)


# --- Recording ----------------------------------------------------------------------------


def _is_bag_directory(path: Path) -> bool:
    """Only what a recorder (or a reindex) writes: metadata, storage and partial files, so
    that overwrite removes no more."""
    return all(
        p.is_file() and (p.name == "metadata.yaml" or p.suffix in {".mcap", ".db3", ".partial"})
        for p in path.iterdir()
    )


class BagRecorder:
    """A pipeline tap (:class:`~wigwag.pipeline.StageTap`) writing a session as a ROS 2 bag.

    ``path`` is the bag directory to create (see the module docstring); an existing path is
    refused with a :class:`~wigwag.errors.WigwagError` unless ``overwrite`` is set, and
    even then only a previous bag (a directory of metadata and storage files, or an
    ``.mcap`` file) is removed. Nothing is written until the first record, so a run that
    fails before its first frame leaves nothing behind. ``images`` adds the frames' images
    as JPEG (``jpeg_quality`` 1–100); ``start_ns`` offsets every timestamp; ``namespace``
    prefixes wigwag's own topics. Also a context manager; :meth:`close` is idempotent.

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
    ) -> None:
        self.path = Path(path).expanduser()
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
        self._messages = _Messages(_typestore())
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

    def _write(self, topic: str, msgtype: str, stamp_ns: int, message: Msg) -> None:
        assert self._writer is not None
        key = (topic, msgtype)
        connection = self._connections.get(key)
        if connection is None:
            connection = self._writer.add_typed_connection(topic, msgtype, self._messages.store)
            self._connections[key] = connection
        self._writer.write(connection, stamp_ns, self._messages.serialize(message, msgtype))

    def _write_json(self, name: str, stamp_ns: int, value: dict[str, Any]) -> None:
        self._write(self._topic(name), _STRING, stamp_ns, self._messages.string(_json(value)))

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
        }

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
            "skeletons",
            stamp_ns,
            {
                "t": record.t,
                "frame": frame.index,
                "operator": operator,
                "skeletons": [skeleton_json(s) for s in skeletons],
            },
        )
        order = list(range(len(skeletons)))
        if operator is not None:
            order.remove(operator)
            order.insert(0, operator)
        placed = [(skeletons[i], _positions(skeletons[i])) for i in order]
        for _, xyz in placed:
            self._write(
                self._topic("keypoints"), _POSE_ARRAY, stamp_ns, self._messages.pose_array(xyz, stamp_ns)
            )
        self._write(
            self._topic("markers"), _MARKER_ARRAY, stamp_ns, self._messages.marker_array(placed, stamp_ns)
        )

    def _write_gestures(self, record: StageRecord, index: int, stamp_ns: int) -> None:
        gestures = [
            {"name": g.name, "score": _finite(g.score), "recognizer": g.recognizer} for g in record.gestures
        ]
        self._write_json("gestures", stamp_ns, {"t": record.t, "frame": index, "gestures": gestures})

    def _write_event(self, event: Event | None, t: float, index: int, stamp_ns: int) -> None:
        key = None if event is None else (event.name, event.since)
        if key == self._last_event:
            return
        self._last_event = key
        line: dict[str, Any] = {"t": t, "frame": index, "name": None if event is None else event.name}
        if event is not None:
            line |= {"since": _finite(event.since), "score": _finite(event.score)}
        self._write_json("events", stamp_ns, line)

    def _write_automaton(self, report: dict[str, Any], t: float, index: int | None, stamp_ns: int) -> None:
        # "Still in state s" every frame says nothing new; anything else (an accepted or
        # refused input, an ended task, a new state) is written.
        last = self._last_automaton
        if last is not None and report == {"state": last.get("state")}:
            return
        self._last_automaton = report
        self._write_json("automaton", stamp_ns, {"t": t, "frame": index, **report})

    def _write_command(self, command: Command, record: StageRecord, index: int | None, stamp_ns: int) -> None:
        line = {
            "t": record.t,
            "frame": index,
            "seq": self._seq,
            "final": record.final,
            **command_as_dict(command),
        }
        self._seq += 1
        self._write(self._topic("commands"), _STRING, stamp_ns, self._messages.string(_json(line)))
        messages = self._messages
        if isinstance(command, Velocity | Stop):
            self._write(_CMD_VEL, _TWIST, stamp_ns, messages.twist(command))
        elif isinstance(command, NavigateTo):
            if command.x is not None and command.y is not None:
                self._write(_GOAL_POSE, _POSE_STAMPED, stamp_ns, messages.pose_stamped(command, stamp_ns))
        elif isinstance(command, Publish):
            self._write_publish(command, stamp_ns)
        else:
            assert isinstance(command, Cancel)  # only on the commands topic

    def _write_publish(self, command: Publish, stamp_ns: int) -> None:
        if _canonical_type(command.type) != _STRING:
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
        self._write(topic, _STRING, stamp_ns, self._messages.string(data))

    def _write_image(self, image: np.ndarray, stamp_ns: int) -> None:
        try:
            ok, jpeg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        except cv2.error:
            ok = False
        if not ok:
            logger.warning("%s: could not encode a %s image as JPEG; skipped", self.path, image.shape)
            return
        message = self._messages.compressed_image(np.asarray(jpeg).reshape(-1), stamp_ns)
        self._write(self._topic("image/compressed"), _COMPRESSED_IMAGE, stamp_ns, message)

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


# --- Reading ------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RecordedFrame:
    """One recorded frame: its time and index, every skeleton the estimator found, and the
    position among them of the one the tracker chose as operator (None: nobody)."""

    t: float
    index: int
    skeletons: tuple[Skeleton, ...]
    operator: int | None
    stamp_ns: int


@dataclass(frozen=True, eq=False)
class Session:
    """What :func:`read_session` found in a bag.

    ``commands`` are every command sent, exit stop included, as ``(t, command_as_dict)``
    in the order sent (the shape :func:`commands_from_log` gives for a ``--log``).
    ``gestures`` are per frame ``(t, frame index, gestures)`` (scores kept, payloads not);
    ``events`` and ``automaton`` the JSON lines of those topics; ``images`` how many frames
    carry an image; ``topics`` every topic's ``(type, message count)``; ``header`` the
    recorder's ``/wigwag/session`` line; ``namespace`` the recording's topic prefix.
    """

    path: Path
    frames: tuple[RecordedFrame, ...]
    commands: tuple[tuple[float, dict[str, Any]], ...]
    gestures: tuple[tuple[float, int, tuple[Gesture, ...]], ...]
    events: tuple[dict[str, Any], ...]
    automaton: tuple[dict[str, Any], ...]
    images: int
    topics: dict[str, tuple[str, int]]
    namespace: str = "/wigwag"
    header: dict[str, Any] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Seconds from the first recorded frame to the last."""
        return self.frames[-1].t - self.frames[0].t if self.frames else 0.0


#: Every exception deserialising CDR or parsing JSON can raise on a damaged message (rosbags'
#: SerdeError is an Exception subclass; deep JSON nesting raises RecursionError).
_BAD_MESSAGE = (
    ValueError, KeyError, TypeError, IndexError, AttributeError, OverflowError, RecursionError,
    struct.error,
)  # fmt: skip


def _where(bag: Bag) -> Path:
    """The path errors about a bag's content name: its storage file, when it has one."""
    return bag.files[0] if len(bag.files) == 1 else bag.path


def _deserialize(raw: bytes, msgtype: str) -> Any:
    from rosbags.serde import SerdeError

    try:
        return _typestore().deserialize_cdr(raw, msgtype)
    except SerdeError as err:
        raise ValueError(f"not a {msgtype}: {err}") from err


def _namespace(path: Path, topics: dict[str, tuple[str, int]], namespace: str | None) -> str:
    if namespace is not None:
        resolved = resolve_topic(namespace.rstrip("/") or "/", namespace="/")
        if f"{resolved.rstrip('/')}/skeletons" not in topics:
            raise SourceError(
                f"{path}: no {resolved.rstrip('/')}/skeletons topic (topics: {', '.join(topics)})"
            )
        return resolved
    found = sorted(t for t, (msgtype, _) in topics.items() if t.endswith("/skeletons") and msgtype == _STRING)
    if not found:
        raise SourceError(
            f"{path}: not a wigwag recording: no .../skeletons topic of std_msgs/String "
            f"(topics: {', '.join(sorted(topics)) or 'none'})"
        )
    if len(found) > 1:
        raise SourceError(f"{path}: several wigwag recordings ({', '.join(found)}); pass the namespace")
    return found[0].removesuffix("/skeletons") or "/"


def _gesture_from_json(data: dict[str, Any], t: float) -> Gesture:
    score = data.get("score")
    return Gesture(
        name=str(data["name"]),
        score=math.nan if score is None else float(score),
        t=t,
        recognizer=str(data.get("recognizer", "")),
    )


def read_session(path: str | Path, *, namespace: str | None = None) -> Session:
    """Read a bag written by :class:`BagRecorder`: the directory or its ``.mcap`` file.

    ``namespace`` picks the recording when a bag holds several (default: the only one).
    A bag that was never closed (the recorder was killed), or is damaged, gives every
    complete record it holds, and a warning saying what was wrong and how much was
    recovered. Raises :class:`~wigwag.errors.SourceError` naming the file for a missing,
    unreadable or foreign bag, or a message that is not what the recorder writes.
    """
    bag = open_bag(path)
    where = _where(bag)
    topics = bag.topics
    base = _namespace(where, topics, namespace).rstrip("/")
    wanted = {
        f"{base}/{name}"
        for name in ("session", "skeletons", "gestures", "events", "automaton", "commands")
        if topics.get(f"{base}/{name}", ("", 0))[0] == _STRING
    }
    lines: dict[str, list[tuple[int, dict[str, Any]]]] = {
        f"{base}/{name}": []
        for name in ("session", "skeletons", "gestures", "events", "automaton", "commands")
    }
    for file, topic, stamp, raw in bag.messages(wanted):
        try:
            value = json.loads(_deserialize(raw, _STRING).data)
            if not isinstance(value, dict):
                raise ValueError(f"expected a JSON object, got {type(value).__name__}")
        except _BAD_MESSAGE as err:
            raise SourceError(f"{file}: bad message on {topic} at {stamp} ns: {err}") from err
        lines[topic].append((stamp, value))
    images = topics.get(f"{base}/image/compressed", ("", 0))[1]
    session = _session(where, base, lines, images, topics)
    if bag.problems or not bag.closed:
        logger.warning("%s", _recovery_note(bag, session))
    return replace(session, path=bag.path)


def _recovery_note(bag: Bag, session: Session) -> str:
    """What was wrong with ``bag``, what was recovered, and what to do about it."""
    state = "was not closed (the recording was interrupted)" if not bag.closed else "is damaged"
    shown = "; ".join(bag.problems[:3]) + (
        f"; and {len(bag.problems) - 3} more" if len(bag.problems) > 3 else ""
    )
    frames = session.frames
    span = f" ({frames[0].t:.1f}–{frames[-1].t:.1f} s)" if frames else ""
    lost = bag.size - bag.read
    tail = f"; the last {lost} bytes could not be read" if lost else ""
    return (
        f"{bag.path} {state}: {shown}. Recovered {len(frames)} frames{span} and {bag.message_count} "
        f"messages{tail}. `wigwag bag reindex {bag.path}` repairs it for other tools (ros2 bag, Foxglove)."
    )


def _parsed(
    path: Path,
    topic: str,
    lines: list[tuple[int, dict[str, Any]]],
    parse: Callable[[int, dict[str, Any]], _T],
) -> list[_T]:
    parsed = []
    for stamp, value in lines:
        try:
            parsed.append(parse(stamp, value))
        except (ValueError, KeyError, TypeError, IndexError, AttributeError) as err:
            raise SourceError(
                f"{path}: bad message on {topic} at {stamp} ns: {type(err).__name__}: {err}"
            ) from err
    return parsed


def _frame_from_json(stamp: int, value: dict[str, Any]) -> RecordedFrame:
    skeletons = tuple(skeleton_from_json(s) for s in value["skeletons"])
    operator = value.get("operator")
    if operator is not None and not 0 <= int(operator) < len(skeletons):
        raise ValueError(f"operator {operator} but {len(skeletons)} skeletons")
    return RecordedFrame(
        t=float(value["t"]),
        index=int(value["frame"]),
        skeletons=skeletons,
        operator=None if operator is None else int(operator),
        stamp_ns=stamp,
    )


def _gestures_from_json(stamp: int, value: dict[str, Any]) -> tuple[float, int, tuple[Gesture, ...]]:
    t = float(value["t"])
    return t, int(value["frame"]), tuple(_gesture_from_json(g, t) for g in value["gestures"])


_NOT_COMMAND = frozenset({"t", "frame", "seq", "final"})


def _command_from_json(stamp: int, value: dict[str, Any]) -> tuple[int, int, float, dict[str, Any]]:
    command = {k: v for k, v in value.items() if k not in _NOT_COMMAND}
    if "type" not in command:
        raise KeyError("type")
    return stamp, int(value.get("seq", 0)), float(value["t"]), command


def _session(
    path: Path,
    base: str,
    lines: dict[str, list[tuple[int, dict[str, Any]]]],
    images: int,
    topics: dict[str, tuple[str, int]],
) -> Session:
    topic = f"{base}/session"
    header = next((value for _, value in lines[topic]), {})
    (version,) = _parsed(path, topic, [(0, header)], lambda _, v: int(v.get("format", FORMAT)))
    if version > FORMAT:
        raise SourceError(f"{path}: recorded in wigwag format {version}; this wigwag reads up to {FORMAT}")
    topic = f"{base}/commands"
    # Sorted by time, then by the order the recorder sent them within a frame.
    commands = sorted(_parsed(path, topic, lines[topic], _command_from_json), key=lambda c: c[:2])
    return Session(
        path=path,
        frames=tuple(_parsed(path, f"{base}/skeletons", lines[f"{base}/skeletons"], _frame_from_json)),
        commands=tuple((t, command) for _, _, t, command in commands),
        gestures=tuple(_parsed(path, f"{base}/gestures", lines[f"{base}/gestures"], _gestures_from_json)),
        events=tuple(v for _, v in lines[f"{base}/events"]),
        automaton=tuple(v for _, v in lines[f"{base}/automaton"]),
        images=images,
        topics=topics,
        namespace=base or "/",
        header=header,
    )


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
            data = np.asarray(_deserialize(raw, _COMPRESSED_IMAGE).data, dtype=np.uint8)
        except _BAD_MESSAGE as err:
            raise SourceError(f"{file}: bad image at {stamp_ns} ns: {err}") from err
        image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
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


# --- Comparing commands -------------------------------------------------------------------


def commands_from_log(path: str | Path) -> list[tuple[float, dict[str, Any]]]:
    """Every command of a ``--log`` JSON-lines file as ``(t, command_as_dict)``, in order,
    the exit stop included: the shape of :attr:`Session.commands`."""
    path = Path(path)
    commands: list[tuple[float, dict[str, Any]]] = []
    try:
        with path.open(encoding="utf-8") as lines:
            for number, line in enumerate(lines, 1):
                if not line.strip():
                    continue
                try:
                    value = json.loads(line)
                    commands += [(float(value["t"]), dict(c)) for c in value.get("commands", [])]
                except (ValueError, KeyError, TypeError) as err:
                    raise SourceError(f"{path}:{number}: not a wigwag log line: {err}") from err
    except OSError as err:
        raise SourceError(f"{path}: cannot read the log: {err}") from err
    return commands


def compare_commands(
    expected: Sequence[tuple[float, dict[str, Any]]],
    actual: Sequence[tuple[float, dict[str, Any]]],
    *,
    time_tolerance: float = 1e-4,
    limit: int = 10,
) -> list[str]:
    """The differences between two command lists (empty when they agree), at most ``limit``.

    Commands must match in order, type and every value; times within ``time_tolerance``
    seconds (a ``--log`` rounds them to 0.1 ms; a bag keeps them exact).
    """
    differences: list[str] = []
    if len(expected) != len(actual):
        differences.append(f"{len(expected)} commands expected, {len(actual)} sent")
    for i, ((t_a, a), (t_b, b)) in enumerate(zip(expected, actual, strict=False)):
        if len(differences) >= limit:
            break
        if a != b or abs(t_a - t_b) > time_tolerance:
            differences.append(f"command {i}: expected {a} at {t_a:.4f} s, got {b} at {t_b:.4f} s")
    return differences


# --- Scoring a recognizer on a recording ------------------------------------------------


def _top(gestures: Sequence[Gesture]) -> str:
    scored = [g for g in gestures if math.isfinite(g.score)]
    return max(scored, key=lambda g: g.score).name if scored else NOTHING


def recorded_labels(session: Session, *, stable: bool = False) -> list[str]:
    """One label per recorded frame: the recorded recognizer's top gesture (``nothing``
    when it gave none), or with ``stable`` the filter's event in force at that frame.

    These are the recording pipeline's answers, not ground truth: scoring a model against
    them measures agreement with that pipeline.
    """
    if not stable:
        by_frame = {index: _top(gestures) for _, index, gestures in session.gestures}
        return [by_frame.get(frame.index, NOTHING) for frame in session.frames]
    changes = sorted(((float(e["t"]), e.get("name")) for e in session.events), key=lambda c: c[0])
    labels: list[str] = []
    current: str | None = None
    position = 0
    for frame in session.frames:
        while position < len(changes) and changes[position][0] <= frame.t:
            current = changes[position][1]
            position += 1
        labels.append(current or NOTHING)
    return labels


def recognize_session(
    session: Session,
    recognizer: Recognizer,
    *,
    tracker: OperatorTracker | None = None,
    on_frame: Callable[[int], None] | None = None,
) -> list[str]:
    """One label per recorded frame from ``recognizer`` (its top gesture, or ``nothing``),
    the operator chosen afresh by ``tracker`` (a default :class:`OperatorTracker`) as a
    live run would."""
    from wigwag.tracking import OperatorTracker

    tracker = tracker or OperatorTracker()
    labels = []
    for i, frame in enumerate(session.frames):
        operator = tracker.update(frame.skeletons, frame.t)
        labels.append(_top(recognizer.recognize(frame.skeletons, operator, frame.t)))
        if on_frame is not None:
            on_frame(i + 1)
    return labels


def score_session(
    session: Session,
    recognizer: Recognizer,
    *,
    known: Sequence[str],
    stable: bool = False,
    tracker: OperatorTracker | None = None,
) -> Evaluation:
    """How far ``recognizer`` (whose classes are ``known``) agrees, frame by frame, with
    the gestures recorded in ``session`` (:func:`recorded_labels`): per-class precision and
    recall and a confusion matrix, recorded labels as the rows. Recorded gestures outside
    ``known`` count as the open set. Raises SourceError for a session without frames."""
    from wigwag.learn.metrics import evaluate

    if not session.frames:
        raise SourceError(f"{session.path}: no recorded frames to score")
    truth = recorded_labels(session, stable=stable)
    predicted = recognize_session(session, recognizer, tracker=tracker)
    return evaluate(truth, predicted, known=known)
