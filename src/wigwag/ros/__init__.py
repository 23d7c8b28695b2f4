"""ROS 2 on the wire without a ROS install: ROS 2 messages over Cyclone DDS.

ROS 2 is DDS underneath. With the ``cyclonedds`` package, wigwag publishes and subscribes
under ROS 2's own names (topic ``rt/cmd_vel``, type ``geometry_msgs::msg::dds_::Twist_``,
plain CDR), so ROS 2 nodes on the same ``ROS_DOMAIN_ID`` see ordinary topics.

- ``wigwag.ros.messages``: the message types (IDL structs matching ROS 2 Humble).
- ``wigwag.ros.transport``: ``DdsTransport`` with publishers and subscriptions.
- ``wigwag.ros.codec``: commands and skeletons to messages, and back.

Those three import ``cyclonedds``; this package and the names, QoS and network helpers
re-exported here do not, so ``import wigwag.ros`` works without it.
"""

from __future__ import annotations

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
