"""A synthetic operator: a kinematic stick figure that performs a script of arm signals.

This is what ``wigwag demo`` watches on a machine with no camera and no data: a figure
whose arm angles move between poses with eased transitions, per-frame angle noise, body
sway and the odd missing joint, drawn into an image clearly labelled SYNTHETIC. Frames
carry both the image and the figure's skeleton (MediaPipe's 33-point layout), so the
estimator stage passes them through.

Its poses are its own choreography (slightly off the template centres, like a person),
not copies of a gesture file.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from wigwag.features.arm_angles import ARM_JOINT_NAMES, arm_joints_for_angles
from wigwag.skeletons import MP_POSE33
from wigwag.sources.base import SourceBase
from wigwag.types import Frame, Skeleton

__all__ = ["ABSENT", "DEMO_SCRIPT", "POSES", "ScriptStep", "SyntheticOperator"]

#: The pose name for "nobody in view" (the operator walked off).
ABSENT = "absent"

#: Arm angles (right_shoulder, right_elbow, left_shoulder, left_elbow) the figure can show.
POSES: dict[str, tuple[float, float, float, float]] = {
    "rest": (172.0, 95.0, 8.0, 85.0),
    "forward": (95.0, 8.0, 86.0, 175.0),
    "left": (95.0, 5.0, 88.0, 95.0),
    "right": (92.0, 88.0, 85.0, 172.0),
    "stop": (168.0, 215.0, 12.0, 325.0),
    "slow_down": (138.0, 92.0, 42.0, 88.0),
}


@dataclass(frozen=True)
class ScriptStep:
    pose: str
    hold: float  # seconds spent in the pose, after the transition into it


#: The embedded default: marshalling signals, with rests and an operator who walks off.
DEMO_SCRIPT: tuple[ScriptStep, ...] = (
    ScriptStep("rest", 1.5),
    ScriptStep("forward", 3.0),
    ScriptStep("left", 2.0),
    ScriptStep("forward", 2.0),
    ScriptStep("right", 2.0),
    ScriptStep("rest", 0.8),
    ScriptStep("forward", 2.5),
    ScriptStep("stop", 1.2),
    ScriptStep("slow_down", 2.0),
    ScriptStep("rest", 0.8),
    ScriptStep("forward", 2.0),
    ScriptStep(ABSENT, 1.5),
    ScriptStep("rest", 1.0),
    ScriptStep("left", 1.5),
    ScriptStep("stop", 1.5),
    ScriptStep("rest", 1.0),
)


def _blend(a: np.ndarray, b: np.ndarray, w: float) -> np.ndarray:
    """Angles from a to b along the shorter way round, w in [0, 1]."""
    delta = (b - a + 180.0) % 360.0 - 180.0
    blended: np.ndarray = np.mod(a + w * delta, 360.0)
    return blended


class SyntheticOperator(SourceBase):
    """A :class:`~wigwag.sources.base.Source` of frames showing a scripted stick figure.

    Deterministic for a given ``seed``. ``truth(t)`` gives the pose the script holds at
    time t (``None`` during transitions), for tests and summaries.
    """

    keypoints = True

    def __init__(
        self,
        script: Sequence[ScriptStep] = DEMO_SCRIPT,
        *,
        fps: float = 15.0,
        width: int = 640,
        height: int = 480,
        transition: float = 0.6,
        noise_deg: float = 3.0,
        dropout: float = 0.01,
        seed: int = 0,
    ) -> None:
        unknown = [s.pose for s in script if s.pose not in POSES and s.pose != ABSENT]
        if unknown:
            raise ValueError(f"unknown poses {unknown}; known: {', '.join(POSES)}, {ABSENT}")
        self.name = "synthetic"
        self.fps = self._period_fps = fps
        self.script = tuple(script)
        self.width, self.height = width, height
        self.transition, self.noise_deg, self.dropout = transition, noise_deg, dropout
        self._rng = np.random.default_rng(seed)
        self._index = 0
        starts = np.cumsum([0.0] + [transition + s.hold for s in self.script])
        self._starts, self.duration = starts[:-1], float(starts[-1])
        self.frame_count = math.ceil(self.duration * fps)

    def _step_at(self, t: float) -> int:
        return int(np.searchsorted(self._starts, t, side="right") - 1)

    def truth(self, t: float) -> str | None:
        """The scripted pose at t once its transition is over, else None."""
        i = self._step_at(t)
        return self.script[i].pose if t - self._starts[i] >= self.transition else None

    def _angles(self, t: float) -> np.ndarray | None:
        i = self._step_at(t)
        if self.script[i].pose == ABSENT:
            return None
        target = np.array(POSES[self.script[i].pose])
        previous = self.script[i - 1].pose if i > 0 else self.script[i].pose
        start = np.array(POSES[previous]) if previous in POSES else target
        w = min(1.0, (t - self._starts[i]) / self.transition)
        eased = 0.5 - 0.5 * math.cos(math.pi * w)
        noisy: np.ndarray = _blend(start, target, eased) + self._rng.normal(0.0, self.noise_deg, 4)
        return noisy

    def _body(self, angles: np.ndarray, t: float) -> np.ndarray:
        """All 33 joints in pixels for the given arm angles, with a gentle sway."""
        scale = self.height / 9.0
        neck = np.array([self.width / 2 + 0.25 * scale * math.sin(0.7 * t), self.height * 0.30])
        arm = arm_joints_for_angles(
            angles, neck=(0.0, 0.0), half_shoulder_width=0.9, upper_arm=1.25, forearm=1.1
        )
        named = {name: neck + scale * xy for name, xy in zip(ARM_JOINT_NAMES, arm, strict=True)}
        u = scale

        def at(dx: float, dy: float) -> np.ndarray:
            point: np.ndarray = neck + u * np.array([dx, dy])
            return point

        named.update(
            nose=at(0.0, -0.9),
            left_eye=at(0.18, -1.05),
            right_eye=at(-0.18, -1.05),
            left_eye_inner=at(0.1, -1.05),
            right_eye_inner=at(-0.1, -1.05),
            left_eye_outer=at(0.26, -1.05),
            right_eye_outer=at(-0.26, -1.05),
            left_ear=at(0.4, -0.95),
            right_ear=at(-0.4, -0.95),
            mouth_left=at(0.1, -0.72),
            mouth_right=at(-0.1, -0.72),
            left_hip=at(0.55, 2.6),
            right_hip=at(-0.55, 2.6),
            left_knee=at(0.6, 3.9),
            right_knee=at(-0.6, 3.9),
            left_ankle=at(0.62, 5.1),
            right_ankle=at(-0.62, 5.1),
            left_heel=at(0.6, 5.25),
            right_heel=at(-0.6, 5.25),
            left_foot_index=at(0.85, 5.3),
            right_foot_index=at(-0.85, 5.3),
        )
        for side in ("left", "right"):
            wrist, elbow = named[f"{side}_wrist"], named[f"{side}_elbow"]
            along = (wrist - elbow) / max(np.linalg.norm(wrist - elbow), 1e-6)
            across = np.array([-along[1], along[0]])
            named[f"{side}_index"] = wrist + u * 0.35 * along
            named[f"{side}_pinky"] = wrist + u * (0.3 * along + 0.12 * across)
            named[f"{side}_thumb"] = wrist + u * (0.2 * along - 0.15 * across)
        return np.stack([named[name] for name in MP_POSE33.joints])

    def _draw(self, pixels: np.ndarray | None) -> np.ndarray:
        image = np.full((self.height, self.width, 3), (58, 48, 40), np.uint8)
        cv2.rectangle(image, (0, int(self.height * 0.86)), (self.width, self.height), (70, 62, 55), -1)
        if pixels is not None:

            def p(name: str) -> tuple[int, int]:
                x, y = pixels[MP_POSE33.index(name)]
                return round(x), round(y)

            body = (190, 200, 210)
            thick = max(6, self.height // 40)
            for a, b in MP_POSE33.bones:
                cv2.line(image, p(a), p(b), body, thick, cv2.LINE_AA)
            neck = (pixels[MP_POSE33.index("left_shoulder")] + pixels[MP_POSE33.index("right_shoulder")]) / 2
            nose = pixels[MP_POSE33.index("nose")]
            cv2.line(image, (int(neck[0]), int(neck[1])), p("nose"), body, thick, cv2.LINE_AA)
            cv2.circle(
                image,
                (int(nose[0]), int(nose[1] - self.height * 0.02)),
                self.height // 16,
                body,
                -1,
                cv2.LINE_AA,
            )
        label = "SYNTHETIC OPERATOR (generated by wigwag)"
        cv2.putText(
            image,
            label,
            (10, self.height - 12),
            cv2.FONT_HERSHEY_SIMPLEX,
            self.height / 900,
            (0, 200, 255),
            max(1, self.height // 400),
            cv2.LINE_AA,
        )
        return image

    def read(self) -> Frame | None:
        t = self._index / self._period_fps
        if t >= self.duration:
            return None
        angles = self._angles(t)
        pixels = None if angles is None else self._body(angles, t)
        skeletons: tuple[Skeleton, ...] = ()
        if pixels is not None:
            points = np.zeros((len(MP_POSE33), 3))
            points[:, :2] = pixels / (self.width, self.height)
            scores = np.full(len(MP_POSE33), 0.95)
            missing = self._rng.random(len(MP_POSE33)) < self.dropout
            points[missing] = np.nan
            scores[missing] = 0.0
            skeletons = (Skeleton(MP_POSE33, points, scores, image_size=(self.width, self.height)),)
        frame = Frame(t=t, index=self._index, image=self._draw(pixels), skeletons=skeletons, source=self.name)
        self._index += 1
        return frame
