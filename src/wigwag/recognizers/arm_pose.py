"""The arm-gesture stage: operator skeleton → arm joints → angle templates or arm classifier."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wigwag.features.arm_angles import (
    ARM_ANGLE_NAMES,
    arm_angles_from_joints,
    image_arm_angle_row,
    pose_arm_angles,
    pose_arm_points,
    skeleton_arm_angles,
    skeleton_arm_points,
)
from wigwag.recognizers.angle_templates import AngleTemplates
from wigwag.recognizers.arm_classifier import ArmPoseClassifier
from wigwag.types import NOTHING, Gesture, Layout, Skeleton

__all__ = ["ArmPoseRecognizer"]


class ArmPoseRecognizer:
    """Classifies one skeleton per frame; missing joints (NaN) can only give "nothing".

    ``model`` is angle templates (a gesture-set YAML) or a trained
    :class:`ArmPoseClassifier` (``wigwag train poses.csv --out model.npz``).
    """

    def __init__(self, model: AngleTemplates | ArmPoseClassifier) -> None:
        self.model = model
        self.name = model.name if isinstance(model, AngleTemplates) else "arm_classifier"

    @property
    def classes_(self) -> list[str]:
        """The gestures it can answer (never ``none``: that class answers ``nothing``)."""
        if isinstance(self.model, AngleTemplates):
            return self.model.classes_
        return [str(c) for c in self.model.classes_ if c not in self.model.none_labels]

    def predict(self, layout: Layout, points: np.ndarray, world: np.ndarray | None = None) -> np.ndarray:
        """Names (``nothing`` included) for rows of image keypoints (N, J, 2) in ``layout``,
        one scale on both axes, and their 3D ``world`` keypoints when known (a dataset's rows)."""
        return self.decision(layout, points, world)[0]

    def decision(
        self, layout: Layout, points: np.ndarray, world: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Names and scores for the rows :meth:`predict` takes."""
        if isinstance(self.model, AngleTemplates):
            return self.model.decision(pose_arm_angles(layout, points, self.model.convention, world))
        return self.model.decision(pose_arm_points(layout, points, self.model.angles, world))

    def recognize(self, skeletons: Sequence[Skeleton], operator: Skeleton | None, t: float) -> list[Gesture]:
        """One gesture for the operator (possibly ``nothing``), the four angles in its payload."""
        if operator is None:
            return []
        if isinstance(self.model, AngleTemplates) and self.model.convention == "image":
            # A live frame's path: Python floats from the joints to the answer.
            row = image_arm_angle_row(operator)
            name, score = self.model.decision_of_row(row)
            payload = {"angles": dict(zip(ARM_ANGLE_NAMES, row, strict=True))}
            return [Gesture(name=name, score=score, t=t, recognizer=self.name, payload=payload)]
        if isinstance(self.model, AngleTemplates):
            angles = skeleton_arm_angles(operator, self.model.convention)
            named, scores = self.model.decision(angles)
        else:
            points = skeleton_arm_points(operator, self.model.angles)
            angles = arm_angles_from_joints(points)
            named, scores = self.model.decision(points[None])
        names = named.tolist()
        payload = {"angles": dict(zip(ARM_ANGLE_NAMES, (float(a) for a in angles), strict=True))}
        score = float(scores[0]) if names[0] != NOTHING else 0.0
        return [Gesture(name=names[0], score=score, t=t, recognizer=self.name, payload=payload)]
