"""``Ros2Robot``'s link through rclpy, with Nav2's ``navigate_to_pose`` action.

Chosen at start by ``Ros2Robot(backend="rclpy")``, or by ``"auto"`` when ``rclpy`` is
importable (a sourced ROS 2). Same topics and types as the DDS link; what it adds is the
action: a goal's Task then ends with the action's result (SUCCEEDED, ABORTED → FAILED,
CANCELED → CANCELLED) instead of the odometry approximation, and cancelling it cancels
Nav2's goal. When the action server is not up the goal goes on ``goal_pose`` instead, and
the Task is judged by odometry as over DDS.

UNTESTED: the machines this was written on have no ROS 2 install, so this module has
never been imported for real; ``tests/robots/test_ros2.py`` skips its test where rclpy is
missing. It follows rclpy's Humble API (``rclpy.create_node``, ``ActionClient``,
``send_goal_async`` / ``get_result_async``, ``spin_once(timeout_sec=0)``); treat the first
run on a ROS 2 machine as its test. Messages are built from wigwag's IDL structs by
copying fields of the same names into the rclpy classes.
"""

from __future__ import annotations

import dataclasses
import importlib
import logging
from typing import Any

try:
    import rclpy  # type: ignore[import-not-found]
    from rclpy.action import ActionClient  # type: ignore[import-not-found]
    from rclpy.qos import qos_profile_sensor_data  # type: ignore[import-not-found]
except ImportError as err:
    raise ImportError(f"{__name__} needs rclpy: source a ROS 2 installation first") from err

from cyclonedds.idl import IdlStruct

from wigwag.ros.link import LinkTopics, TopicGoal
from wigwag.ros.messages import Odometry, PoseStamped
from wigwag.ros.names import ros_type_name
from wigwag.types import TaskStatus

__all__ = ["RclpyLink", "from_rclpy", "to_rclpy"]

logger = logging.getLogger(__name__)

_MAX_CALLBACKS_PER_POLL = 20

# action_msgs/msg/GoalStatus
_STATUS = {
    4: (TaskStatus.SUCCEEDED, ""),
    5: (TaskStatus.CANCELLED, "cancelled"),
    6: (TaskStatus.FAILED, "aborted"),
}


def _rclpy_class(idl_type: type[IdlStruct]) -> Any:
    package, kind, name = ros_type_name(idl_type.__idl_typename__).split("/")
    return getattr(importlib.import_module(f"{package}.{kind}"), name)


def to_rclpy(message: IdlStruct) -> Any:
    """The rclpy message with the same fields as ``message``, recursively."""
    out = _rclpy_class(type(message))()
    for item in dataclasses.fields(message):  # type: ignore[arg-type]
        value = getattr(message, item.name)
        if isinstance(value, IdlStruct):
            value = to_rclpy(value)
        elif isinstance(value, list):
            value = [to_rclpy(v) if isinstance(v, IdlStruct) else v for v in value]
        setattr(out, item.name, value)
    return out


def from_rclpy(message: Any, idl_type: type[IdlStruct]) -> Any:
    """The wigwag IDL struct of ``idl_type`` with the fields of an rclpy ``message``."""
    hints = {f.name: f for f in dataclasses.fields(idl_type)}  # type: ignore[arg-type]
    values: dict[str, Any] = {}
    for name in hints:
        value = getattr(message, name)
        default = getattr(idl_type(), name)
        if isinstance(default, IdlStruct):
            value = from_rclpy(value, type(default))
        elif isinstance(default, list):
            value = list(value)
        values[name] = value
    return idl_type(**values)


class _Writer:
    def __init__(self, publisher: Any) -> None:
        self._publisher = publisher

    @property
    def subscriber_count(self) -> int:
        return int(self._publisher.get_subscription_count())

    def publish(self, message: Any) -> None:
        self._publisher.publish(to_rclpy(message))


class _ActionGoal:
    """A goal sent to ``navigate_to_pose``; ``result`` once the server has answered."""

    def __init__(self, future: Any) -> None:
        self._send = future
        self._handle: Any = None
        self._result: Any = None
        self._cancel_requested = False
        self._outcome: tuple[TaskStatus, str] | None = None

    @property
    def result(self) -> tuple[TaskStatus, str] | None:
        if self._outcome is not None:
            return self._outcome
        if self._handle is None and self._send.done():
            self._handle = self._send.result()
            if not self._handle.accepted:
                self._outcome = (TaskStatus.FAILED, "navigate_to_pose rejected the goal")
                return self._outcome
            self._result = self._handle.get_result_async()
            if self._cancel_requested:
                self._handle.cancel_goal_async()
        if self._result is not None and self._result.done():
            status = int(self._result.result().status)
            self._outcome = _STATUS.get(
                status, (TaskStatus.FAILED, f"navigate_to_pose ended with status {status}")
            )
        return self._outcome

    def cancel(self) -> None:
        self._cancel_requested = True
        if self._handle is not None:
            self._handle.cancel_goal_async()


class RclpyLink:
    """One rclpy node for one robot. Callbacks run only in ``poll()`` (``spin_once`` with
    no wait), which ``Ros2Robot.update`` calls every frame: nothing runs in a thread."""

    kind = "rclpy"

    def __init__(
        self, topics: LinkTopics, *, action_name: str = "navigate_to_pose", node_name: str = "wigwag_robot"
    ) -> None:
        self._owns_context = not rclpy.ok()
        if self._owns_context:
            rclpy.init() if topics.domain_id is None else rclpy.init(domain_id=topics.domain_id)
        self._node = rclpy.create_node(node_name, namespace=topics.namespace)
        self._odometry: list[Any] = []
        self._odom = self._node.create_subscription(
            _rclpy_class(Odometry), topics.odom_topic, self._odometry.append, qos_profile_sensor_data
        )
        self._goal = self._node.create_publisher(_rclpy_class(PoseStamped), topics.goal_topic, 10)
        nav2_actions = importlib.import_module("nav2_msgs.action")
        self._action_type = nav2_actions.NavigateToPose
        self._action = ActionClient(self._node, self._action_type, action_name)

    def writer(self, topic: str, msg_type: type[IdlStruct]) -> _Writer:
        return _Writer(self._node.create_publisher(_rclpy_class(msg_type), topic, 10))

    def take_odometry(self) -> list[Odometry]:
        messages, self._odometry[:] = list(self._odometry), []
        return [from_rclpy(m, Odometry) for m in messages]

    @property
    def odometry_publisher_count(self) -> int:
        return int(self._node.count_publishers(self._odom.topic_name))

    def navigate(self, goal: PoseStamped) -> _ActionGoal | TopicGoal:
        if not self._action.server_is_ready():
            logger.warning("ros2/rclpy: navigate_to_pose is not available; sending the goal on goal_pose")
            self._goal.publish(to_rclpy(goal))
            return TopicGoal()
        request = self._action_type.Goal()
        request.pose = to_rclpy(goal)
        return _ActionGoal(self._action.send_goal_async(request))

    def poll(self) -> None:
        # spin_once runs at most one callback; a frame may have several messages waiting.
        for _ in range(_MAX_CALLBACKS_PER_POLL):
            rclpy.spin_once(self._node, timeout_sec=0.0)

    def close(self) -> None:
        self._action.destroy()
        self._node.destroy_node()
        if self._owns_context:
            rclpy.shutdown()
