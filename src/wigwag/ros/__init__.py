"""ROS 2 on the wire without a ROS install: ROS 2 messages over Cyclone DDS.

ROS 2 is DDS underneath. With the ``cyclonedds`` package, wigwag publishes and subscribes
under ROS 2's own names (topic ``rt/cmd_vel``, type ``geometry_msgs::msg::dds_::Twist_``,
plain CDR), so ROS 2 nodes on the same ``ROS_DOMAIN_ID`` see ordinary topics.

- ``wigwag.ros.messages``: the message types (IDL structs matching ROS 2 Humble).
- ``wigwag.ros.transport``: ``DdsTransport`` with publishers and subscriptions.
- ``wigwag.ros.codec``: commands and skeletons to messages, and back.

Those three import ``cyclonedds``; this package and the names, QoS and network helpers
re-exported here do not, so ``import wigwag.ros`` works without it. ``pose_cdr`` is the
fast CDR of a skeleton's PoseArray; ``link`` is how the ROS 2 robot reaches its base (over
DDS), and ``rclpy_backend`` its link through rclpy. ``receipts`` reads Twists in a child
process and stamps each arrival on the machine's monotonic clock (the command's delay on
the wire, as ``benchmarks/bench_latency.py --dds`` measures it).

This package is the wire only and imports nothing of wigwag but JSON lines (``codec``) and
the base modules: what is built on it lives with its concern, the recordings in
:mod:`wigwag.bags`, the live view in :mod:`wigwag.foxglove` and the guard node in
:mod:`wigwag.nodes.guard` (``tests/test_imports.py`` checks it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from wigwag.lazy_exports import lazy_exports

if TYPE_CHECKING:
    from wigwag.ros.names import dds_topic_name, dds_type_name, resolve_topic, ros_type_name
    from wigwag.ros.network import domain_id_from_env, loopback_config
    from wigwag.ros.qos import COMMANDS, LATCHED, SENSOR_DATA, QosProfile

__all__ = [
    "COMMANDS",
    "LATCHED",
    "SENSOR_DATA",
    "QosProfile",
    "dds_topic_name",
    "dds_type_name",
    "domain_id_from_env",
    "loopback_config",
    "resolve_topic",
    "ros_type_name",
]

#: Names re-exported here, imported on first access (a spec that checks a topic name
#: needs ``names`` alone), with the module holding each.
_LAZY = {
    "COMMANDS": "wigwag.ros.qos",
    "LATCHED": "wigwag.ros.qos",
    "SENSOR_DATA": "wigwag.ros.qos",
    "QosProfile": "wigwag.ros.qos",
    "dds_topic_name": "wigwag.ros.names",
    "dds_type_name": "wigwag.ros.names",
    "domain_id_from_env": "wigwag.ros.network",
    "loopback_config": "wigwag.ros.network",
    "resolve_topic": "wigwag.ros.names",
    "ros_type_name": "wigwag.ros.names",
}


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)
