"""How ``Ros2Robot`` reaches a robot: writers, odometry and goals through one middleware.

Two links keep the :class:`RobotLink` contract: :class:`DdsLink`, ROS 2 topics over Cyclone
DDS (:mod:`wigwag.ros.transport`, no ROS install needed), and ``RclpyLink``
(:mod:`wigwag.ros.rclpy_backend`), which adds Nav2's ``navigate_to_pose`` action.
:func:`open_link` chooses one at start.
"""

from __future__ import annotations

import importlib.util
import logging
from dataclasses import dataclass
from typing import Any, Protocol

from cyclonedds.idl import IdlStruct

from wigwag.errors import BackendError
from wigwag.ros.messages import Odometry, PoseStamped
from wigwag.ros.network import DiscoveryScope
from wigwag.ros.qos import COMMANDS, SENSOR_DATA
from wigwag.ros.transport import DdsTransport
from wigwag.types import TaskStatus

__all__ = [
    "BACKENDS",
    "DdsLink",
    "GoalHandle",
    "LinkTopics",
    "RobotLink",
    "TopicGoal",
    "TopicWriter",
    "open_link",
    "rclpy_available",
    "uses_rclpy",
]

# The robot's own logger: its warnings read as they did before the link had a module.
logger = logging.getLogger("wigwag.robots.ros2")

#: The values of ``Ros2Robot(backend=...)``: rclpy when importable ("auto"), or forced.
BACKENDS = ("auto", "dds", "rclpy")


class TopicWriter(Protocol):
    """One topic's writer, as a link gives it."""

    @property
    def subscriber_count(self) -> int: ...

    def publish(self, message: Any) -> None: ...


class GoalHandle(Protocol):
    """A navigation goal as the link knows it: ``result`` is None while running or unknown."""

    @property
    def result(self) -> tuple[TaskStatus, str] | None: ...

    def cancel(self) -> None: ...


class RobotLink(Protocol):
    """What ``Ros2Robot`` needs from a middleware: writers, odometry, goals."""

    kind: str

    def writer(self, topic: str, msg_type: type[IdlStruct]) -> TopicWriter: ...

    def take_odometry(self) -> list[Odometry]: ...

    @property
    def odometry_publisher_count(self) -> int: ...

    def navigate(self, goal: PoseStamped) -> GoalHandle: ...

    def poll(self) -> None: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class LinkTopics:
    """Where a link opens the robot's topics: its namespace (relative topic names resolve
    in it), its DDS domain (None: ``ROS_DOMAIN_ID``, else 0), where goals go and where
    odometry comes from."""

    namespace: str
    domain_id: int | None
    goal_topic: str
    odom_topic: str


class TopicGoal:
    """A goal sent on ``goal_pose``: the topic reports nothing back, and cannot cancel."""

    result: tuple[TaskStatus, str] | None = None

    def cancel(self) -> None:
        pass


class DdsLink:
    """ROS 2 topics over Cyclone DDS (``wigwag.ros.transport``), no ROS install needed."""

    kind = "dds"

    def __init__(self, topics: LinkTopics, *, discovery: DiscoveryScope | None = None) -> None:
        self._dds = DdsTransport(domain_id=topics.domain_id, namespace=topics.namespace, discovery=discovery)
        try:
            # Made now, so discovery is done by the time the first goal goes out.
            self._goal = self._dds.publisher(topics.goal_topic, PoseStamped, qos=COMMANDS)
            # Best effort hears reliable and best-effort odometry publishers alike.
            self._odom = self._dds.subscription(topics.odom_topic, Odometry, qos=SENSOR_DATA)
        except BaseException:
            self._dds.close()
            raise

    def writer(self, topic: str, msg_type: type[IdlStruct]) -> TopicWriter:
        return self._dds.publisher(topic, msg_type, qos=COMMANDS)

    def take_odometry(self) -> list[Odometry]:
        return self._odom.take()

    @property
    def odometry_publisher_count(self) -> int:
        return self._odom.publisher_count

    def navigate(self, goal: PoseStamped) -> GoalHandle:
        if self._goal.subscriber_count == 0:
            logger.warning("ros2: nobody subscribes to %s; the goal may be lost", self._goal.topic)
        self._goal.publish(goal)
        return TopicGoal()

    def poll(self) -> None:
        pass

    def close(self) -> None:
        self._dds.close()


def rclpy_available() -> bool:
    """Whether ``rclpy`` (a sourced ROS 2) can be imported."""
    return importlib.util.find_spec("rclpy") is not None


def uses_rclpy(backend: str) -> bool:
    """Whether the ``backend`` option (one of :data:`BACKENDS`) means the rclpy link."""
    return backend == "rclpy" or (backend == "auto" and rclpy_available())


def open_link(backend: str, topics: LinkTopics, discovery: DiscoveryScope | None) -> RobotLink:
    """The link ``backend`` names: rclpy's (BackendError when it is forced and not
    importable) or the DDS one, reaching as far as ``discovery`` says."""
    if uses_rclpy(backend):
        if not rclpy_available():
            raise BackendError("ros2 robot: backend 'rclpy' needs a sourced ROS 2 (rclpy is not importable)")
        from wigwag.ros.rclpy_backend import RclpyLink

        link: RobotLink = RclpyLink(topics)
        return link
    return DdsLink(topics, discovery=discovery)
