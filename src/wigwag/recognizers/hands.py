"""The hand-gesture stage: every hand in view, classified on its own, with its side.

The classifier is either a finger-code table (seed 002) or a trained static model (seed
001). Each hand gives one gesture whose payload holds its side, its finger code, the top
classes with their probabilities, and a one-line note for the overlay.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wigwag.config import resolve_config
from wigwag.features.hand import finger_code, finger_states_from_angles, hand_points
from wigwag.recognizers.finger_code import FingerCodeRecognizer
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING, Gesture, Skeleton

__all__ = ["HandGestureRecognizer", "canonical_hand_points"]


def canonical_hand_points(skeleton: Skeleton, *, mirror_left: bool = True) -> np.ndarray:
    """A hand's 21 (x, y) in isotropic image units, left hands mirrored onto right ones.

    Recording (learning mode) and live classification both go through this, so a model
    sees the same geometry it was trained on.
    """
    points = hand_points(skeleton)[:, :2].copy()
    if mirror_left and skeleton.handedness == "left":
        points[:, 0] *= -1.0
    return points


class HandGestureRecognizer:
    """Classifies each MP_HAND21 skeleton of a frame with a finger-code table or a trained model."""

    def __init__(self, classifier: StaticHandClassifier | FingerCodeRecognizer, *, top_k: int = 3) -> None:
        self.classifier = classifier
        self.top_k = top_k
        self.name = "finger_code" if isinstance(classifier, FingerCodeRecognizer) else "static_hand"

    @classmethod
    def from_spec(cls, spec: str | Path) -> HandGestureRecognizer:
        """A trained model (``.npz``) or a finger-code table (shipped name or YAML path)."""
        if str(spec).endswith(".npz"):
            return cls(StaticHandClassifier.load(spec))
        return cls(FingerCodeRecognizer.load(resolve_config("finger_codes", spec)))

    def classes(self) -> list[str]:
        """The gesture names this recognizer can answer."""
        if isinstance(self.classifier, FingerCodeRecognizer):
            return list(self.classifier.classes_)
        return [str(c) for c in self.classifier.classes_ if c not in self.classifier.none_labels]

    def recognize(self, skeletons: Sequence[Skeleton], operator: Skeleton | None, t: float) -> list[Gesture]:
        return [self._one(hand, t) for hand in skeletons if hand.layout == MP_HAND21]

    def _one(self, hand: Skeleton, t: float) -> Gesture:
        points = canonical_hand_points(hand)
        codes = finger_code(finger_states_from_angles(points))
        code = codes if isinstance(codes, str) else "?????"
        side = hand.handedness or "?"
        if isinstance(self.classifier, FingerCodeRecognizer):
            name, score = self.classifier.classify_points(hand_points(hand), handedness=hand.handedness)
            top = [(name, score)]
        else:
            proba = self.classifier.predict_proba(points[None])[0]
            order = np.argsort(proba)[::-1][: self.top_k]
            top = [(str(self.classifier.classes_[i]), float(proba[i])) for i in order]
            names, scores = self.classifier.predict_with_score(points[None])
            name, score = str(names[0]), float(scores[0])
        ranked = ", ".join(f"{n} {p:.2f}" for n, p in top)
        payload = {"side": side, "code": code, "top": top, "note": f"{side} hand {code}: {ranked}"}
        return Gesture(
            name=name, score=score if name != NOTHING else 0.0, t=t, recognizer=self.name, payload=payload
        )
