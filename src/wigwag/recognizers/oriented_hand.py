"""A static hand classifier whose shape classes are split by where a finger points in the image.

The shape features of :class:`~wigwag.recognizers.static_hand.StaticHandClassifier` are
free of rotation and mirroring, so a thumbs-up and a thumbs-down are one shape to them.
:class:`OrientedHandClassifier` wraps such a model: each :class:`DirectionSplit` names one
of its classes (``thumb``) and a finger vector (thumb MCP to thumb tip), and renames the
class by that vector's direction in the image: ``thumb_up`` within ``tolerance`` degrees of
straight up, ``thumb_down`` within it of straight down, and ``nothing`` otherwise (a thumb
held sideways is neither). Up and down are the image's (y points down); mirroring a left
hand onto a right one changes x only, so the split holds for either hand.

It answers as the wrapped model does (``decision``, ``predict``, ``predict_proba``, the
open-set rule with its threshold, none class and novelty check), over its own
``classes_``, in which each split class is replaced by its direction names. Saved as one
``.npz`` (the wrapped model's arrays and both metadata; no pickle).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.errors import ConfigError
from wigwag.features.hand import (
    SHAPE_FEATURE_NAMES,
    finger_states_from_angles,
    hand_shape_features,
    palm_size,
)
from wigwag.modelfile import open_model_file, require_names, require_number, write_model_file
from wigwag.recognizers.base import open_set_decision
from wigwag.recognizers.static_hand import HandAnswers, StaticHandClassifier
from wigwag.skeletons import MP_HAND21

__all__ = ["DIRECTIONS", "DirectionSplit", "ExtremeRule", "OrientedHandClassifier"]

#: The image directions a split can name, as unit vectors (x right, y down).
DIRECTIONS: dict[str, tuple[float, float]] = {"up": (0.0, -1.0), "down": (0.0, 1.0)}
_FORMAT = "wigwag.oriented_hand/1"
#: Where a split class's probability goes when its finger points in no named direction.
_NONE = "none"
#: Feature columns per split: the finger vector (dx, dy) and whether it may be named.
_SPLIT_COLUMNS = 3


@dataclass(frozen=True)
class DirectionSplit:
    """Class ``shape`` of the wrapped model becomes ``names[direction]`` when the vector
    from joint ``start`` to joint ``end`` (MP_HAND21 names) is within ``tolerance`` degrees
    of that image direction, and no gesture otherwise. With ``max_bend``, the finger must
    also be straight: its bends (degrees, 0 straight) at the joints between ``start`` and
    ``end`` may add up to at most that (a hooked finger points nowhere). ``limits`` are
    upper bounds on :func:`~wigwag.features.hand.hand_shape_features` columns by name
    (``{"thumb_tip_to_index_finger_mcp": 0.86}``: the thumb tucked) that the hand must meet
    to get a name."""

    shape: str
    start: str
    end: str
    names: dict[str, str]
    tolerance: float = 45.0
    max_bend: float | None = None
    limits: dict[str, float] = field(default_factory=dict)

    def validate(self) -> None:
        """Raise ConfigError for an unknown joint or direction, or a tolerance that lets
        two directions overlap."""
        for joint in (self.start, self.end):
            if joint not in MP_HAND21:
                raise ConfigError(f"split of {self.shape!r}: unknown hand joint {joint!r}")
        if self.start == self.end:
            raise ConfigError(f"split of {self.shape!r}: start and end are the same joint")
        unknown = sorted(set(self.names) - set(DIRECTIONS))
        if unknown or not self.names:
            raise ConfigError(
                f"split of {self.shape!r}: directions {unknown or '(none)'}; known: {', '.join(DIRECTIONS)}"
            )
        require_names(
            list(self.names.values()), f"names of the split of {self.shape!r}", min_count=1, unique=True
        )
        # Up and down are 180 degrees apart: a wider cone would name one vector twice.
        require_number(self.tolerance, f"tolerance of the split of {self.shape!r}", low=1.0, high=89.0)
        if self.max_bend is not None:
            require_number(self.max_bend, f"max_bend of the split of {self.shape!r}", low=0.0, high=360.0)
        unknown_features = sorted(set(self.limits) - set(SHAPE_FEATURE_NAMES))
        if unknown_features:
            raise ConfigError(f"split of {self.shape!r}: unknown shape features {unknown_features}")
        for name, limit in self.limits.items():
            require_number(limit, f"limit on {name} of the split of {self.shape!r}")
        if self.chain() is None:
            raise ConfigError(
                f"split of {self.shape!r}: {self.start} and {self.end} are not joints of one finger, "
                "base first"
            )

    def chain(self) -> list[int] | None:
        """The landmarks from ``start`` to ``end`` along one finger; None when they are not
        on one finger in that order."""
        start, end = MP_HAND21.index(self.start), MP_HAND21.index(self.end)
        finger = self.start.rsplit("_", 1)[0]
        if start >= end or not self.end.startswith(finger + "_"):
            return None
        return list(range(start, end + 1))

    def bend(self, xy: np.ndarray) -> np.ndarray:
        """(N,) the finger's summed bend (degrees) at the joints between start and end."""
        chain = self.chain() or []
        total = np.zeros(len(xy))
        for a, b, c in zip(chain, chain[1:], chain[2:], strict=False):
            u, v = xy[:, b] - xy[:, a], xy[:, c] - xy[:, b]
            cross = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
            total += np.degrees(np.arctan2(np.abs(cross), (u * v).sum(axis=1)))
        return total

    def as_dict(self) -> dict[str, Any]:
        return {
            "shape": self.shape,
            "start": self.start,
            "end": self.end,
            "names": dict(self.names),
            "tolerance": self.tolerance,
            "max_bend": self.max_bend,
            "limits": dict(self.limits),
        }

    @classmethod
    def from_dict(cls, item: object) -> DirectionSplit:
        if not isinstance(item, dict) or not isinstance(item.get("names"), dict):
            raise ConfigError(f"a direction split must be a mapping with names, got {item!r:.80}")
        try:
            split = cls(
                shape=str(item["shape"]),
                start=str(item["start"]),
                end=str(item["end"]),
                names={str(k): str(v) for k, v in item["names"].items()},
                tolerance=float(item.get("tolerance", 45.0)),
                max_bend=None if item.get("max_bend") is None else float(item["max_bend"]),
                limits={str(k): float(v) for k, v in dict(item.get("limits") or {}).items()},
            )
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"bad direction split {item!r:.80}: {err}") from err
        split.validate()
        return split

    def direction_names(self, vectors: np.ndarray) -> np.ndarray:
        """(N,) the name for each row of (dx, dy, ok) (N, 3), :meth:`columns`' output, or
        "" where the finger points nowhere named, is bent, breaks a limit, or is missing."""
        bent = ~(vectors[:, 2] > 0.5)
        vectors = vectors[:, :2]
        length = np.sqrt((vectors**2).sum(axis=1))
        out = np.full(len(vectors), "", dtype=object)
        cos_limit = math.cos(math.radians(self.tolerance))
        with np.errstate(invalid="ignore", divide="ignore"):
            for direction, name in self.names.items():
                cos = (vectors @ np.array(DIRECTIONS[direction])) / length
                out[(length > 0) & (cos >= cos_limit)] = name
        out[bent] = ""
        return out

    def columns(self, xy: np.ndarray) -> np.ndarray:
        """(N, 3) for hands (N, 21, 2): the finger vector (dx, dy) from start to end, and 1.0
        where the finger is straight enough and the hand meets the limits (else 0.0)."""
        start, end = MP_HAND21.index(self.start), MP_HAND21.index(self.end)
        ok = np.ones(len(xy), dtype=bool)
        with np.errstate(invalid="ignore"):
            if self.max_bend is not None:
                ok &= self.bend(xy) <= self.max_bend
            if self.limits:
                shape = hand_shape_features(xy)
                for name, limit in self.limits.items():
                    ok &= shape[:, SHAPE_FEATURE_NAMES.index(name)] <= limit
        return np.concatenate([xy[:, end] - xy[:, start], ok.astype(float)[:, None]], axis=1)


@dataclass(frozen=True)
class ExtremeRule:
    """A finger-state rule for a shape the training data holds only in some views: a hand
    whose finger code (the angle rule, :func:`~wigwag.features.hand.finger_states_from_angles`)
    is ``code`` and whose joint ``tip`` lies beyond every landmark of the other fingers and
    the wrist, straight up or down in the image, by at least ``margin`` palm sizes, is
    class ``shape`` whatever the trained model says.

    Written for the thumbs-up seen from the front (knuckles to the camera): the palm is
    foreshortened there, so no side view in the data resembles it, but its thumb is still
    the one straight finger and the topmost point of the hand.
    """

    shape: str
    code: str
    tip: str
    margin: float

    def validate(self) -> None:
        if self.tip not in MP_HAND21:
            raise ConfigError(f"rule for {self.shape!r}: unknown hand joint {self.tip!r}")
        if len(self.code) != 5 or set(self.code) - {"0", "1"}:
            raise ConfigError(f"rule for {self.shape!r}: a finger code is five 0/1 digits, got {self.code!r}")
        require_number(self.margin, f"margin of the rule for {self.shape!r}", low=0.0, high=100.0)

    def as_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "code": self.code, "tip": self.tip, "margin": self.margin}

    @classmethod
    def from_dict(cls, item: object) -> ExtremeRule:
        if not isinstance(item, dict):
            raise ConfigError(f"a finger rule must be a mapping, got {item!r:.80}")
        try:
            rule = cls(str(item["shape"]), str(item["code"]), str(item["tip"]), float(item["margin"]))
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"bad finger rule {item!r:.80}: {err}") from err
        rule.validate()
        return rule

    def fires(self, xy: np.ndarray) -> np.ndarray:
        """(N,) 1.0 where hands (N, 21, 2) meet the rule, else 0.0 (also for missing landmarks)."""
        states = finger_states_from_angles(xy)
        known = np.isfinite(states).all(axis=1)
        codes = np.array(
            [
                "".join("1" if v > 0.5 else "0" for v in row) if ok else ""
                for row, ok in zip(states.tolist(), known.tolist(), strict=True)
            ],
            dtype=object,
        )
        tip = MP_HAND21.index(self.tip)
        finger = self.tip.rsplit("_", 1)[0]
        others = [i for i, name in enumerate(MP_HAND21.joints) if not name.startswith(finger + "_")]
        y = xy[..., 1]
        palm = palm_size(xy)
        with np.errstate(invalid="ignore", divide="ignore"):
            up = (y[:, others].min(axis=1) - y[:, tip]) / palm
            down = (y[:, tip] - y[:, others].max(axis=1)) / palm
            out = (codes == self.code) & (np.maximum(up, down) >= self.margin)
        result: np.ndarray = out.astype(float)
        return result


class OrientedHandClassifier(HandAnswers):
    """A trained :class:`StaticHandClassifier` (``base``) with its :class:`DirectionSplit` s.

    ``transform`` gives the base model's features followed by three columns per split (the
    finger vector dx, dy in the units of the points, left hands mirrored when the base
    model mirrors them, and whether it may be named), one per rule (fired or not) and the
    finger code; ``proba_from_features`` and ``decision_from_proba`` take those rows, so the live hand
    stage computes them once per hand. ``codes``, when given, holds the finger codes (angle
    rule) each base class may be answered with: a class answered with another code is none
    (a rule's shape excepted).
    """

    FORMAT = _FORMAT
    WHAT = "oriented hand model"

    def __init__(
        self,
        base: StaticHandClassifier,
        splits: Sequence[DirectionSplit],
        rules: Sequence[ExtremeRule] = (),
        codes: Mapping[str, Sequence[str]] | None = None,
    ) -> None:
        self.base = base
        self.splits = tuple(splits)
        self.rules = tuple(rules)
        # Sorted, so that a model file's bytes do not depend on the order the codes came in.
        self.codes = {name: sorted(set(allowed)) for name, allowed in sorted((codes or {}).items())}
        for name, allowed in self.codes.items():
            bad = [c for c in allowed if len(c) != 5 or set(c) - {"0", "1"}]
            if bad or name not in base.classes_.tolist():
                raise ConfigError(f"finger codes for {name!r}: not a class of the model, or bad codes {bad}")
        for split in self.splits:
            split.validate()
        for rule in self.rules:
            rule.validate()
        base_classes = base.classes_.tolist()
        missing = [s.shape for s in self.splits if s.shape not in base_classes]
        if missing:
            raise ConfigError(f"direction splits of classes the model does not have: {missing}")
        unruled = [r.shape for r in self.rules if r.shape not in base_classes]
        if unruled:
            raise ConfigError(f"finger rules for classes the model does not have: {unruled}")
        if len({s.shape for s in self.splits}) != len(self.splits):
            raise ConfigError("two direction splits of one class")
        columns: list[str] = []
        # Where each base column's probability may go: a split class to its names or none.
        for name in base_classes:
            named = self._split_of(name)
            columns += [name] if named is None else list(named.names.values())
        none = next((n for n in base.none_labels if n in base_classes), None)
        if none is None:
            none = _NONE if _NONE in base.none_labels else base.none_labels[0] if base.none_labels else _NONE
            columns.append(none)
        if len(set(columns)) != len(columns):
            raise ConfigError(f"direction names repeat a class of the model: {columns}")
        self._none_column = columns.index(none)
        self._none_name = none
        self.classes_ = np.array(columns, dtype=object)
        self.none_labels = tuple(dict.fromkeys([*base.none_labels, none]))
        self.threshold = base.threshold
        self.meta_: dict[str, Any] = {}
        self._width = base.transform(np.zeros((0, 21, 2))).shape[-1]
        self._base_column = {name: i for i, name in enumerate(base_classes)}
        self._column = {name: i for i, name in enumerate(columns)}
        self._back = {name: name for name in base_classes} | {
            new: s.shape for s in self.splits for new in s.names.values()
        }

    def _split_of(self, name: str) -> DirectionSplit | None:
        return next((s for s in self.splits if s.shape == name), None)

    @property
    def features(self) -> tuple[str, ...]:
        """The base model's feature sets plus ``direction`` (so no caller takes the plain
        shape features for this model's rows)."""
        return (*self.base.features, "direction")

    # -- features ---------------------------------------------------------------------------

    def transform(self, points: np.ndarray, handedness: Sequence[str | None] | None = None) -> np.ndarray:
        """Feature rows (N, F + 3 * splits + rules + 1) for landmarks (N, 21, D): the base
        model's, each split's finger vector and whether it may be named, 1.0 where each rule
        fires, and the finger code (angle rule) as a number (thumb the high bit; -1 unknown)."""
        xy = np.asarray(points, dtype=float)[..., :2]
        base = self.base.transform(xy, handedness)
        if handedness is not None and self.base.mirror_left:
            flip = np.array([-1.0 if side == "left" else 1.0 for side in handedness])
            xy = xy * np.stack([flip, np.ones(len(flip))], axis=1)[:, None, :]
        vectors = [split.columns(xy) for split in self.splits]
        fired = [rule.fires(xy)[:, None] for rule in self.rules]
        return np.concatenate([base, *vectors, *fired, _code_numbers(xy)[:, None]], axis=1)

    # -- prediction -------------------------------------------------------------------------

    def proba_from_features(self, features: np.ndarray) -> np.ndarray:
        """Probabilities (N, len(classes_)) from :meth:`transform` rows: a split class's goes
        to the name of its finger's direction, or to the none class."""
        base = self.base.proba_from_features(features[:, : self._width])
        for r, rule in enumerate(self.rules):
            # A rule that fires makes its shape certain (a NaN row never fires).
            fired = features[:, self._width + _SPLIT_COLUMNS * len(self.splits) + r] > 0.5
            base[fired] = 0.0
            base[fired, self._base_column[rule.shape]] = 1.0
        if self.codes:
            # A shape answered with a finger code none of its own rows show is no shape the
            # model knows: its probability goes to none. Rows a rule named keep theirs.
            code = features[:, -1]
            ruled = features[:, self._width + _SPLIT_COLUMNS * len(self.splits) : -1].sum(axis=1) > 0
            none = self._base_column.get(self._none_name)
            for name, allowed in self.codes.items():
                j = self._base_column[name]
                off = ~np.isin(code, [int(c, 2) for c in allowed]) & ~ruled
                if none is not None:
                    base[off, none] += base[off, j]
                base[off, j] = 0.0
        proba = np.zeros((len(features), len(self.classes_)))
        for name, j in self._base_column.items():
            if self._split_of(name) is None:
                proba[:, self._column[name]] += base[:, j]
        for s, split in enumerate(self.splits):
            at = self._width + _SPLIT_COLUMNS * s
            vectors = features[:, at : at + _SPLIT_COLUMNS]
            where = split.direction_names(vectors)
            p = base[:, self._base_column[split.shape]]
            for name in split.names.values():
                proba[:, self._column[name]] += np.where(where == name, p, 0.0)
            proba[:, self._none_column] += np.where(where == "", p, 0.0)
        return proba

    def predict_proba(self, points: np.ndarray, handedness: Sequence[str | None] | None = None) -> np.ndarray:
        """Class probabilities (N, len(classes_)); rows with missing landmarks are all zero."""
        return self.proba_from_features(self.transform(points, handedness))

    def decision_from_proba(
        self, proba: np.ndarray, features: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Names and top probabilities, with the base model's open-set rule (its novelty
        check measured on the shape of the split class)."""
        novel = None
        if features is not None and self.base.novelty_ is not None:
            shape = features[:, : self._width]

            # A hand a rule named is far from the data by design (the rules are for views
            # the data lacks), so the novelty check leaves it alone.
            ruled = features[:, self._width + _SPLIT_COLUMNS * len(self.splits) : -1].sum(axis=1) > 0

            def novel(rows: np.ndarray, names: np.ndarray) -> np.ndarray:
                back = np.array([self._back[n] for n in names.tolist()], dtype=object)
                far = self.base.novel(shape if rows.all() else shape[rows], back)
                result: np.ndarray = far & ~(ruled if rows.all() else ruled[rows])
                return result

        return open_set_decision(
            proba, self.classes_, threshold=self.threshold, none_labels=self.none_labels, novel=novel
        )

    def decision(
        self, points: np.ndarray, handedness: Sequence[str | None] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Names (``nothing`` for unknown, unsure or sideways poses) and the top probability."""
        features = self.transform(points, handedness)
        return self.decision_from_proba(self.proba_from_features(features), features)

    # -- persistence ------------------------------------------------------------------------

    def save(self, path: str | Path, **extra: Any) -> Path:
        """Write the model to one ``.npz``: the base model's arrays under ``base.``, its
        metadata under ``base`` (no pickle)."""
        base_meta, base_arrays = self.base.to_parts()
        meta = {
            "format": self.FORMAT,
            "splits": [split.as_dict() for split in self.splits],
            "rules": [rule.as_dict() for rule in self.rules],
            "codes": self.codes,
            "classes": self.classes_.tolist(),
            "base": base_meta,
            **extra,
        }
        return write_model_file(path, meta, {f"base.{k}": v for k, v in base_arrays.items()})

    @classmethod
    def load(cls, path: str | Path) -> OrientedHandClassifier:
        """Read a model written by :meth:`save`; never unpickles anything. A damaged file is
        a ConfigError naming it."""
        meta, arrays = open_model_file(path, format=cls.FORMAT, what=cls.WHAT)
        base_meta, splits, rules = meta.get("base"), meta.get("splits"), meta.get("rules", [])
        codes = meta.get("codes", {})
        if not isinstance(codes, dict) or not all(isinstance(v, list) for v in codes.values()):
            raise arrays.error(f"bad finger codes in the {cls.WHAT}'s metadata")
        if not isinstance(base_meta, dict) or not isinstance(splits, list) or not isinstance(rules, list):
            raise arrays.error(f"no base model or splits in the {cls.WHAT}'s metadata")
        base = StaticHandClassifier.from_parts(base_meta, arrays.under("base."))
        try:
            model = cls(
                base,
                [DirectionSplit.from_dict(item) for item in splits],
                [ExtremeRule.from_dict(item) for item in rules],
                {str(k): [str(c) for c in v] for k, v in codes.items()},
            )
        except ConfigError as err:
            raise arrays.error(f"bad {cls.WHAT}: {err}") from err
        if meta.get("classes") != model.classes_.tolist():
            raise arrays.error(f"the {cls.WHAT}'s classes do not match its base model and splits")
        arrays.finish()
        model.meta_ = meta
        return model


def _code_numbers(xy: np.ndarray) -> np.ndarray:
    """(N,) each hand's finger code by the angle rule as a number ("10000" is 16), -1 when
    a finger's state is unknown."""
    states = finger_states_from_angles(xy)
    known = np.isfinite(states).all(axis=1)
    weights = 2 ** np.arange(states.shape[1] - 1, -1, -1)
    numbers: np.ndarray = np.where(known, (np.nan_to_num(states) > 0.5) @ weights, -1).astype(float)
    return numbers
