"""Feature functions: skeletons in, numpy arrays out. Pure, and joints are named."""

from wigwag.features.arm_angles import (
    ARM_ANGLE_NAMES,
    arm_angles,
    arm_angles_from_joints,
    arm_joints_for_angles,
    joint_angle,
)

__all__ = [
    "ARM_ANGLE_NAMES",
    "arm_angles",
    "arm_angles_from_joints",
    "arm_joints_for_angles",
    "joint_angle",
]
