"""Pose estimators: frames in, skeletons out."""

from __future__ import annotations

from wigwag.estimators.base import ESTIMATORS, Estimator, PassThrough, create_estimator
from wigwag.estimators.mediapipe_solutions import MediaPipeHands, MediaPipePose
from wigwag.estimators.multi_pose import MultiPose, pose_estimator
from wigwag.estimators.parallel_hands import ParallelHands

__all__ = [
    "ESTIMATORS",
    "Estimator",
    "MediaPipeHands",
    "MediaPipePose",
    "MultiPose",
    "ParallelHands",
    "PassThrough",
    "create_estimator",
    "pose_estimator",
]
