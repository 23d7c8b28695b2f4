"""The arm-gesture stage: operator skeleton → seed 000 arm angles → angle templates."""

from __future__ import annotations

from collections.abc import Sequence

from wigwag.features.arm_angles import ARM_ANGLE_NAMES, arm_angles
from wigwag.recognizers.angle_templates import AngleTemplates
from wigwag.types import NOTHING, Gesture, Skeleton

__all__ = ["ArmPoseRecognizer"]


class ArmPoseRecognizer:
    """Classifies one skeleton per frame; missing joints (NaN) can only give "nothing"."""

    def __init__(self, templates: AngleTemplates) -> None:
        self.templates = templates
        self.name = templates.name

    def recognize(self, skeletons: Sequence[Skeleton], operator: Skeleton | None, t: float) -> list[Gesture]:
        """One gesture for the operator (possibly ``nothing``), the four angles in its payload."""
        if operator is None:
            return []
        angles = arm_angles(operator)
        names, scores = self.templates.predict_with_score(angles)
        payload = {"angles": dict(zip(ARM_ANGLE_NAMES, (float(a) for a in angles), strict=True))}
        score = float(scores[0]) if names[0] != NOTHING else 0.0
        return [Gesture(name=names[0], score=score, t=t, recognizer=self.name, payload=payload)]
