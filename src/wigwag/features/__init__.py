"""Feature functions: skeletons in, numpy arrays out. Pure, and joints are named."""

from wigwag.features.arm_angles import (
    ARM_ANGLE_NAMES,
    arm_angles,
    arm_angles_from_joints,
    arm_joints_for_angles,
    joint_angle,
)
from wigwag.features.hand import (
    FEATURE_SETS,
    FINGERS,
    SHAPE_FEATURE_NAMES,
    feature_vector,
    finger_code,
    finger_margins,
    finger_states,
    finger_states_from_angles,
    hand_points,
    hand_shape_features,
    palm_facing,
    palm_size,
    pointing_side,
    takahashi_features,
)

__all__ = [
    "ARM_ANGLE_NAMES",
    "FEATURE_SETS",
    "FINGERS",
    "SHAPE_FEATURE_NAMES",
    "arm_angles",
    "arm_angles_from_joints",
    "arm_joints_for_angles",
    "feature_vector",
    "finger_code",
    "finger_margins",
    "finger_states",
    "finger_states_from_angles",
    "hand_points",
    "hand_shape_features",
    "joint_angle",
    "palm_facing",
    "palm_size",
    "pointing_side",
    "takahashi_features",
]
