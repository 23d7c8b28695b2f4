"""Angle templates (seed 000, docs/seeds.md) learnt from labelled body poses instead of
written by hand.

Per gesture class, the rows' four arm angles are grouped into modes (two ways of showing
one signal become two templates of the same name), and per mode and joint the template
holds the circular mean of the angles and a tolerance that covers a quantile of the rows'
deviations from it, plus a margin. A joint whose tolerance would pass ``free_above``
varies freely in that gesture and is ignored (error 360, the thesis' "above 180").

Classes named as ``none`` (standing, sitting, yoga: what people do when they are not
signalling) are the open set: a template that accepts more than ``none_accept`` of their
training rows is narrowed, by lowering its quantile step by step, until it does not.

The result is a :class:`~wigwag.recognizers.angle_templates.GestureSetFile`, written as
YAML that loads, checks and edits like any shipped set (:func:`gesture_set_yaml`).
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.features.arm_angles import ANGLE_CONVENTIONS, ARM_ANGLE_NAMES
from wigwag.learn.arms import ArmScores, choose_rows
from wigwag.recognizers.angle_templates import (
    IGNORE_ABOVE,
    AngleTemplates,
    GestureSetFile,
    GestureTemplate,
    JointTolerance,
)

__all__ = [
    "LearntTemplate",
    "TemplateOptions",
    "TemplateTraining",
    "circular_deviation",
    "circular_mean",
    "gesture_set_yaml",
    "learn_templates",
    "to_recognizer",
    "train_templates",
]

logger = logging.getLogger(__name__)

#: The tolerance written for an ignored joint.
IGNORED_ERROR = 360.0


@dataclass(frozen=True)
class TemplateOptions:
    """How templates are learnt (every angle in degrees).

    ``quantile`` of a mode's deviations, plus ``margin``, is a joint's tolerance, never under
    ``min_error``; over ``free_above`` the joint is ignored. At most ``max_modes`` modes a
    class, each with at least ``min_share`` of its rows; a further mode is kept only when it
    narrows the mean tolerance by ``split_gain`` or more. A template may accept at most
    ``none_accept`` of the none rows; its quantile is lowered by ``step`` down to
    ``min_quantile`` until it does.

    The defaults were chosen on BodyPose_Dataset.csv inside its training rows (the first 75%
    of the training part against the rest): of quantiles 0.9 / 0.95 / 0.99 and margins
    5 to 20, 0.99 and 10 gave the most gestures right with the none classes at 0.97.
    """

    quantile: float = 0.99
    margin: float = 10.0
    min_error: float = 10.0
    free_above: float = 90.0
    max_modes: int = 3
    min_share: float = 0.1
    split_gain: float = 0.25
    none_accept: float = 0.02
    step: float = 0.05
    min_quantile: float = 0.6
    random_state: int = 0
    #: ``image`` (the templates' own angles) or ``body`` (the person's frontal plane); the
    #: file written says which, and ``run`` measures the same way.
    angles: str = "image"

    def validate(self) -> None:
        checks = [
            (0.0 < self.min_quantile <= self.quantile <= 1.0, "need 0 < min_quantile <= quantile <= 1"),
            (self.margin >= 0 and self.min_error >= 0, "margin and min_error must be >= 0"),
            (0 < self.free_above <= IGNORE_ABOVE, f"free_above must be in (0, {IGNORE_ABOVE:g}]"),
            (self.max_modes >= 1, "max_modes must be at least 1"),
            (0.0 <= self.min_share < 1.0, "min_share must be in [0, 1)"),
            (0.0 <= self.split_gain < 1.0, "split_gain must be in [0, 1)"),
            (0.0 <= self.none_accept <= 1.0, "none_accept must be in [0, 1]"),
            (self.step > 0, "step must be > 0"),
            (self.angles in ANGLE_CONVENTIONS, f"angles must be one of {', '.join(ANGLE_CONVENTIONS)}"),
        ]
        for ok, message in checks:
            if not ok:
                raise ConfigError(f"template options: {message}")


@dataclass(frozen=True)
class LearntTemplate:
    """One template: its gesture, angles and errors (4,), and how it was made."""

    name: str
    angles: np.ndarray
    errors: np.ndarray
    rows: int
    mode: int
    modes: int
    quantile: float
    none_accepted: float = 0.0
    notes: list[str] = field(default_factory=list)

    def as_file_entry(self) -> GestureTemplate:
        joints = {
            joint: JointTolerance(angle=round(float(a), 1) % 360.0, error=round(float(e), 1))
            for joint, a, e in zip(ARM_ANGLE_NAMES, self.angles, self.errors, strict=True)
        }
        return GestureTemplate(gesture_name=self.name, **joints)


def circular_mean(angles: np.ndarray, axis: int = 0) -> np.ndarray:
    """Mean direction in [0, 360) of angles in degrees along ``axis``."""
    radians = np.radians(angles)
    mean = np.degrees(np.arctan2(np.sin(radians).mean(axis=axis), np.cos(radians).mean(axis=axis)))
    result: np.ndarray = np.mod(mean, 360.0)
    return result


def circular_deviation(angles: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """|angles − centre| around the circle, in [0, 180]."""
    diff = np.abs(np.mod(np.asarray(angles, dtype=float) - centre, 360.0))
    result: np.ndarray = np.minimum(diff, 360.0 - diff)
    return result


def _tolerances(
    angles: np.ndarray, quantile: float, options: TemplateOptions
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (4,) and errors (4,) of one mode's rows (N, 4); ignored joints get 360."""
    centre = circular_mean(angles)
    spread = np.quantile(circular_deviation(angles, centre), quantile, axis=0)
    errors = np.maximum(spread + options.margin, options.min_error)
    return centre, np.where(errors > options.free_above, IGNORED_ERROR, errors)


def _width(errors: np.ndarray) -> float:
    """How loose a template is: its mean tolerance, an ignored joint counting as 180."""
    return float(np.minimum(errors, 180.0).mean())


def _modes(angles: np.ndarray, options: TemplateOptions) -> np.ndarray:
    """A mode index per row: k-means on (cos, sin) of the angles, k grown while it pays."""
    from sklearn.cluster import KMeans
    from threadpoolctl import threadpool_limits

    best = np.zeros(len(angles), dtype=int)
    if options.max_modes == 1 or len(angles) < 2:
        return best
    radians = np.radians(angles)
    embedded = np.concatenate([np.cos(radians), np.sin(radians)], axis=1)
    best_width = _width(_tolerances(angles, options.quantile, options)[1])
    for k in range(2, options.max_modes + 1):
        if len(angles) < k:
            break
        # One thread: on a few hundred rows OpenMP's start-up costs more than it saves (2.3 s
        # against 0.07 s a class on a busy 2-core machine).
        with threadpool_limits(1):
            kmeans = KMeans(n_clusters=k, n_init=10, random_state=options.random_state)
            found = kmeans.fit_predict(embedded)
        shares = np.bincount(found, minlength=k) / len(found)
        if shares.min() < options.min_share:
            break
        width = float(
            sum(
                share * _width(_tolerances(angles[found == m], options.quantile, options)[1])
                for m, share in enumerate(shares)
            )
        )
        if width > (1.0 - options.split_gain) * best_width:
            break
        best, best_width = found, width
    # Modes in order of size, the largest first.
    order = np.argsort(-np.bincount(best), kind="stable")
    ranked: np.ndarray = np.argsort(order)[best]
    return ranked


def _accepts(centre: np.ndarray, errors: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(N,) which rows one template matches (the template rule; NaN in a checked joint:
    no)."""
    checked = errors <= IGNORE_ABOVE
    within = circular_deviation(angles, centre) <= errors
    result: np.ndarray = (within | ~checked).all(axis=1)
    return result


def learn_templates(
    angles: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    *,
    none_labels: Sequence[str] = (),
    options: TemplateOptions | None = None,
) -> list[LearntTemplate]:
    """Templates for every label not in ``none_labels``, from arm angles (N, 4).

    Rows with a missing angle are left out (they say nothing about a joint's spread). Raises
    ConfigError when a gesture has no complete row, or when every joint of a mode varies
    freely (a template that checks nothing would match any pose).
    """
    options = options or TemplateOptions()
    options.validate()
    x = np.asarray(angles, dtype=float)
    y = np.asarray(labels, dtype=object)
    if x.ndim != 2 or x.shape[1] != len(ARM_ANGLE_NAMES) or len(x) != len(y):
        raise ValueError(
            f"angles must be (N, {len(ARM_ANGLE_NAMES)}) beside N labels, got {x.shape}, {len(y)}"
        )
    whole = np.isfinite(x).all(axis=1)
    none_rows = x[whole & np.isin(y, list(none_labels))]
    gestures = [c for c in dict.fromkeys(y.tolist()) if c not in set(none_labels)]
    if not gestures:
        raise ConfigError("no gesture classes to learn: every class is a none class")
    learnt: list[LearntTemplate] = []
    for name in progress.track(gestures, "gesture templates"):
        rows = x[whole & (y == name)]
        if not len(rows):
            raise ConfigError(f"gesture {name!r} has no row with all four arm angles")
        modes = _modes(rows, options)
        n_modes = int(modes.max()) + 1
        for m in range(n_modes):
            learnt.append(_one_template(str(name), rows[modes == m], m, n_modes, none_rows, options))
    return learnt


def _one_template(
    name: str, rows: np.ndarray, mode: int, modes: int, none_rows: np.ndarray, options: TemplateOptions
) -> LearntTemplate:
    quantile = options.quantile
    centre, errors = _tolerances(rows, quantile, options)
    notes: list[str] = []
    accepted = float(_accepts(centre, errors, none_rows).mean()) if len(none_rows) else 0.0
    while accepted > options.none_accept and quantile - options.step >= options.min_quantile - 1e-9:
        quantile = round(quantile - options.step, 6)
        centre, errors = _tolerances(rows, quantile, options)
        accepted = float(_accepts(centre, errors, none_rows).mean())
    if quantile < options.quantile:
        notes.append(f"narrowed to the {quantile:.2f} quantile by the none classes")
    if accepted > options.none_accept:
        notes.append(f"still accepts {accepted:.3f} of the none rows")
        logger.warning("%s (mode %d): still accepts %.3f of the none rows", name, mode + 1, accepted)
    if (errors > IGNORE_ABOVE).all():
        raise ConfigError(
            f"gesture {name!r}{f' (mode {mode + 1})' if modes > 1 else ''}: every joint varies by more "
            f"than {options.free_above:g} degrees, so no template can tell it from other poses"
        )
    return LearntTemplate(name, centre, errors, len(rows), mode, modes, quantile, accepted, notes)


def to_recognizer(templates: Sequence[LearntTemplate]) -> AngleTemplates:
    """The learnt templates as the classifier ``run`` uses (without writing them out)."""
    return AngleTemplates(
        [t.name for t in templates],
        np.array([t.angles for t in templates]),
        np.array([t.errors for t in templates]),
    )


def gesture_set_yaml(
    templates: Sequence[LearntTemplate],
    *,
    description: str,
    header: Sequence[str] = (),
    margin: float = TemplateOptions.margin,
    angles: str = "image",
) -> str:
    """The templates as a gesture-set YAML, with comments a person reads.

    The text is checked to load back as the same set before it is returned.
    """
    lines = [f"# {line}" if line else "#" for line in header]
    where = "in the person's frontal plane" if angles == "body" else "seed 000 convention"
    lines += [
        f"# Angles in degrees, {where} (wigwag/features/arm_angles.py); error is the",
        "# tolerance, and above 180 ignores the joint. Edit freely, then run wigwag check.",
        f"description: {_quoted(description)}",
        *([f"angles: {angles}"] if angles != "image" else []),
        "gestures:",
    ]
    for t in templates:
        entry = t.as_file_entry()
        lines.append(f"  - gesture_name: {_quoted(t.name)}")
        mode = f"mode {t.mode + 1} of {t.modes}, " if t.modes > 1 else ""
        lines.append(
            f"    # {mode}{t.rows} rows; tolerance: their {t.quantile:.2f} quantile deviation + {margin:g}"
        )
        lines += [f"    # {note}" for note in t.notes]
        for joint in ARM_ANGLE_NAMES:
            value: JointTolerance = getattr(entry, joint)
            lines.append(f"    {joint}: {{angle: {value.angle:g}, error: {value.error:g}}}")
    text = "\n".join(lines) + "\n"
    _check_round_trip(text, templates)
    return text


def _quoted(text: str) -> str:
    """A YAML double-quoted scalar (JSON's escapes are YAML's)."""
    return json.dumps(text, ensure_ascii=False)


def _check_round_trip(text: str, templates: Sequence[LearntTemplate]) -> None:
    import yaml

    loaded: Any = yaml.safe_load(text)
    model = GestureSetFile.model_validate(loaded)
    if [g.gesture_name for g in model.gestures] != [t.name for t in templates]:
        raise AssertionError("the written gesture set does not read back as the learnt one")


@dataclass(frozen=True)
class TemplateTraining(ArmScores):
    """What :func:`train_templates` learnt, and how its templates scored the test rows."""

    templates: list[LearntTemplate] = field(default_factory=list)


def train_templates(
    angles: np.ndarray,
    labels: Sequence[str] | np.ndarray,
    train: np.ndarray,
    test: np.ndarray,
    *,
    gestures: Sequence[str] = (),
    none: Sequence[str] = (),
    options: TemplateOptions | None = None,
) -> TemplateTraining:
    """Learn templates on the ``train`` rows and score the ``test`` rows (row indices);
    ``gestures`` and ``none`` choose the classes as :func:`choose_classes` says."""
    rows = choose_rows(labels, train, test, gestures=gestures, none=none)
    x = np.asarray(angles, dtype=float)
    templates = learn_templates(
        x[rows.train], rows.labels[rows.train], none_labels=rows.none_classes, options=options
    )
    said = np.array(to_recognizer(templates).predict(x[rows.test]) if len(rows.test) else [], dtype=object)
    dropped = int((~np.isfinite(x[rows.train]).all(axis=1)).sum())
    return TemplateTraining(**rows.scores(said, dropped_rows=dropped), templates=templates)
