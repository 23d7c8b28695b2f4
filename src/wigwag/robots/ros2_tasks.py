"""What ``Ros2Robot`` hands back and keeps track of: the Task of a navigation goal, a
Publish waiting for a subscriber, and the message a Publish's data makes."""

from __future__ import annotations

import difflib
import math
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from cyclonedds.idl import IdlStruct

from wigwag.robots.base import Goal, RobotTask
from wigwag.ros.link import GoalHandle, TopicWriter
from wigwag.ros.messages import message_type
from wigwag.types import TaskStatus

__all__ = ["PendingPublish", "Ros2NavigationTask", "Ros2Task", "message_from_data"]


class Ros2Task(RobotTask):
    """The handle of one action sent over ROS 2."""

    backend = "ros2"


class Ros2NavigationTask(Ros2Task):
    """A goal sent to the robot's navigation. ``feedback`` holds ``goal``,
    ``distance_remaining`` (metres, straight line from the latest odometry; NaN before
    any), ``navigation_time`` (caller seconds) and ``judged_by`` (``"odometry"`` or
    ``"action"``). Cancelling it sends a zero Twist."""

    def __init__(
        self,
        goal: Goal,
        waypoint: str | None,
        started: float,
        handle: GoalHandle | None = None,
        on_cancel: Callable[[Ros2NavigationTask], None] | None = None,
    ) -> None:
        self.target = waypoint if waypoint is not None else f"({goal[0]:.2f}, {goal[1]:.2f})"
        super().__init__(f"navigate to {self.target}", status=TaskStatus.ACTIVE)
        self.goal = goal
        self.waypoint = waypoint
        self.started = started
        self.handle = handle
        self._on_cancel = on_cancel
        x, y, yaw = goal
        self._feedback = {
            "goal": {"x": x, "y": y, "yaw": yaw, "waypoint": waypoint},
            "distance_remaining": math.nan,
            "navigation_time": 0.0,
            "judged_by": "odometry",
        }

    def cancel(self) -> None:
        if self.done:
            return
        self._finish(TaskStatus.CANCELLED, "cancelled")
        if self.handle is not None:
            self.handle.cancel()
        if self._on_cancel is not None:
            self._on_cancel(self)


class PendingPublish:
    """A Publish written once its topic has a subscriber, or once ``publish_wait`` is over."""

    def __init__(self, task: Ros2Task, writer: TopicWriter, topic: str, message: IdlStruct, since: float):
        self.task = task
        self.writer = writer
        self.topic = topic
        self.message = message
        self.since = since


# --- Messages from data ------------------------------------------------------------------


def _ros_type_name(name: str) -> str:
    """``std_msgs.msg.String`` (the spelling of seed 001's automata) →
    ``std_msgs/msg/String``."""
    name = name.strip()
    if "/" not in name and "." in name:
        name = name.replace(".", "/")
    return name


def _struct_type(hint: Any) -> type[IdlStruct] | None:
    return hint if isinstance(hint, type) and issubclass(hint, IdlStruct) else None


def _sequence_struct(hint: Any) -> type[IdlStruct] | None:
    """The element type of a sequence (or array) of structs, else None."""
    if typing.get_origin(hint) is not typing.Annotated:
        return None
    args = typing.get_args(typing.get_args(hint)[0])
    return _struct_type(args[0]) if args else None


def _build(msg_type: type[IdlStruct], data: Any, path: str) -> IdlStruct:
    hints = typing.get_type_hints(msg_type, include_extras=True)
    if data is None:
        return msg_type()
    if isinstance(data, str):
        if set(hints) == {"data"} and hints["data"] is str:
            return msg_type(**{"data": data})
        raise ValueError(f"{path} takes a mapping of its fields ({', '.join(hints)}), not {data!r}")
    if not isinstance(data, Mapping):
        raise ValueError(f"{path} takes a mapping of its fields ({', '.join(hints)}), not {data!r}")
    values: dict[str, Any] = {}
    for key, value in data.items():
        if key not in hints:
            close = difflib.get_close_matches(str(key), hints, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"{path} has no field {key!r}{hint} (fields: {', '.join(hints)})")
        struct, element = _struct_type(hints[key]), _sequence_struct(hints[key])
        if struct is not None:
            values[key] = _build(struct, value, f"{path}.{key}")
        elif element is not None and isinstance(value, Sequence) and not isinstance(value, str):
            values[key] = [_build(element, item, f"{path}.{key}[{i}]") for i, item in enumerate(value)]
        else:
            values[key] = value
    return msg_type(**values)


def message_from_data(type_name: str, data: Any) -> IdlStruct:
    """A message of ``type_name`` (``"std_msgs/msg/String"``, ``"std_msgs/String"`` or
    ``"std_msgs.msg.String"``) from ``data``: a mapping of fields (nested mappings for
    nested messages, lists of mappings for sequences of them), a plain string for a type
    whose only field is ``data`` (``std_msgs/String``), or None for the defaults.

    Raises ConfigError for an unknown type and ValueError, naming the field, for data
    that does not fit (an unknown field, or a value of the wrong kind)."""
    msg_type = message_type(_ros_type_name(type_name))
    message = _build(msg_type, data, _ros_type_name(type_name))
    try:
        message.serialize()  # the only complete check of every field's type and range
    except Exception as err:  # cyclonedds raises struct.error, TypeError, ... per field
        raise ValueError(f"{type_name} cannot hold {data!r}: {err}") from err
    return message
