"""The ROS 2 QoS profiles wigwag's topics use, as plain data (no DDS import).

Matching follows DDS: a reliable writer serves best-effort readers but not the reverse, and
a transient-local writer serves volatile readers (late joiners get its last ``depth``
samples only when both sides are transient local).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["COMMANDS", "LATCHED", "SENSOR_DATA", "QosProfile"]


@dataclass(frozen=True)
class QosProfile:
    """History depth (keep last), reliability and durability of one topic end."""

    depth: int
    reliable: bool = True
    transient_local: bool = False

    def __post_init__(self) -> None:
        if self.depth < 1:
            raise ValueError(f"QoS history depth must be at least 1, got {self.depth}")


#: ROS 2's default profile: reliable, volatile, keep last 10. For commands (``cmd_vel``,
#: ``goal_pose``, gestures), where a lost sample means a missed command.
COMMANDS = QosProfile(depth=10)

#: ROS 2's sensor-data profile: best effort, volatile, keep last 5. For keypoints and
#: images, where a late sample is worth less than the next one.
SENSOR_DATA = QosProfile(depth=5, reliable=False)

#: Reliable, transient local, keep last 1, like ``/map`` or a robot state: a subscriber that
#: joins later still receives the last value.
LATCHED = QosProfile(depth=1, transient_local=True)
