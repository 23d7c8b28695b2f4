"""The finger-code recognizer (seed 002, docs/seeds.md): which fingers are open, looked up
in a YAML table.

A hand's five finger states, thumb first, make a code such as ``"10000"`` (thumb open,
the rest closed); the table names the gesture for each code. Gestures marked ``sides``
become ``<name>_left`` / ``<name>_right`` when the index fingertip is the hand's extreme
point sideways (the paper's "Left" and "Right" variants of "Attention"), on the person's
own side (see :func:`wigwag.features.hand.pointing_side`). Codes not in the table, and
hands with a missing landmark, answer "nothing".

Three rules decide open or closed (:func:`wigwag.features.hand.finger_margins`):
``angles_3d`` (bend angles with MediaPipe's depth; the shipped ``finger_bits`` table's),
``angles`` (the same in the image plane) and ``seed002`` (the paper's own distances; the
shipped ``finger_bits_literal`` table's). On real photos and videos by others the seed's rule
reads a thumbs-up's curled index as open and a fist as two fingers (docs/hands.md).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from wigwag.config import load_model
from wigwag.features.hand import (
    FingerRule,
    angles_3d_margins_of_one,
    finger_code,
    finger_margins,
    hand_points,
    hand_rows,
    pointing_side,
    seed002_margins_of_one,
    states_from_margins,
)
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING, Gesture, Skeleton

__all__ = ["BORDERLINE", "FingerCodeEntry", "FingerCodeFile", "FingerCodeRecognizer"]

#: A finger whose margin (see :func:`~wigwag.features.hand.finger_margins`) is below this
#: is borderline: the score falls linearly from 1 at this margin to 0 at the threshold.
BORDERLINE = 0.2

_INDEX_TIP = MP_HAND21.index("index_finger_tip")

Rule = FingerRule
#: The rules that read one live hand over Python floats (each with its numpy form as reference).
_SCALAR_RULES = {"seed002": seed002_margins_of_one, "angles_3d": angles_3d_margins_of_one}


class FingerCodeEntry(BaseModel):
    model_config = ConfigDict(extra="forbid")

    code: str = Field(pattern=r"^[01]{5}$", description="Five 0/1 digits, thumb first; 1 is open.")
    gesture: str = Field(min_length=1)
    sides: bool = Field(
        default=False, description="Add _left/_right when the index tip is the extreme point."
    )
    meaning: str | None = None

    @field_validator("code", mode="before")
    @classmethod
    def _quoted(cls, value: Any) -> Any:
        if isinstance(value, int):
            raise ValueError(
                f"quote the code: YAML read it as the number {value} (an unquoted 01000 is octal 512)"
            )
        return value

    @field_validator("gesture")
    @classmethod
    def _not_nothing(cls, value: str) -> str:
        if value == NOTHING:
            raise ValueError(f"{NOTHING!r} is the answer for codes not in the table; leave the code out")
        return value


class FingerCodeFile(BaseModel):
    """A finger-code table file: ``rule`` and a list of ``codes``."""

    model_config = ConfigDict(extra="forbid")

    description: str | None = None
    rule: Rule = Field(
        default="angles_3d",
        description="Finger states by the finger-code paper's distances (seed002), or by bend angles in the "
        "image (angles) or with MediaPipe's depth (angles_3d).",
    )
    codes: list[FingerCodeEntry] = Field(min_length=1)

    @field_validator("codes")
    @classmethod
    def _unique(cls, codes: list[FingerCodeEntry]) -> list[FingerCodeEntry]:
        first: dict[str, int] = {}
        for i, entry in enumerate(codes):
            if entry.code in first:
                raise ValueError(f"code {entry.code!r} appears twice (items {first[entry.code]} and {i})")
            first[entry.code] = i
        return codes


class FingerCodeRecognizer:
    """Finger code → gesture name for hand landmarks (..., 21, D) in isotropic units.

    ``predict`` / ``decision`` take stacked hands (N, 21, D), as the other
    recognizers do. The score is 1 for a clean code and lower when a finger is within
    :data:`BORDERLINE` of its threshold; "nothing" scores 0. ``mirrored`` says whether the
    images were flipped (selfie view), which decides the person's left and right.
    """

    name = "finger_code"

    def __init__(
        self,
        table: Mapping[str, str],
        *,
        rule: Rule = "angles_3d",
        sided: Sequence[str] = (),
        mirrored: bool = False,
        source: str | None = None,
    ) -> None:
        self.table = dict(table)
        self.rule: Rule = rule
        self.sided = frozenset(sided)
        self.mirrored = mirrored
        self.source = source

    @classmethod
    def from_file_model(
        cls, model: FingerCodeFile, *, mirrored: bool = False, source: str | None = None
    ) -> FingerCodeRecognizer:
        return cls(
            {entry.code: entry.gesture for entry in model.codes},
            rule=model.rule,
            sided=[entry.gesture for entry in model.codes if entry.sides],
            mirrored=mirrored,
            source=source,
        )

    @classmethod
    def load(cls, path: str | Path, *, mirrored: bool = False) -> FingerCodeRecognizer:
        """Load a finger-code YAML; raises ConfigError naming file:line."""
        path = Path(path)
        return cls.from_file_model(load_model(FingerCodeFile, path), mirrored=mirrored, source=str(path))

    @property
    def classes_(self) -> list[str]:
        """Every name this recognizer can answer besides "nothing", in table order."""
        names: list[str] = []
        for gesture in self.table.values():
            names += [gesture, f"{gesture}_left", f"{gesture}_right"] if gesture in self.sided else [gesture]
        return list(dict.fromkeys(names))

    def _one(self, points: np.ndarray) -> tuple[str, float, np.ndarray, str | None]:
        """(name, score, finger margins, pointing side) for one hand (21, D)."""
        if self.rule in _SCALAR_RULES and points.shape == (len(MP_HAND21), 3):
            # Over Python floats (a live frame's hand): the same answers, margins and
            # scores, without a dozen numpy calls on 21 points.
            name, score, rows_margins, pointing = self._answer_rows(points.tolist())
            return name, score, np.array(rows_margins), pointing
        return self._answer_numpy(points)

    def _answer_numpy(self, points: np.ndarray) -> tuple[str, float, np.ndarray, str | None]:
        """:meth:`_one` by the numpy rules: the reference of :meth:`_answer_rows`."""
        margins = finger_margins(points, rule=self.rule)
        code = finger_code(states_from_margins(margins))
        side = pointing_side(points, mirrored=self.mirrored)
        gesture = self.table.get(code) if code is not None else None
        if gesture is None:
            return NOTHING, 0.0, margins, side
        if gesture in self.sided and side is not None:
            gesture = f"{gesture}_{side}"
        score = float(np.clip(np.abs(margins).min() / BORDERLINE, 0.0, 1.0))
        return gesture, score, margins, side

    def _answer_rows(self, rows: list[list[float]]) -> tuple[str, float, list[float], str | None]:
        """:meth:`_one` for a rule of :data:`_SCALAR_RULES`, over one hand's rows of Python floats."""
        margins = _SCALAR_RULES[self.rule](rows)
        side = None
        if not any(x != x or y != y for x, y, _ in rows):  # pointing_side: None if any is NaN
            xs = [x for x, _, _ in rows]
            tip = xs[_INDEX_TIP]
            if tip == min(xs):
                side = "left" if self.mirrored else "right"
            elif tip == max(xs):
                side = "right" if self.mirrored else "left"
        code = None if any(m != m for m in margins) else "".join("1" if m > 0 else "0" for m in margins)
        gesture = self.table.get(code) if code is not None else None
        if gesture is None:
            return NOTHING, 0.0, margins, side
        if gesture in self.sided and side is not None:
            gesture = f"{gesture}_{side}"
        score = min(max(min(abs(m) for m in margins) / BORDERLINE, 0.0), 1.0)
        return gesture, score, margins, side

    def decision(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Names and scores for hands (N, 21, D)."""
        hands = np.asarray(points, dtype=float)
        if hands.ndim == 2:
            hands = hands[None]
        results = [self._one(hand) for hand in hands]
        return np.array([r[0] for r in results], dtype=object), np.array([r[1] for r in results], dtype=float)

    def predict(self, points: np.ndarray) -> np.ndarray:
        """scikit-learn style: an array of names (``"nothing"`` included) for (N, 21, D)."""
        return self.decision(points)[0]

    def classify_points(self, points: np.ndarray, handedness: str | None = None) -> tuple[str, float]:
        """Name and score for one hand (21, D).

        ``handedness`` is accepted for parity with the trained hand classifier; the
        finger-code rules are mirror-symmetric, so it does not change the answer.
        """
        name, score, _, _ = self._one(np.asarray(points, dtype=float))
        return name, score

    def classify_skeleton(self, skeleton: Skeleton) -> tuple[str, float]:
        """:meth:`classify_points` of an MP_HAND21 skeleton's :func:`hand_points`; with the
        seed002 and angles_3d rules over Python floats, without a numpy call (a live frame's hand)."""
        if self.rule in _SCALAR_RULES:
            name, score, _, _ = self._answer_rows(hand_rows(skeleton))
            return name, score
        return self.classify_points(hand_points(skeleton))

    def recognize(self, skeleton: Skeleton, t: float) -> list[Gesture]:
        """One gesture for an MP_HAND21 skeleton, payload ``code``, ``states`` and ``side``.

        ``states`` lists each finger's state (True open, False closed, None unknown) in
        :data:`~wigwag.features.hand.FINGERS` order; ``code`` is None when one is unknown.
        """
        name, score, margins, side = self._one(hand_points(skeleton))
        states = [None if np.isnan(m) else bool(m > 0) for m in margins]
        payload = {"code": finger_code(states_from_margins(margins)), "states": states, "side": side}
        return [Gesture(name=name, score=score, t=t, recognizer=self.name, payload=payload)]
