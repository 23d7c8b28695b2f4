"""The ROS 2 robot's options: what each means (:class:`Ros2Options`, the declaration its
options model and ``docs/robot_options.md`` are read from) and the checks of their values
that the model cannot make (BackendError naming the option)."""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Annotated, Any

from cyclonedds.idl import IdlStruct

from wigwag.config import positive_option
from wigwag.errors import BackendError, ConfigError
from wigwag.robots.base import Goal, Option
from wigwag.robots.ros2_tasks import message_from_data
from wigwag.ros.link import BACKENDS
from wigwag.ros.names import resolve_topic
from wigwag.values import check_domain_id

__all__ = [
    "Ros2Options",
    "check_backend",
    "check_domain",
    "check_frames",
    "check_publishers",
    "check_waypoints",
    "optional_positive",
    "positive",
    "resolved_topics",
]


@dataclass(frozen=True, kw_only=True)
class Ros2Options:
    """The keyword options of ``Ros2Robot``, each with its meaning and default."""

    namespace: Annotated[
        str,
        Option(
            "ROS namespace of the robot's topics (`/robot1`); relative topics resolve in it, "
            "absolute ones (`/led`) do not."
        ),
    ] = "/"
    cmd_vel_topic: Annotated[str, Option("Where Twists go.")] = "cmd_vel"
    stamped: Annotated[bool, Option("TwistStamped (header: time and `base_frame`) instead of Twist.")] = False
    goal_topic: Annotated[
        str, Option("Where navigation goals go (PoseStamped; Nav2's bt_navigator follows it).")
    ] = "goal_pose"
    odom_topic: Annotated[str, Option("Odometry the robot's state and arrival are read from.")] = "odom"
    map_frame: Annotated[str, Option("Frame id of the goals (and of the waypoints' coordinates).")] = "map"
    base_frame: Annotated[str, Option("Frame id of a TwistStamped's header.")] = "base_link"
    max_linear: Annotated[float, Option("Clamp on every Twist's linear components (m/s).")] = 0.5
    max_angular: Annotated[float, Option("Clamp on every Twist's angular components (rad/s).")] = 1.5
    rate_limit: Annotated[
        float | None,
        Option(
            "At most this many Twists per second (null: every command); the latest held one "
            "goes out when the interval has passed."
        ),
    ] = None
    waypoints: Annotated[
        Mapping[str, Sequence[float]] | None,
        Option(
            "Names → `[x, y]` or `[x, y, yaw]` in `map_frame`: the goals an automaton's or "
            "macro's `go_to B` means. Without them a goal by name fails."
        ),
    ] = None
    goal_tolerance: Annotated[
        float, Option("Distance (m) of odometry from a goal that counts as arrived.")
    ] = 0.25
    yaw_tolerance: Annotated[
        float, Option("Heading error (rad) that counts as arrived for a goal with a yaw.")
    ] = 0.25
    goal_timeout: Annotated[
        float | None, Option("Seconds after which a goal not yet reached fails (null: never).")
    ] = None
    publishers: Annotated[
        Mapping[str, str] | None,
        Option(
            "Topics → message type names (`/control_arm: std_msgs/String`) opened at start, so "
            "subscribers have discovered them before the first message."
        ),
    ] = None
    publish_wait: Annotated[
        float,
        Option(
            "Seconds a message on a topic nobody subscribes to waits for a subscriber; then it "
            "is sent anyway and the action fails, saying nobody listened."
        ),
    ] = 1.0
    domain_id: Annotated[int | None, Option("DDS domain (null: `ROS_DOMAIN_ID`, else 0).")] = None
    discovery: Annotated[
        str | None,
        Option(
            "How far DDS discovery reaches: `localhost`, `subnet`, `'off'` (quoted) or "
            "`system_default` (null: `ROS_AUTOMATIC_DISCOVERY_RANGE`)."
        ),
    ] = None
    static_peers: Annotated[
        Sequence[str], Option("Addresses also to discover nodes on (default: `ROS_STATIC_PEERS`).")
    ] = ()
    backend: Annotated[str, Option("`dds`, `rclpy`, or `auto` (rclpy when importable, else DDS).")] = "auto"


def positive(name: str, value: Any) -> float:
    return float(positive_option("ros2 robot", name, value, error=BackendError) or 0.0)


def optional_positive(name: str, value: Any) -> float | None:
    return positive_option("ros2 robot", name, value, optional=True, error=BackendError)


def check_backend(options: Ros2Options) -> None:
    """``stamped`` is a bool and ``backend`` one of :data:`~wigwag.ros.link.BACKENDS`."""
    if not isinstance(options.stamped, bool):
        raise BackendError(f"ros2 robot: stamped must be true or false, got {options.stamped!r}")
    if options.backend not in BACKENDS:
        close = difflib.get_close_matches(str(options.backend), BACKENDS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise BackendError(
            f"ros2 robot: unknown backend {options.backend!r}{hint} (one of {', '.join(BACKENDS)})"
        )


def check_domain(domain_id: int | None) -> int | None:
    """The ``domain_id`` option checked (None stays None: the link reads ``ROS_DOMAIN_ID``)."""
    try:
        return None if domain_id is None else check_domain_id(domain_id)
    except ValueError as err:
        raise BackendError(f"ros2 robot: domain_id {err}") from None


def resolved_topics(options: Ros2Options) -> dict[str, str]:
    """The robot's own topics (``cmd_vel_topic``, ``goal_topic``, ``odom_topic``) resolved
    in its namespace."""
    topics = {
        "cmd_vel_topic": options.cmd_vel_topic,
        "goal_topic": options.goal_topic,
        "odom_topic": options.odom_topic,
    }
    try:
        resolve_topic("x", namespace=options.namespace)
        return {key: resolve_topic(value, namespace=options.namespace) for key, value in topics.items()}
    except ConfigError as err:
        raise BackendError(f"ros2 robot: {err}") from err


def check_frames(options: Ros2Options) -> None:
    for key, frame in {"map_frame": options.map_frame, "base_frame": options.base_frame}.items():
        if not isinstance(frame, str) or not frame:
            raise BackendError(f"ros2 robot: {key} must be a non-empty frame id, got {frame!r}")


def check_waypoints(waypoints: Mapping[str, Sequence[float]] | None) -> dict[str, Goal]:
    """The ``waypoints`` option as goals by name."""
    checked: dict[str, Goal] = {}
    if waypoints is None:
        return checked
    if not isinstance(waypoints, Mapping):
        raise BackendError(f"ros2 robot: waypoints must map names to (x, y[, yaw]), got {waypoints!r}")
    for name, pose in waypoints.items():
        values = list(pose) if isinstance(pose, Sequence) and not isinstance(pose, str) else None
        if (
            values is None
            or len(values) not in (2, 3)
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
            or not all(math.isfinite(v) for v in values)
        ):
            raise BackendError(f"ros2 robot: waypoints[{name!r}] must be finite (x, y[, yaw]), got {pose!r}")
        checked[str(name)] = (
            float(values[0]),
            float(values[1]),
            float(values[2]) if len(values) == 3 else None,
        )
    return checked


def check_publishers(
    publishers: Mapping[str, str] | None, namespace: str, cmd_vel: str
) -> dict[str, IdlStruct]:
    """The ``publishers`` option: each topic with an example of its type (cmd_vel refused)."""
    if publishers is not None and not isinstance(publishers, Mapping):
        raise BackendError(f"ros2 robot: publishers must map topics to type names, got {publishers!r}")
    opened: dict[str, IdlStruct] = {}
    for topic, type_name in (publishers or {}).items():
        try:
            opened[topic] = message_from_data(type_name, None)
            if resolve_topic(topic, namespace=namespace) == cmd_vel:
                raise ConfigError("that is cmd_vel, which only Velocity commands drive")
        except ConfigError as err:
            raise BackendError(f"ros2 robot: publishers[{topic!r}]: {err}") from err
    return opened
