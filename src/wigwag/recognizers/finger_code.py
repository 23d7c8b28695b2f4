"""The finger-code recognizer (seed 002, docs/seeds.md): which fingers are open, looked up
in a YAML table.

A hand's five finger states, thumb first, make a code such as ``"10000"`` (thumb open,
the rest closed); the table names the gesture for each code. Gestures marked ``sides``
become ``<name>_left`` / ``<name>_right`` when the index fingertip is the hand's extreme
point sideways (the paper's "Left" and "Right" variants of "Attention"), on the person's
own side (see :func:`wigwag.features.hand.pointing_side`). Codes not in the table, and
hands with a missing landmark, answer "nothing".

An entry with ``hand: left`` (or ``right``) is for that hand only and answers
``left:<name>``; it wins over an entry of the same code for either hand. A ``two_hands``
section defines gestures made with both of the operator's hands
(:mod:`wigwag.recognizers.two_hands`). Both need the hands' sides and the second hand, so
they are on only when the estimator looks for two hands (``max_hands``, docs/two_hands.md).

Three rules decide open or closed (:func:`wigwag.features.hand.finger_margins`):
``angles_3d`` (bend angles with MediaPipe's depth; the shipped ``finger_bits`` table's),
``angles`` (the same in the image plane) and ``seed002`` (the paper's own distances; the
shipped ``finger_bits_literal`` table's). On real photos and videos by others the seed's rule
reads a thumbs-up's curled index as open and a fist as two fingers (docs/hands.md).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from wigwag.config import format_loc, line_of, load_document, load_model
from wigwag.errors import ConfigError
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
from wigwag.recognizers.two_hands import SIDES, HandReading, TwoHands, TwoHandsSection, shape_problems
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING, Gesture, Skeleton

__all__ = ["BORDERLINE", "FingerCodeEntry", "FingerCodeFile", "FingerCodeRecognizer", "sided_name"]

logger = logging.getLogger(__name__)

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
    hand: str | None = Field(default=None, description="left or right: this hand only (default: either).")
    meaning: str | None = None

    @field_validator("hand")
    @classmethod
    def _known_side(cls, value: str | None) -> str | None:
        if value is not None and value not in SIDES:
            raise ValueError(
                f"unknown side {value!r}; known: {', '.join(SIDES)} (leave it out for either hand)"
            )
        return value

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
    two_hands: TwoHandsSection | None = Field(default=None, description="Gestures made with both hands.")

    @field_validator("codes")
    @classmethod
    def _unique(cls, codes: list[FingerCodeEntry]) -> list[FingerCodeEntry]:
        first: dict[tuple[str, str | None], int] = {}
        for i, entry in enumerate(codes):
            key = (entry.code, entry.hand)
            if key in first:
                hand = "" if entry.hand is None else f" for the {entry.hand} hand"
                raise ValueError(f"code {entry.code!r} appears twice{hand} (items {first[key]} and {i})")
            first[key] = i
        return codes

    def shapes(self) -> dict[str, frozenset[str]]:
        """Each one-hand gesture name and its codes, whichever hand an entry is for."""
        shapes: dict[str, set[str]] = {}
        for entry in self.codes:
            shapes.setdefault(entry.gesture, set()).add(entry.code)
        return {name: frozenset(codes) for name, codes in shapes.items()}

    def problems(self) -> list[tuple[tuple[str | int, ...], str]]:
        """(location, message) for what the fields alone cannot tell: a two-hand gesture
        naming an unknown shape or a stop, or sharing a one-hand name."""
        if self.two_hands is None:
            return []
        one_hand_only = self.model_copy(update={"two_hands": None})
        one_hand = set(FingerCodeRecognizer.from_file_model(one_hand_only, max_hands=2).one_hand_classes)
        return shape_problems(self.two_hands, self.shapes(), one_hand)


def sided_name(side: str, gesture: str) -> str:
    """The answer of a one-hand gesture made with that hand only: ``left:fist``."""
    return f"{side}:{gesture}"


class FingerCodeRecognizer:
    """Finger code → gesture name for hand landmarks (..., 21, D) in isotropic units.

    ``predict`` / ``decision`` take stacked hands (N, 21, D), as the other
    recognizers do. The score is 1 for a clean code and lower when a finger is within
    :data:`BORDERLINE` of its threshold; "nothing" scores 0. ``mirrored`` says whether the
    images were flipped (selfie view), which decides the person's left and right.
    ``per_hand`` maps (side, code) to the gestures of one hand only (answered as
    :func:`sided_name`), ``two_hands`` holds the gestures of both hands.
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
        per_hand: Mapping[tuple[str, str], str] | None = None,
        two_hands: TwoHands | None = None,
    ) -> None:
        self.table = dict(table)
        self.rule: Rule = rule
        self.sided = frozenset(sided)
        self.mirrored = mirrored
        self.source = source
        self.per_hand = dict(per_hand or {})
        self.two_hands = two_hands

    @classmethod
    def from_file_model(
        cls,
        model: FingerCodeFile,
        *,
        mirrored: bool = False,
        source: str | None = None,
        max_hands: int = 1,
        checked: bool = False,
    ) -> FingerCodeRecognizer:
        """The recognizer of a table; its per-hand and two-hand gestures only when
        ``max_hands`` (the hands the estimator looks for) is 2 or more. Raises ValueError
        for a two-hand gesture :meth:`FingerCodeFile.problems` finds (``checked``: found none)."""
        per_hand = {(e.hand, e.code): e.gesture for e in model.codes if e.hand is not None}
        two = model.two_hands
        if not checked and model.two_hands is not None:
            problems = model.problems()
            if problems:
                raise ValueError("; ".join(f"{format_loc(loc)}: {message}" for loc, message in problems))
        on = max_hands >= 2
        if not on and (per_hand or two is not None):
            logger.info(
                "%s: %d one-hand gestures of one side and %d of two hands off: they need max_hands 2",
                source or "finger codes",
                len(per_hand),
                0 if two is None else len(two.gestures),
            )
        return cls(
            {entry.code: entry.gesture for entry in model.codes if entry.hand is None},
            rule=model.rule,
            sided=[entry.gesture for entry in model.codes if entry.sides],
            mirrored=mirrored,
            source=source,
            per_hand=per_hand if on else {},
            two_hands=TwoHands.from_section(two, model.shapes()) if on and two is not None else None,
        )

    @classmethod
    def load(cls, path: str | Path, *, mirrored: bool = False, max_hands: int = 1) -> FingerCodeRecognizer:
        """Load a finger-code YAML; raises ConfigError naming file:line."""
        path = Path(path)
        data, lines = load_document(path)
        model = load_model(FingerCodeFile, path, data, lines)
        problems = model.problems()
        if problems:
            raise ConfigError(
                "\n".join(
                    f"{path}:{line_of(lines, loc)}: {format_loc(loc)}: {message}" for loc, message in problems
                )
            )
        return cls.from_file_model(
            model, mirrored=mirrored, source=str(path), max_hands=max_hands, checked=True
        )

    @property
    def one_hand_classes(self) -> list[str]:
        """Every name one hand can answer besides "nothing", in table order."""
        names: list[str] = []
        entries: list[tuple[str | None, str]] = [(None, gesture) for gesture in self.table.values()]
        entries += [(side, gesture) for (side, _), gesture in self.per_hand.items()]
        for side, gesture in entries:
            variants = (
                [gesture, f"{gesture}_left", f"{gesture}_right"] if gesture in self.sided else [gesture]
            )
            names += variants if side is None else [sided_name(side, v) for v in variants]
        return list(dict.fromkeys(names))

    @property
    def classes_(self) -> list[str]:
        """Every name this recognizer can answer besides "nothing": one hand's, then two hands'."""
        return self.one_hand_classes + ([] if self.two_hands is None else self.two_hands.classes_)

    def _one(self, points: np.ndarray, hand: str | None = None) -> tuple[str, float, np.ndarray, str | None]:
        """(name, score, finger margins, pointing side) for one hand (21, D) of side ``hand``."""
        if self.rule in _SCALAR_RULES and points.shape == (len(MP_HAND21), 3):
            # Over Python floats (a live frame's hand): the same answers, margins and
            # scores, without a dozen numpy calls on 21 points.
            name, score, rows_margins, pointing = self._answer_rows(points.tolist(), hand)
            return name, score, np.array(rows_margins), pointing
        return self._answer_numpy(points, hand)

    def _gesture(self, code: str | None, hand: str | None, pointing: str | None) -> str | None:
        """The answer for ``code`` made with ``hand`` (its own side's entry first) pointing
        to ``pointing``; None when the table has none."""
        if code is None:
            return None
        own = self.per_hand.get((hand, code)) if hand is not None and self.per_hand else None
        gesture = self.table.get(code) if own is None else own
        if gesture is None:
            return None
        if gesture in self.sided and pointing is not None:
            gesture = f"{gesture}_{pointing}"
        return gesture if own is None or hand is None else sided_name(hand, gesture)

    def _answer_numpy(
        self, points: np.ndarray, hand: str | None = None
    ) -> tuple[str, float, np.ndarray, str | None]:
        """:meth:`_one` by the numpy rules: the reference of :meth:`_answer_rows`."""
        margins = finger_margins(points, rule=self.rule)
        code = finger_code(states_from_margins(margins))
        side = pointing_side(points, mirrored=self.mirrored)
        gesture = self._gesture(code, hand, side)
        if gesture is None:
            return NOTHING, 0.0, margins, side
        score = float(np.clip(np.abs(margins).min() / BORDERLINE, 0.0, 1.0))
        return gesture, score, margins, side

    def _answer_rows(
        self, rows: list[list[float]], hand: str | None = None
    ) -> tuple[str, float, list[float], str | None]:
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
        gesture = self._gesture(code, hand, side)
        if gesture is None:
            return NOTHING, 0.0, margins, side
        score = min(max(min(abs(m) for m in margins) / BORDERLINE, 0.0), 1.0)
        return gesture, score, margins, side

    def decision(
        self, points: np.ndarray, handedness: Sequence[str | None] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Names and scores for hands (N, 21, D); ``handedness`` (N sides) for per-hand gestures."""
        hands = np.asarray(points, dtype=float)
        if hands.ndim == 2:
            hands = hands[None]
        sides = [None] * len(hands) if handedness is None else list(handedness)
        results = [self._one(hand, side) for hand, side in zip(hands, sides, strict=True)]
        return np.array([r[0] for r in results], dtype=object), np.array([r[1] for r in results], dtype=float)

    def predict(self, points: np.ndarray, handedness: Sequence[str | None] | None = None) -> np.ndarray:
        """scikit-learn style: an array of names (``"nothing"`` included) for (N, 21, D)."""
        return self.decision(points, handedness)[0]

    def classify_points(self, points: np.ndarray, handedness: str | None = None) -> tuple[str, float]:
        """Name and score for one hand (21, D) of side ``handedness``.

        The finger-code rules are mirror-symmetric: the side changes only which entries
        apply (the per-hand ones of that side), as with the trained hand classifier's parity.
        """
        name, score, _, _ = self._one(np.asarray(points, dtype=float), handedness)
        return name, score

    def classify_skeleton(self, skeleton: Skeleton) -> tuple[str, float]:
        """:meth:`classify_points` of an MP_HAND21 skeleton's :func:`hand_points` and side; with
        the seed002 and angles_3d rules over Python floats, without a numpy call (a live frame's hand)."""
        if self.rule in _SCALAR_RULES:
            name, score, _, _ = self._answer_rows(hand_rows(skeleton), skeleton.handedness)
            return name, score
        return self.classify_points(hand_points(skeleton), skeleton.handedness)

    def reading(self, skeleton: Skeleton) -> HandReading:
        """What the two-hand gestures read of one hand: its code, how clean it is, its points."""
        points = hand_points(skeleton)
        margins = finger_margins(points, rule=self.rule)
        code = finger_code(states_from_margins(margins))
        score = 0.0 if code is None else float(np.clip(np.abs(margins).min() / BORDERLINE, 0.0, 1.0))
        return HandReading(code=code, score=score, points=points)

    def recognize(self, skeleton: Skeleton, t: float) -> list[Gesture]:
        """One gesture for an MP_HAND21 skeleton, payload ``code``, ``states`` and ``side``.

        ``states`` lists each finger's state (True open, False closed, None unknown) in
        :data:`~wigwag.features.hand.FINGERS` order; ``code`` is None when one is unknown.
        """
        name, score, margins, side = self._one(hand_points(skeleton), skeleton.handedness)
        states = [None if np.isnan(m) else bool(m > 0) for m in margins]
        payload = {"code": finger_code(states_from_margins(margins)), "states": states, "side": side}
        return [Gesture(name=name, score=score, t=t, recognizer=self.name, payload=payload)]
