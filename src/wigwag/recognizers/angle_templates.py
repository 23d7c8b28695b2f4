"""Joint-angle templates from YAML: the classifier of seed 000 (docs/seeds.md, its Figure
20), vectorised.

Each template gives, per arm joint, a reference angle and a tolerance. A measured angle
further from its reference than the tolerance (differences wrap around 360) rejects the
template; a tolerance above 180 ignores the joint; among the templates left, the one with
the lowest mean error over its checked joints wins; if none is left the answer is
"nothing". The thesis' own ``gestures.yaml`` loads unchanged; our files may add a
``description`` per set and a ``meaning`` per gesture. Several templates may share a name
(two ways of showing the same signal).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from wigwag import jit
from wigwag.config import load_model
from wigwag.features.arm_angles import ARM_ANGLE_NAMES
from wigwag.types import NOTHING

__all__ = [
    "AngleTemplates",
    "GestureSetFile",
    "GestureTemplate",
    "JointTolerance",
    "angle_row",
    "literal_figure20_classify",
]

logger = logging.getLogger(__name__)

#: Tolerances above this ignore the joint (the thesis: "anything bigger than 180").
IGNORE_ABOVE = 180.0


class JointTolerance(BaseModel):
    model_config = ConfigDict(extra="forbid")

    angle: float = Field(ge=0.0, le=360.0, description="Reference angle in degrees, 0..360.")
    error: float = Field(ge=0.0, description="Tolerance in degrees; above 180 ignores the joint.")


_IGNORED = JointTolerance(angle=0.0, error=360.0)


class GestureTemplate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    gesture_name: str = Field(min_length=1)
    meaning: str | None = Field(default=None, description="What the robot does, for people.")
    right_shoulder: JointTolerance = _IGNORED
    right_elbow: JointTolerance = _IGNORED
    left_shoulder: JointTolerance = _IGNORED
    left_elbow: JointTolerance = _IGNORED

    @model_validator(mode="after")
    def _checks_a_joint(self) -> GestureTemplate:
        if all(getattr(self, joint).error > IGNORE_ABOVE for joint in ARM_ANGLE_NAMES):
            raise ValueError(f"gesture {self.gesture_name!r} ignores every joint, so it would match anything")
        if self.gesture_name == NOTHING:
            raise ValueError(f"{NOTHING!r} is the answer when no gesture matches; name the gesture otherwise")
        return self


class GestureSetFile(BaseModel):
    """A gesture-set file: the thesis' format plus optional descriptions."""

    model_config = ConfigDict(extra="forbid")

    description: str | None = None
    angles: Literal["image", "body"] = Field(
        default="image",
        description="image: the templates' own angles in the camera image; body: the same four angles in "
        "the person's own frontal plane (3D world landmarks when the estimator gives them).",
    )
    gestures: list[GestureTemplate] = Field(min_length=1)


class AngleTemplates:
    """The template classifier over the four arm angles, in ARM_ANGLE_NAMES order.

    ``predict`` answers names for angles (N, 4); ``decision`` also gives a score in
    [0, 1]: 1 when every checked joint is exact, 0 at the tolerance. :func:`angle_row`
    turns one set of named angles into such a row.
    """

    name = "angle_templates"

    def __init__(
        self,
        names: Sequence[str],
        angles: np.ndarray,
        errors: np.ndarray,
        *,
        meanings: Sequence[str | None] | None = None,
        source: str | None = None,
        convention: str = "image",
    ) -> None:
        self.names = list(names)
        self.angles = np.ascontiguousarray(
            np.asarray(angles, dtype=float).reshape(len(self.names), len(ARM_ANGLE_NAMES))
        )
        self.errors = np.ascontiguousarray(np.asarray(errors, dtype=float).reshape(self.angles.shape))
        self.meanings = list(meanings) if meanings is not None else [None] * len(self.names)
        self.source = source
        #: How the angles are measured (``image`` or ``body``, see features.arm_angles).
        self.convention = convention
        self._checked = self.errors <= IGNORE_ABOVE
        # Row -1 is what the kernel's "no template" index (-1) picks.
        self._answers = np.array([*self.names, NOTHING], dtype=object)
        # The scalar path's templates: (index, checked joints as (column, angle, error),
        # how many are checked), Python floats read once here rather than per frame.
        self._plan = tuple(
            (
                k,
                tuple(
                    (j, float(self.angles[k, j]), float(self.errors[k, j]))
                    for j in range(len(ARM_ANGLE_NAMES))
                    if self._checked[k, j]
                ),
                float(self._checked[k].sum()),
            )
            for k in range(len(self.names))
        )

    @classmethod
    def from_file_model(cls, model: GestureSetFile, *, source: str | None = None) -> AngleTemplates:
        joints = [[getattr(g, joint) for joint in ARM_ANGLE_NAMES] for g in model.gestures]
        return cls(
            [g.gesture_name for g in model.gestures],
            np.array([[j.angle for j in row] for row in joints]),
            np.array([[j.error for j in row] for row in joints]),
            meanings=[g.meaning for g in model.gestures],
            source=source,
            convention=model.angles,
        )

    @classmethod
    def load(cls, path: str | Path) -> AngleTemplates:
        """Load a gesture-set YAML; raises ConfigError naming file:line."""
        path = Path(path)
        return cls.from_file_model(load_model(GestureSetFile, path), source=str(path))

    @property
    def classes_(self) -> list[str]:
        """Distinct gesture names, in file order."""
        return list(dict.fromkeys(self.names))

    def decision(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Names and scores for angles (N, 4) (or one row (4,)); rows with NaN in a checked
        joint never match it.

        Fewer than :data:`wigwag.jit.BATCH_ROWS` rows (a live frame) take a scalar Python
        path that never loads numba; batches run compiled (:mod:`wigwag.jit`), or as numpy
        when the JIT is off. Every path gives the same names and bit-identical scores.
        """
        x = angles
        # The live path passes one float row per frame: skip the conversions then.
        if not (type(x) is np.ndarray and x.dtype == np.float64 and x.ndim in (1, 2)):
            x = np.atleast_2d(np.asarray(angles, dtype=np.float64))
        if x.ndim == 1:
            return self._scalar_decision([x.tolist()])
        if len(x) < jit.BATCH_ROWS:
            return self._scalar_decision(x.tolist())
        if jit.ENABLED:
            best, scores = _TEMPLATE_RULE.compiled(np.ascontiguousarray(x), self.angles, self.errors)
            return self._answers[best], scores
        return self._reference_decision(x)

    def _scalar_decision(self, rows: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`decision_of_row` row by row, as the arrays of :meth:`decision`."""
        answers = [self.decision_of_row(row) for row in rows]
        return (
            np.array([name for name, _ in answers], dtype=object),
            np.array([score for _, score in answers], dtype=np.float64),
        )

    def decision_of_row(self, row: list[float]) -> tuple[str, float]:
        """Name and score for one row of four angles as Python floats (a live frame's), the
        rule over Python floats: the kernel's loop, without numba or a numpy call.

        The same operations in the same order as :func:`_template_rule` (so bit-identical
        scores), over templates prepared once as tuples: Python indexing a numpy array
        per element costs more than the arithmetic.
        """
        x = [value % 360.0 for value in row]  # NaN stays NaN and rejects below
        chosen = -1
        lowest = math.inf
        for k, checks, count in self._plan:
            total = 0.0
            for j, ref, err in checks:
                d = abs(x[j] - ref)
                if d > 180.0:
                    d = 360.0 - d
                if not d <= err:  # NaN compares False: rejected
                    break
                total += d
            else:
                mean = total / count
                if mean < lowest:  # the first of equal errors stays
                    lowest = mean
                    chosen = k
        if chosen < 0 or not lowest < 180.0:
            return NOTHING, 0.0
        _, checks, count = self._plan[chosen]
        relative = 0.0
        for j, ref, err in checks:
            d = abs(x[j] - ref)
            if d > 180.0:
                d = 360.0 - d
            if err > 0:
                r = d / err
                relative += r if r < 1.0 else 1.0  # d >= 0: no lower clip needed
            elif d > 0:
                relative += 1.0
        return self.names[chosen], 1.0 - relative / count

    def warm_up(self) -> None:
        """Nothing to compile: a live run's one row per frame takes the scalar path, and
        numba is loaded only when a batch first needs it."""

    def _reference_decision(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The numpy form of the rule: the reference the compiled kernel is tested against."""
        x = np.mod(np.atleast_2d(np.asarray(angles, dtype=float)), 360.0)
        diff = np.abs(x[:, None, :] - self.angles[None, :, :])
        diff = np.where(diff > 180.0, 360.0 - diff, diff)
        checked = np.broadcast_to(self._checked, diff.shape)
        rejected = (checked & ~(diff <= self.errors)).any(axis=2)  # NaN compares False: rejected
        counts = self._checked.sum(axis=1)
        mean_error = np.where(checked, diff, 0.0).sum(axis=2) / counts
        mean_error = np.where(rejected, np.inf, mean_error)
        # The thesis starts its best error at 180 and keeps the first of equal errors.
        best = np.argmin(mean_error, axis=1)
        best_error = mean_error[np.arange(len(x)), best]
        found = best_error < 180.0
        with np.errstate(divide="ignore", invalid="ignore"):
            relative = np.where(self.errors > 0, diff / self.errors, np.where(diff > 0, np.inf, 0.0))
        relative = np.where(checked, np.clip(relative, 0.0, 1.0), 0.0).sum(axis=2) / counts
        scores = np.where(found, 1.0 - relative[np.arange(len(x)), best], 0.0)
        names = [self.names[b] if ok else NOTHING for b, ok in zip(best, found, strict=True)]
        return np.array(names, dtype=object), scores

    def predict(self, angles: np.ndarray) -> np.ndarray:
        """Gesture names (``"nothing"`` included) for angles (N, 4) in ARM_ANGLE_NAMES order."""
        return self.decision(angles)[0]

    def score(self, angles: np.ndarray, labels: Sequence[str]) -> float:
        """Mean accuracy against expected names."""
        return float(np.mean(self.predict(angles) == np.asarray(labels, dtype=object)))


def _template_rule(x: np.ndarray, ref: np.ndarray, err: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rule of :meth:`AngleTemplates.decision` as loops, for numba: per row of ``x``
    (N, J), the index of the winning template (-1: none) and its score.

    It reproduces the numpy form's arithmetic step for step (the same sums in the same
    order), so scores agree bit for bit; a row stops checking a template at its first
    rejected joint, which is where the speed comes from with many templates.
    """
    n_rows, n_joints = x.shape
    n_templates = ref.shape[0]
    best = np.empty(n_rows, dtype=np.int64)
    scores = np.zeros(n_rows, dtype=np.float64)
    counts = np.zeros(n_templates, dtype=np.float64)
    for k in range(n_templates):
        for j in range(n_joints):
            if err[k, j] <= IGNORE_ABOVE:
                counts[k] += 1.0
    # Per joint, the angular distance to the template being checked, and to the best so far.
    distance = np.zeros(n_joints, dtype=np.float64)
    chosen_distance = np.zeros(n_joints, dtype=np.float64)
    for i in range(n_rows):
        chosen = -1
        lowest = np.inf
        for k in range(n_templates):
            total = 0.0
            rejected = False
            for j in range(n_joints):
                if err[k, j] > IGNORE_ABOVE:
                    continue
                d = abs(x[i, j] % 360.0 - ref[k, j])
                if d > 180.0:
                    d = 360.0 - d
                if not d <= err[k, j]:  # NaN compares False: rejected
                    rejected = True
                    break
                distance[j] = d
                total += d
            if rejected:
                continue
            mean = total / counts[k]
            if mean < lowest:  # the first of equal errors stays
                lowest = mean
                chosen = k
                chosen_distance[:] = distance
        if chosen >= 0 and lowest < 180.0:
            relative = 0.0
            for j in range(n_joints):
                if err[chosen, j] > IGNORE_ABOVE:
                    continue
                d = chosen_distance[j]
                if err[chosen, j] > 0:
                    relative += min(max(d / err[chosen, j], 0.0), 1.0)
                elif d > 0:
                    relative += 1.0
            scores[i] = 1.0 - relative / counts[chosen]
            best[i] = chosen
        else:
            best[i] = -1
    return best, scores


_TEMPLATE_RULE = jit.Kernel(_template_rule)


def angle_row(angles: Mapping[str, float]) -> np.ndarray:
    """One set of named arm angles as a row (1, 4) in ARM_ANGLE_NAMES order, for
    :meth:`AngleTemplates.predict`; a joint left out is missing (NaN). KeyError for a name
    that is no arm angle."""
    unknown = set(angles) - set(ARM_ANGLE_NAMES)
    if unknown:
        raise KeyError(f"unknown joints {sorted(unknown)}; expected {', '.join(ARM_ANGLE_NAMES)}")
    return np.array([[angles.get(joint, np.nan) for joint in ARM_ANGLE_NAMES]], dtype=float)


def literal_figure20_classify(
    gestures_name: Sequence[str],
    gesture_values: Sequence[Sequence[float]],
    gesture_errors: Sequence[Sequence[float]],
    angle_values: Sequence[float],
) -> str:
    """The thesis' Figure 20 transcribed literally in pure Python: the benchmark's baseline.

    Kept as the reference the vectorised classifier is tested against.
    """
    s2 = 180.0
    detected_gest = NOTHING
    for i in range(len(gestures_name)):
        s1 = 0.0
        reference_angles = gesture_values[i]
        error_values = gesture_errors[i]
        ignored_angles = 0
        rejected = False
        for j in range(len(reference_angles)):
            m_angle = angle_values[j]
            ref_angle = reference_angles[j]
            ref_error = error_values[j]
            if ref_error > 180:
                ignored_angles += 1
                continue
            error = abs(m_angle - ref_angle)
            if error > 180:
                error = 360 - error
            if error > ref_error:
                s1 = 0.0
                rejected = True
                break
            s1 += error
        if rejected:
            continue
        checked_angles = len(reference_angles) - ignored_angles
        average_error = s1 / checked_angles
        if average_error < s2:
            s2 = average_error
            detected_gest = gestures_name[i]
    return detected_gest
