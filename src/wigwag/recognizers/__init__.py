"""Recognizers: features in, gestures out, each with a confidence and the answer "nothing"."""

from wigwag.recognizers.angle_templates import (
    AngleTemplates,
    GestureSetFile,
    angle_row,
    literal_figure20_classify,
)
from wigwag.recognizers.arm_pose import ArmPoseRecognizer
from wigwag.recognizers.finger_code import FingerCodeFile, FingerCodeRecognizer

__all__ = ["AngleTemplates", "ArmPoseRecognizer", "GestureSetFile", "angle_row", "literal_figure20_classify"]
__all__ += ["FingerCodeFile", "FingerCodeRecognizer"]
