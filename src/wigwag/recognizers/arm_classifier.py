"""A trained arm-pose classifier with an open set: the hand classifier's machinery on arms.

Input is the seven arm joints of :data:`~wigwag.features.arm_angles.ARM_JOINT_NAMES`
(N, 7, 2), one scale on both axes, y down: in the image, or (``angles="body"``) in the
person's own frontal plane. Features are the sine and cosine of the templates'
four angles and the joints relative to the neck (:data:`ARM_FEATURE_SETS`); an MLP ensemble
names the pose, and a pose classed as ``none`` (the non-signal poses it was trained with:
standing, sitting, walking), under the threshold or far from its class (novelty check)
answers ``nothing``. Saved as a no-pickle ``.npz`` like the hand model.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.errors import ConfigError
from wigwag.features.arm_angles import (
    ANGLE_CONVENTIONS,
    ARM_FEATURE_SETS,
    ARM_JOINT_NAMES,
    arm_feature_vector,
)
from wigwag.modelfile import model_format
from wigwag.recognizers.static_hand import StaticHandClassifier

__all__ = ["ArmPoseClassifier", "is_arm_model"]

_FORMAT = "wigwag.arm_pose/1"


class ArmPoseClassifier(StaticHandClassifier):
    """Arm joints (N, 7, 2) → gesture name, probability, or ``nothing``.

    The options are the hand classifier's; ``handedness`` and ``mirror_left`` mean nothing
    for a body (left and right arms are different signals) and are ignored.
    """

    FORMAT = _FORMAT
    WHAT = "arm pose model"
    JOINTS = len(ARM_JOINT_NAMES)
    FEATURE_NAMES = tuple(ARM_FEATURE_SETS)

    def __init__(
        self, *, features: Sequence[str] = ("angles", "arm_shape"), angles: str = "image", **options: Any
    ) -> None:
        options.setdefault("mirror_left", False)
        super().__init__(features=features, **options)
        #: The plane its arm joints are given in: ``image``, or ``body`` (the person's
        #: frontal plane, from 3D world landmarks at run time; see features.arm_angles).
        self.angles = angles

    def validate(self) -> None:
        super().validate()
        if self.angles not in ANGLE_CONVENTIONS:
            raise ConfigError(f"angles must be one of {', '.join(ANGLE_CONVENTIONS)}, got {self.angles!r}")

    def _features(self, points: np.ndarray, handedness: Sequence[str | None] | None) -> np.ndarray:
        return arm_feature_vector(points[..., :2], list(self.features))


def is_arm_model(path: str | Path) -> bool:
    """Whether ``path`` is a model file written by :meth:`ArmPoseClassifier.save`."""
    return model_format(path) == _FORMAT
