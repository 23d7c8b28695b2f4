"""What a wigwag recording holds, shared by its writer and its readers: the JSON format
version, the ROS 2 message types of its topics, and the rosbags type store that supplies
their definitions (for the bag's schemas) and reads them back."""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = [
    "COMPRESSED_IMAGE",
    "FORMAT",
    "IMAGE_MARKER",
    "MARKER_ARRAY",
    "OCCUPANCY_GRID",
    "PATH",
    "POSE_ARRAY",
    "POSE_STAMPED",
    "STRING",
    "TWIST",
    "deserialize",
    "typestore",
]

#: Version of the JSON carried on the wigwag topics; readers refuse newer ones.
FORMAT = 1

STRING = "std_msgs/msg/String"
TWIST = "geometry_msgs/msg/Twist"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_ARRAY = "geometry_msgs/msg/PoseArray"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
IMAGE_MARKER = "visualization_msgs/msg/ImageMarker"
PATH = "nav_msgs/msg/Path"
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"


@cache
def typestore() -> Typestore:
    """rosbags' ROS 2 Humble type store."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def deserialize(raw: bytes, msgtype: str) -> Any:
    """The ``msgtype`` message in CDR bytes ``raw``; ValueError when they are not one."""
    from rosbags.serde import SerdeError

    try:
        return typestore().deserialize_cdr(raw, msgtype)
    except SerdeError as err:
        raise ValueError(f"not a {msgtype}: {err}") from err
