"""A session as ROS 2 messages: the topics a recording stores and the live view shows.

:class:`SessionTopics` turns each :class:`~wigwag.pipeline.StageRecord` into the messages
of one frame, on wigwag's topics (under a namespace, ``/wigwag`` by default) and the
robot's own (``/cmd_vel``, ``/goal_pose``). The bag recorder (:mod:`wigwag.bags.writer`)
writes them and the Foxglove live view (:mod:`wigwag.foxglove`) publishes them, so a
bag opens in the live view's layout by construction. Messages come from
:mod:`wigwag.ros.codec`; their types are the ROS 2 Humble ones (:mod:`wigwag.bags.schema`).

=============================  ==================================  ================================
topic (``/wigwag/…``)          type                                what
=============================  ==================================  ================================
``session``                    std_msgs/String (JSON)              the recording's header, once
``skeletons``                  std_msgs/String (JSON)              every skeleton, and the operator
``keypoints``                  geometry_msgs/PoseArray             one per skeleton, operator first
``markers``                    visualization_msgs/MarkerArray      the skeletons (frame ``camera``)
``image/compressed``           sensor_msgs/CompressedImage         the frame, JPEG (when asked)
``image/annotations``          visualization_msgs/ImageMarker      the skeletons' bones, in pixels
``gestures``                   std_msgs/String (JSON)              the recognizers' answers
``events``                     std_msgs/String (JSON)              the filtered event, on change
``automaton``                  std_msgs/String (JSON)              the automaton's reports
``commands``                   std_msgs/String (JSON)              every command sent
``latency``                    std_msgs/String (JSON)              each event's delay, as it begins
``robot/pose``                 geometry_msgs/PoseStamped           the robot (frame ``map``)
``robot/path``                 nav_msgs/Path                       where it drove
``map``                        nav_msgs/OccupancyGrid              what it knows of its world
=============================  ==================================  ================================

plus ``/cmd_vel`` (geometry_msgs/Twist), ``/goal_pose`` (geometry_msgs/PoseStamped) and any
``std_msgs/String`` a ``Publish`` command names.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from wigwag.bags.schema import (
    COMPRESSED_IMAGE,
    IMAGE_MARKER,
    MARKER_ARRAY,
    OCCUPANCY_GRID,
    PATH,
    POSE_ARRAY,
    POSE_STAMPED,
    STRING,
    TWIST,
)
from wigwag.codec.jsonl import (
    automaton_line,
    command_line,
    event_change_line,
    gestures_message,
    recorded_frame_line,
)
from wigwag.errors import ConfigError
from wigwag.ros.codec import (
    compressed_image,
    image_marker_from_skeletons,
    marker_array_from_skeletons,
    occupancy_grid,
    path_from_poses,
    pose_array_from_skeleton,
    pose_stamped_from_navigate,
    pose_stamped_from_pose,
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

__all__ = ["CMD_VEL", "GOAL_POSE", "WIGWAG_TOPICS", "RosMessage", "SessionTopics", "operator_index"]

logger = logging.getLogger(__name__)

MAP_FRAME = "map"
CMD_VEL = "/cmd_vel"
GOAL_POSE = "/goal_pose"

#: wigwag's own topics (under the namespace) and their ROS 2 types.
WIGWAG_TOPICS: dict[str, str] = {
    "session": STRING,
    "skeletons": STRING,
    "keypoints": POSE_ARRAY,
    "markers": MARKER_ARRAY,
    "image/compressed": COMPRESSED_IMAGE,
    "image/annotations": IMAGE_MARKER,
    "gestures": STRING,
    "events": STRING,
    "automaton": STRING,
    "commands": STRING,
    "latency": STRING,
    "robot/pose": POSE_STAMPED,
    "robot/path": PATH,
    "map": OCCUPANCY_GRID,
}

# Markers: the operator in the codec's orange, everyone else grey. They vanish after half a
# second unless refreshed, and each array starts with DELETEALL, so nobody lingers.
_OTHER_COLOR = (0.6, 0.6, 0.6, 1.0)

#: A path point is kept once the robot has moved this far (m) or turned this much (rad)
#: since the last one, and the path holds at most _PATH_POINTS of them (older ones thinned).
_PATH_STEP_M = 0.05
_PATH_STEP_RAD = 0.2
_PATH_POINTS = 4000
#: The path goes out at most once a second of media time (and on the run's last record): it
#: is the one message that grows, and every frame would cost a bag O(n²) bytes.
_PATH_EVERY_S = 1.0


@dataclass(frozen=True)
class RosMessage:
    """One message of a session: its topic, its ROS 2 type, the message."""

    topic: str
    msgtype: str
    message: IdlStruct


def _canonical_type(name: str) -> str:
    """``std_msgs.msg.String``, ``std_msgs/String``, ``std_msgs::msg::String`` → ``std_msgs/msg/String``."""
    parts = [p for p in name.strip().replace("::", "/").replace(".", "/").split("/") if p]
    if len(parts) == 2:
        parts.insert(1, "msg")
    return "/".join(parts)


def operator_index(skeletons: Sequence[Skeleton], operator: Skeleton | None) -> int | None:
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


class SessionTopics:
    """Turns a run's records into its ROS 2 messages, one frame at a time.

    It keeps what makes the messages of a frame depend on the ones before: the last event
    and automaton report (only changes are sent), the command sequence number, the robot's
    path and the version of the map last sent. ``namespace`` prefixes wigwag's own topics;
    ``jpeg_quality`` (1–100) is the images'; ``where`` names the recording or server in
    warnings. One instance per output: two outputs need two, each with its own history.
    """

    def __init__(self, *, namespace: str = "/wigwag", jpeg_quality: int = 80, where: str = "session") -> None:
        if not 1 <= jpeg_quality <= 100:
            raise ConfigError(f"jpeg_quality must be 1 to 100, got {jpeg_quality}")
        self.namespace = resolve_topic(namespace.rstrip("/") or "/", namespace="/")
        self.jpeg_quality = jpeg_quality
        self.where = where
        self._last_event: tuple[str, float] | None = None
        self._last_automaton: dict[str, Any] | None = None
        self._seq = 0
        self._path: list[tuple[float, float, float]] = []
        self._path_grew = False
        self._path_sent_t = -math.inf
        self._map_version: int | None = None

    def topic(self, name: str) -> str:
        """The full name of one of wigwag's own topics (a key of :data:`WIGWAG_TOPICS`)."""
        return f"{self.namespace.rstrip('/')}/{name}"

    def topics(self) -> dict[str, str]:
        """Every fixed topic a session may carry, by full name, with its ROS 2 type (not the
        topics ``Publish`` commands name)."""
        return {self.topic(name): msgtype for name, msgtype in WIGWAG_TOPICS.items()} | {
            CMD_VEL: TWIST,
            GOAL_POSE: POSE_STAMPED,
        }

    def session(self, header: dict[str, Any]) -> RosMessage:
        """The session line (the recording's header) as its message."""
        return self._json("session", header)

    def messages(
        self, record: StageRecord, stamp_ns: int, *, images: bool = False, map_again: bool = False
    ) -> Iterator[RosMessage]:
        """The messages of one record stamped ``stamp_ns``; with ``images`` the frame's image
        too (encoding it as JPEG is the costly part, so a caller asks only when it is wanted);
        ``map_again`` as :meth:`robot_messages`."""
        frame = record.frame
        index = None if frame is None else frame.index
        if frame is not None:
            yield from self._skeletons(record, frame, stamp_ns)
            yield self._json(
                "gestures", gestures_message(frame.index, record.t, record.gestures, time_first=True)
            )
            if images and frame.image is not None:
                yield from self._image(frame.image, stamp_ns)
            # Not on the final record: it is no frame, and its "no event" is not an ending.
            yield from self._event(record.event, record.t, frame.index)
            if record.latency is not None and record.event is not None:
                # The event's delay, recognizer to wire (wigwag.latency), on the frame it began.
                delay = {"t": record.t, "frame": frame.index, "event": record.event.name, **record.latency}
                yield self._json("latency", delay)
        if record.automaton is not None:
            yield from self._automaton(record.automaton, record.t, index)
        for command in record.commands:
            yield from self._command(command, record, index, stamp_ns)
        yield from self.robot_messages(record, stamp_ns, map_again=map_again)

    def skip(self, record: StageRecord) -> None:
        """Follow a record without making its messages (nobody is watching): the robot's
        path still grows and the commands are still counted, so a viewer that comes later
        sees the whole path and the same sequence numbers as a recording; the map and the
        last event and automaton report are sent again to it."""
        self._seq += len(record.commands)
        if record.pose is not None and all(math.isfinite(v) for v in record.pose):
            self._path_grew |= self._extend_path(*record.pose)
        self._last_event = self._last_automaton = self._map_version = None

    def robot_messages(
        self, record: StageRecord, stamp_ns: int, *, map_again: bool = False
    ) -> Iterator[RosMessage]:
        """The robot's pose, its path when it grew (at most once a second), and the map when
        it changed (or with ``map_again``, for a viewer that just subscribed, path and map)."""
        stamp = time_from_ns(stamp_ns)
        if record.world is not None:
            grid, version = record.world
            if map_again or version != self._map_version:
                self._map_version = version
                message = occupancy_grid(grid.data, resolution=grid.resolution, origin=grid.origin, t=stamp)
                yield RosMessage(self.topic("map"), OCCUPANCY_GRID, message)
        if record.pose is None:
            return
        x, y, yaw = record.pose
        if not all(math.isfinite(v) for v in record.pose):
            return
        yield RosMessage(self.topic("robot/pose"), POSE_STAMPED, pose_stamped_from_pose(x, y, yaw, stamp))
        self._path_grew |= self._extend_path(x, y, yaw)
        due = record.final or record.t - self._path_sent_t >= _PATH_EVERY_S
        if (self._path_grew and due) or (map_again and self._path):
            self._path_grew, self._path_sent_t = False, record.t
            yield RosMessage(self.topic("robot/path"), PATH, path_from_poses(self._path, stamp))

    def _extend_path(self, x: float, y: float, yaw: float) -> bool:
        if self._path:
            lx, ly, lyaw = self._path[-1]
            turned = abs(math.remainder(yaw - lyaw, math.tau))
            if math.hypot(x - lx, y - ly) < _PATH_STEP_M and turned < _PATH_STEP_RAD:
                return False
        self._path.append((x, y, yaw))
        if len(self._path) > _PATH_POINTS:
            # Thin the older half, keep the recent half whole: bounded, and the shape stays.
            half = len(self._path) // 2
            self._path = self._path[:half:2] + self._path[half:]
        return True

    def _json(self, name: str, value: dict[str, Any]) -> RosMessage:
        return RosMessage(self.topic(name), STRING, string_from_json(value, strict=False))

    def _skeletons(self, record: StageRecord, frame: Frame, stamp_ns: int) -> Iterator[RosMessage]:
        skeletons = record.skeletons
        operator = operator_index(skeletons, record.operator)
        yield self._json("skeletons", recorded_frame_line(record.t, frame.index, operator, skeletons))
        order = list(range(len(skeletons)))
        if operator is not None:
            order.remove(operator)
            order.insert(0, operator)
        placed = [skeletons[i] for i in order]
        stamp = time_from_ns(stamp_ns)
        for skeleton in placed:
            yield RosMessage(self.topic("keypoints"), POSE_ARRAY, pose_array_from_skeleton(skeleton, stamp))
        markers = marker_array_from_skeletons(placed, stamp, other_color=_OTHER_COLOR, delete_all=True)
        yield RosMessage(self.topic("markers"), MARKER_ARRAY, markers)
        if frame.image is not None:
            height, width = frame.image.shape[:2]
            size = (int(width), int(height))
        else:
            size = next((s.image_size for s in skeletons if s.image_size), None) or (640, 480)
        annotations = image_marker_from_skeletons(placed, stamp, size=size, other_color=_OTHER_COLOR)
        yield RosMessage(self.topic("image/annotations"), IMAGE_MARKER, annotations)

    def _event(self, event: Event | None, t: float, index: int) -> Iterator[RosMessage]:
        key = None if event is None else (event.name, event.since)
        if key == self._last_event:
            return
        self._last_event = key
        yield self._json("events", event_change_line(t, index, event))

    def _automaton(self, report: dict[str, Any], t: float, index: int | None) -> Iterator[RosMessage]:
        # "Still in state s" every frame says nothing new; anything else (an accepted or
        # refused input, an ended task, a new state) is sent.
        last = self._last_automaton
        if last is not None and report == {"state": last.get("state")}:
            return
        self._last_automaton = report
        yield self._json("automaton", automaton_line(t, index, report))

    def _command(
        self, command: Command, record: StageRecord, index: int | None, stamp_ns: int
    ) -> Iterator[RosMessage]:
        line = command_line(record.t, index, self._seq, record.final, command)
        self._seq += 1
        yield RosMessage(self.topic("commands"), STRING, string_from_json(line, strict=False))
        if isinstance(command, Publish):
            yield from self._publish(command)
            return
        # Velocity and Stop go on cmd_vel too, a goal with coordinates on goal_pose, a Cancel
        # (or a goal by waypoint name) on the commands topic only.
        message: IdlStruct
        try:
            if isinstance(command, Velocity | Stop):
                topic, msgtype, message = CMD_VEL, TWIST, twist_from_command(command)
            elif isinstance(command, NavigateTo) and command.x is not None and command.y is not None:
                goal = pose_stamped_from_navigate(command, time_from_ns(stamp_ns), frame_id=MAP_FRAME)
                topic, msgtype, message = GOAL_POSE, POSE_STAMPED, goal
            else:
                return
        except ValueError as err:
            # The codec's guard: no NaN reaches a robot's topic, so none is sent on one.
            logger.warning("%s: %s; on the commands topic only", self.where, err)
            return
        yield RosMessage(topic, msgtype, message)

    def _publish(self, command: Publish) -> Iterator[RosMessage]:
        if _canonical_type(command.type) != STRING:
            logger.debug("%s: %s on %s kept as JSON only", self.where, command.type, command.topic)
            return
        data = command.data
        if isinstance(data, dict) and set(data) <= {"data"}:
            data = data.get("data", "")
        if data is None:
            data = ""
        if not isinstance(data, str):
            logger.warning("%s: std_msgs/String data must be text, got %r; JSON only", self.where, data)
            return
        try:
            topic = resolve_topic(command.topic, namespace="/")
        except ConfigError as err:
            logger.warning("%s: %s; kept as JSON only", self.where, err)
            return
        yield RosMessage(topic, STRING, String(data=data))

    def _image(self, image: np.ndarray, stamp_ns: int) -> Iterator[RosMessage]:
        try:
            ok, jpeg = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        except cv2.error:
            ok = False
        if not ok:
            logger.warning("%s: could not encode a %s image as JPEG; skipped", self.where, image.shape)
            return
        message = compressed_image(np.asarray(jpeg).reshape(-1).tobytes(), time_from_ns(stamp_ns))
        yield RosMessage(self.topic("image/compressed"), COMPRESSED_IMAGE, message)
