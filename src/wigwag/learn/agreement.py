"""How far a run agrees with a recording: commands against a ``--log``
(:func:`commands_from_log`, :func:`compare_commands`) and a recognizer against the recorded
gestures (:func:`recorded_labels`, :func:`recognize_session`, :func:`score_session`).

It lives in ``learn`` rather than ``bags``: it compares decisions (it runs a tracker and a
recognizer over the recorded skeletons and scores them with :mod:`wigwag.learn.metrics`),
while :mod:`wigwag.bags` only writes and reads the files, below every stage."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from wigwag import progress
from wigwag.bags.reader import Session
from wigwag.codec.jsonl import decode
from wigwag.errors import SourceError
from wigwag.types import NOTHING, Gesture

if TYPE_CHECKING:
    from wigwag.learn.metrics import Evaluation
    from wigwag.recognizers.base import Recognizer
    from wigwag.tracking import OperatorTracker

__all__ = ["commands_from_log", "compare_commands", "recognize_session", "recorded_labels", "score_session"]

logger = logging.getLogger(__name__)


def commands_from_log(path: str | Path) -> list[tuple[float, dict[str, Any]]]:
    """Every command of a ``--log`` JSON-lines file as ``(t, command_as_dict)``, in order,
    the exit stop included: the shape of :attr:`Session.commands`."""
    path = Path(path)
    commands: list[tuple[float, dict[str, Any]]] = []
    try:
        with path.open(encoding="utf-8") as lines:
            for number, line in enumerate(lines, 1):
                if not line.strip():
                    continue
                try:
                    value = decode(line)
                    commands += [(float(value["t"]), dict(c)) for c in value.get("commands", [])]
                except (ValueError, KeyError, TypeError) as err:
                    raise SourceError(f"{path}:{number}: not a wigwag log line: {err}") from err
    except OSError as err:
        raise SourceError(f"{path}: cannot read the log: {err}") from err
    return commands


def compare_commands(
    expected: Sequence[tuple[float, dict[str, Any]]],
    actual: Sequence[tuple[float, dict[str, Any]]],
    *,
    time_tolerance: float = 1e-4,
    limit: int = 10,
) -> list[str]:
    """The differences between two command lists (empty when they agree), at most ``limit``.

    Commands must match in order, type and every value; times within ``time_tolerance``
    seconds (a ``--log`` rounds them to 0.1 ms; a bag keeps them exact).
    """
    differences: list[str] = []
    if len(expected) != len(actual):
        differences.append(f"{len(expected)} commands expected, {len(actual)} sent")
    for i, ((t_a, a), (t_b, b)) in enumerate(zip(expected, actual, strict=False)):
        if len(differences) >= limit:
            break
        if a != b or abs(t_a - t_b) > time_tolerance:
            differences.append(f"command {i}: expected {a} at {t_a:.4f} s, got {b} at {t_b:.4f} s")
    return differences


# --- Scoring a recognizer on a recording ------------------------------------------------


def _top(gestures: Sequence[Gesture]) -> str:
    scored = [g for g in gestures if math.isfinite(g.score)]
    return max(scored, key=lambda g: g.score).name if scored else NOTHING


def recorded_labels(session: Session, *, stable: bool = False) -> list[str]:
    """One label per recorded frame: the recorded recognizer's top gesture (``nothing``
    when it gave none), or with ``stable`` the filter's event in force at that frame.

    These are the recording pipeline's answers, not ground truth: scoring a model against
    them measures agreement with that pipeline.
    """
    if not stable:
        by_frame = {index: _top(gestures) for _, index, gestures in session.gestures}
        return [by_frame.get(frame.index, NOTHING) for frame in session.frames]
    changes = sorted(((float(e["t"]), e.get("name")) for e in session.events), key=lambda c: c[0])
    labels: list[str] = []
    current: str | None = None
    position = 0
    for frame in session.frames:
        while position < len(changes) and changes[position][0] <= frame.t:
            current = changes[position][1]
            position += 1
        labels.append(current or NOTHING)
    return labels


def recognize_session(
    session: Session,
    recognizer: Recognizer,
    *,
    tracker: OperatorTracker | None = None,
    on_frame: Callable[[int], None] | None = None,
) -> list[str]:
    """One label per recorded frame from ``recognizer`` (its top gesture, or ``nothing``),
    the operator chosen afresh by ``tracker`` (a default :class:`OperatorTracker`) as a
    live run would."""
    from wigwag.tracking import OperatorTracker

    tracker = tracker or OperatorTracker()
    labels = []
    for i, frame in enumerate(progress.track(session.frames, "recorded frames")):
        operator = tracker.update(frame.skeletons, frame.t)
        labels.append(_top(recognizer.recognize(frame.skeletons, operator, frame.t)))
        if on_frame is not None:
            on_frame(i + 1)
    return labels


def score_session(
    session: Session,
    recognizer: Recognizer,
    *,
    known: Sequence[str],
    stable: bool = False,
    tracker: OperatorTracker | None = None,
) -> Evaluation:
    """How far ``recognizer`` (whose classes are ``known``) agrees, frame by frame, with
    the gestures recorded in ``session`` (:func:`recorded_labels`): per-class precision and
    recall and a confusion matrix, recorded labels as the rows. Recorded gestures outside
    ``known`` count as the open set. Raises SourceError for a session without frames."""
    from wigwag.learn.metrics import evaluate

    if not session.frames:
        raise SourceError(f"{session.path}: no recorded frames to score")
    truth = recorded_labels(session, stable=stable)
    _warn_of_foreign_names(session, truth, known)
    predicted = recognize_session(session, recognizer, tracker=tracker)
    return evaluate(truth, predicted, known=known)


def _warn_of_foreign_names(session: Session, truth: Sequence[str], known: Sequence[str]) -> None:
    """One warning when the recording's gesture names are not the model's classes: a model
    of other gestures (hand signs on an arm recording, say) scores only its silences."""
    recorded = sorted(set(truth) - {NOTHING})
    foreign = [name for name in recorded if name not in set(known)]
    if not foreign:
        return
    frames = sum(label in foreign for label in truth)
    classes = ", ".join(sorted(known)) or "none"
    if len(foreign) == len(recorded):
        said = f"none of the recording's gesture names ({', '.join(foreign)}) is a class of the model"
    else:
        said = f"the recording's gestures {', '.join(foreign)} are not classes of the model"
    logger.warning(
        "%s: %s (%s); their %d of %d frames are scored as the open set, where agreeing "
        "means that the model said nothing",
        session.path, said, classes, frames, len(truth),
    )  # fmt: skip
