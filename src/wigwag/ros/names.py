"""ROS 2 names and the DDS names they become on the wire.

ROS 2 prefixes topic names with ``rt/`` and puts message types in an extra ``dds_`` module
with a trailing underscore: ``/cmd_vel`` of ``geometry_msgs/msg/Twist`` is the DDS topic
``rt/cmd_vel`` of type ``geometry_msgs::msg::dds_::Twist_``. Plain Python, no DDS import.
"""

from __future__ import annotations

import re

from wigwag.errors import ConfigError

__all__ = ["dds_topic_name", "dds_type_name", "resolve_topic", "ros_type_name"]

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_DDS_TYPE = re.compile(r"(?P<pkg>\w+)::(?P<kind>msg|srv|action)::dds_::(?P<name>\w+)_")


def _check_tokens(name: str, what: str) -> list[str]:
    tokens = name.strip("/").split("/") if name.strip("/") else []
    for token in tokens:
        if not _TOKEN.fullmatch(token):
            raise ConfigError(
                f"invalid ROS {what} {name!r}: {token!r} must be letters, digits and underscores, "
                "not starting with a digit, with single slashes between parts"
            )
    if "__" in name:
        raise ConfigError(f"invalid ROS {what} {name!r}: ROS 2 forbids double underscores")
    return tokens


def resolve_topic(name: str, *, namespace: str = "/") -> str:
    """The fully qualified ROS name: ``"cmd_vel"`` in ``"/robot1"`` is ``"/robot1/cmd_vel"``;
    an absolute name (``"/cmd_vel"``) ignores the namespace. Private names (``~``) need a
    node, so they are refused, as are malformed ones."""
    if not name or name.startswith("~") or name.endswith("/"):
        raise ConfigError(
            f"invalid ROS topic name {name!r}: must be non-empty, not private (~), no trailing /"
        )
    if not namespace.startswith("/"):
        raise ConfigError(f"invalid ROS namespace {namespace!r}: must start with /")
    ns_tokens = _check_tokens(namespace, "namespace")
    tokens = _check_tokens(name, "topic name")
    if name.startswith("/"):
        return "/" + "/".join(tokens)
    return "/" + "/".join(ns_tokens + tokens)


def dds_topic_name(name: str, *, namespace: str = "/") -> str:
    """The DDS topic ROS 2 uses for a topic: ``"/cmd_vel"`` → ``"rt/cmd_vel"``."""
    return "rt" + resolve_topic(name, namespace=namespace)


def dds_type_name(ros_type: str) -> str:
    """``"geometry_msgs/msg/Twist"`` → ``"geometry_msgs::msg::dds_::Twist_"``."""
    parts = ros_type.split("/")
    if len(parts) != 3 or not all(_TOKEN.fullmatch(p) for p in parts):
        raise ConfigError(f"invalid ROS type name {ros_type!r}: expected package/msg/Type")
    pkg, kind, name = parts
    return f"{pkg}::{kind}::dds_::{name}_"


def ros_type_name(dds_type: str) -> str:
    """``"geometry_msgs::msg::dds_::Twist_"`` → ``"geometry_msgs/msg/Twist"``."""
    match = _DDS_TYPE.fullmatch(dds_type)
    if match is None:
        raise ConfigError(f"{dds_type!r} is not a ROS 2 DDS type name (package::msg::dds_::Type_)")
    return f"{match['pkg']}/{match['kind']}/{match['name']}"
