"""Arm-motion gestures live: a trained sequence model over a sliding window of the
operator's arm features (issue 28; seed 004's HMMs are one such model).

:class:`ArmMotionRecognizer` holds any sequence model ``wigwag train`` writes (``hmm``,
``fused_hmm``, ``dtw``, ``minirocket``, ``ensemble``, ``mlp``). Each frame it turns the
operator's skeleton into one row of the feature set the model learnt from
(:func:`~wigwag.features.arm_motion.arm_motion_row` with the model's ``arm_features``;
``arm_sequence`` on floats, :mod:`wigwag.features.arm_sequence_row`) and
keeps the last ``window`` rows. It is a window classifier with the models' open-set rule,
so a continuous stream gets a gesture or ``nothing`` on every frame:

- once the window is full, every ``step``-th frame the window is classified as one whole
  sequence, by the model's own ``decision``: its ``threshold`` on the top probability and
  its ``none_labels`` (a ``none`` class of arm movements that are no gesture) answer
  ``nothing``; the answer stands until the next classification;
- a model file that records a novelty rule (``arm_novelty``, :mod:`.arm_novelty`, learnt by
  ``wigwag train``) answers ``nothing`` for a window unlike every training sequence, before
  the model is asked, whatever its kind;
- a window holding a row of NaN (a lost operator, a missing joint, no world points for a
  set that needs them) is not classified: the answer is ``nothing`` until ``window``
  finite rows have come again;
- a motion gesture is the frame's only answer; while the motion side answers ``nothing``
  the ``static`` recognizer's answers (the arm poses of the gesture set) pass unchanged,
  as dynamic hand gestures take priority over static ones (recognizers/dynamic_hands.py).

The answers go to the stability filter and teleop as any recognizer's. The same rows in
the same order give the same answers, so replaying a recording gives what ``eval`` gives
on its sequences: ``benchmarks/eval_arm_motion_live.py`` checks it on NATOPS.

Window length: the model file's ``sequence_frames`` (the median length of its training
sequences, which ``wigwag train`` records), else the ``frames`` of a MiniRocket model,
else ``window`` must be given.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from wigwag import jit
from wigwag.errors import ConfigError
from wigwag.features.arm_motion import ARM_MOTION_FEATURE_NAMES
from wigwag.features.arm_sequence_row import live_arm_motion_row
from wigwag.modelfile import read_model_file, require_int, require_names
from wigwag.models import resolve_model
from wigwag.recognizers.arm_novelty import NoveltyRule
from wigwag.recognizers.base import Recognizer
from wigwag.types import NOTHING, Gesture, Skeleton

if TYPE_CHECKING:
    # Imported when a model is loaded: the sequence package pulls in every model kind.
    from wigwag.recognizers.sequence import SequenceClassifier

__all__ = [
    "ArmMotionRecognizer",
    "arm_motion_features",
    "arm_motion_vocabulary",
    "arm_motion_window",
    "default_step",
    "load_arm_motion_model",
    "with_arm_motion",
]

logger = logging.getLogger(__name__)

#: Frames between two classifications by model kind, so the stage costs at most about 1 ms
#: a frame (benchmarks/eval_arm_motion_live.py, docs/arm_motion.md): an HMM window of 51
#: NATOPS frames costs 0.3 to 0.5 ms (discrete) and 1.1 ms (Gaussian, tied), a DTW,
#: MiniRocket or ensemble one 2.4 to 3.5 ms of CPU (2.6 to 6.7 ms of wall time) on their
#: one-window paths, under a load of 5 to 12 on two cores.
STEPS = {"hmm": 3, "fused_hmm": 3}
#: The step of every other kind (DTW, MiniRocket, the ensemble, the MLP).
SLOW_STEP = 15


def default_step(model: SequenceClassifier) -> int:
    """The frames between two classifications of ``model``: :data:`STEPS` by its kind."""
    return STEPS.get(model.name, SLOW_STEP)


StaticSide = TypeVar("StaticSide", bound=Recognizer)
#: The feature sets made from world points: NaN on a source without them (OpenPose JSON).
_WORLD_SETS = ("arm_sequence", "natops_points")

#: Bound on a window read from a model file (the sequence models' own bound).
MAX_FRAMES = 10_000


def arm_motion_features(meta: dict[str, Any], source: str = "") -> str:
    """The feature set a model learnt from: its metadata's ``arm_features``, else the one
    set whose width is the model's ``n_features_in`` (NATOPS' 24 channels are
    ``natops_points``). ConfigError when neither names a set."""
    named = meta.get("arm_features")
    where = source or "the model"
    width = meta.get("n_features_in")
    if named is None:
        matches = [name for name, columns in ARM_MOTION_FEATURE_NAMES.items() if len(columns) == width]
        if len(matches) != 1:
            raise ConfigError(
                f"{where}: no arm_features in its metadata and {width} features per frame match no one "
                f"arm feature set ({_widths()}); train it on arm-motion rows"
            )
        logger.info("%s: no arm_features recorded; %d features per frame: %s", where, width, matches[0])
        return matches[0]
    if named not in ARM_MOTION_FEATURE_NAMES:
        raise ConfigError(
            f"{where}: arm_features {named!r} is not one of {', '.join(ARM_MOTION_FEATURE_NAMES)}"
        )
    if width != len(ARM_MOTION_FEATURE_NAMES[named]):
        raise ConfigError(
            f"{where}: arm_features {named} has {len(ARM_MOTION_FEATURE_NAMES[named])} columns, "
            f"but the model takes {width} features per frame"
        )
    return str(named)


def _widths() -> str:
    return ", ".join(f"{name}: {len(columns)}" for name, columns in ARM_MOTION_FEATURE_NAMES.items())


def arm_motion_window(meta: dict[str, Any], source: str = "") -> int:
    """The window a model classifies: its ``sequence_frames``, else a MiniRocket model's
    ``frames``; ConfigError when the file records neither."""
    options = _options(meta)
    for value, what in ((meta.get("sequence_frames"), "sequence_frames"), (options.get("frames"), "frames")):
        if value is not None:
            return require_int(value, f"{source or 'the model'}: {what}", low=2, high=MAX_FRAMES)
    raise ConfigError(
        f"{source or 'the model'}: it does not record its training sequences' length (sequence_frames); "
        "train it again with this wigwag, or give the window"
    )


def _options(meta: dict[str, Any]) -> dict[str, Any]:
    """A model file's constructor options ({} when its metadata holds none)."""
    options = meta.get("options")
    return options if isinstance(options, dict) else {}


def arm_motion_vocabulary(static: Sequence[str], path: str | Path | None) -> list[str]:
    """The gestures of the static side, then those a model file answers (its classes but
    its none labels), from its metadata alone, for the stages after the recognizer (the
    controller node has none). ``path`` None: the static side's alone."""
    static = [str(name) for name in static]
    if path is None:
        return static
    return static + [name for name in _motion_classes(path) if name not in static]


def _motion_classes(path: str | Path) -> list[str]:
    path = resolve_model(path)
    meta, _ = read_model_file(path, what="arm-motion model")
    try:
        classes = require_names(meta.get("classes"), "classes", min_count=2, unique=True)
    except ConfigError as err:
        raise ConfigError(f"{path}: bad metadata in the model: {err}") from err
    options = _options(meta)
    none = {str(n) for n in options.get("none_labels", ())}
    return [name for name in classes if name not in none]


def load_arm_motion_model(path: str | Path) -> tuple[SequenceClassifier, dict[str, Any]]:
    """A sequence model file and its metadata (ConfigError for any other file)."""
    from wigwag.recognizers.sequence import load_sequence_model

    path = resolve_model(path)
    meta, _ = read_model_file(path, what="arm-motion model")
    return load_sequence_model(path), meta


def with_arm_motion(static: StaticSide, path: str | Path | None) -> StaticSide | ArmMotionRecognizer:
    """``static`` alone without a model file, else an :class:`ArmMotionRecognizer` over it."""
    return static if path is None else ArmMotionRecognizer.from_file(path, static=static)


class ArmMotionRecognizer:
    """Arm-motion gestures from a sliding window of one feature row per frame; the
    static recognizer's answers where no motion is recognized (see the module's text).

    ``model`` is a fitted :class:`SequenceClassifier`; ``features`` a key of
    :data:`~wigwag.features.arm_motion.ARM_MOTION_FEATURES`; ``window`` the frames
    classified at once; ``step`` the frames between classifications (1: every frame; None:
    :func:`default_step`); ``novelty`` the rule that refuses windows unlike the training
    sequences (None: none).
    """

    name = "arm_motion"

    def __init__(
        self,
        model: SequenceClassifier,
        *,
        features: str,
        window: int,
        step: int | None = None,
        static: Recognizer | None = None,
        novelty: NoveltyRule | None = None,
    ) -> None:
        if features not in ARM_MOTION_FEATURE_NAMES:
            raise ConfigError(
                f"arm motion: unknown features {features!r}; known: {', '.join(ARM_MOTION_FEATURE_NAMES)}"
            )
        width = len(ARM_MOTION_FEATURE_NAMES[features])
        if model.n_features_in_ != width:
            raise ConfigError(
                f"arm motion: the model takes {model.n_features_in_} features per frame, "
                f"{features} gives {width}"
            )
        require_int(window, "arm motion: window", low=2, high=MAX_FRAMES)
        step = default_step(model) if step is None else step
        require_int(step, "arm motion: step", low=1, high=MAX_FRAMES)
        self.model = model
        self.features = features
        self.window = window
        self.step = step
        self.static = static
        self.novelty = novelty
        self._lengths = [window]
        self._warned = False
        self.reset()

    @classmethod
    def from_file(
        cls,
        path: str | Path,
        *,
        static: Recognizer | None = None,
        window: int | None = None,
        step: int | None = None,
    ) -> ArmMotionRecognizer:
        """Built from a model file, its features and window from its metadata (see the module)."""
        model, meta = load_arm_motion_model(path)
        source = model.source_ or str(path)
        chosen = arm_motion_window(meta, source) if window is None else window
        features = arm_motion_features(meta, source)
        novelty = NoveltyRule.from_meta(meta, features=model.n_features_in_, source=source)
        return cls(model, features=features, window=chosen, step=step, static=static, novelty=novelty)

    def reset(self) -> None:
        """Forget the stream: the next frame starts a new window."""
        self._rows: deque[np.ndarray] = deque(maxlen=self.window)
        self._finite = 0  # rows since the last NaN row (a window is classified when it reaches window)
        self._since = 0  # frames since the last classification
        self._answer: Gesture | None = None

    @property
    def classes_(self) -> list[str]:
        """The static recognizer's classes, then the motion gestures (none labels left out)."""
        static = [str(c) for c in getattr(self.static, "classes_", [])]
        none = set(getattr(self.model, "none_labels", ()))
        motions = [str(c) for c in self.model.classes_ if str(c) not in none and str(c) not in static]
        return static + motions

    def warm_up(self) -> None:
        """Compile (or load from the cache) the model's kernels before the first frame."""
        # A fused or ensemble model's members have the kernels (the HMMs' forward pass).
        jit.warm_up(self.static, self.model, *getattr(self.model, "members_", ()))

    def observe(self, operator: Skeleton | None, t: float) -> Gesture | None:
        """Feed one frame's operator; the motion answer standing after it (a gesture or
        ``nothing``), or None while no full window of finite rows has been seen."""
        row = None if operator is None else live_arm_motion_row(operator, self.features)
        if row is None or not np.isfinite(row).all():
            self._finite, self._since, self._answer = 0, 0, None
            self._rows.clear()
            if operator is not None and operator.world is None and self.features in _WORLD_SETS:
                self._warn_no_world()
            return None
        self._rows.append(row)
        self._finite += 1
        if self._finite < self.window:
            return None
        self._since += 1
        if self._answer is None or self._since >= self.step:
            self._answer, self._since = self._classify(t), 0
        return self._answer

    def _warn_no_world(self) -> None:
        if not self._warned:
            logger.warning(
                "arm motion: the model's %s rows need metric world points, which this source's "
                "skeletons lack (MediaPipe Pose gives them): no arm motion can be recognized",
                self.features,
            )
        self._warned = True

    def _classify(self, t: float) -> Gesture:
        window = np.asarray(self._rows)
        if self.novelty is not None:
            # Before the model: its probabilities cannot say that no class fits the window.
            ratio = self.novelty.ratio(window)
            if ratio > self.novelty.limit:
                note = f"arm motion: novel window ({ratio:.1f} > {self.novelty.limit:.1f})"
                return Gesture(
                    NOTHING, 0.0, t, self.name, {"motion": True, "window": self.window, "note": note}
                )
        names, scores = self.model.decision(window, self._lengths)
        name, score = str(names[0]), float(scores[0])
        note = f"arm motion: {name} {score:.2f}" if name != NOTHING else "arm motion: none"
        payload = {"motion": True, "window": self.window, "note": note}
        return Gesture(name, score if name != NOTHING else 0.0, t, self.name, payload)

    def recognize(self, skeletons: Sequence[Skeleton], operator: Skeleton | None, t: float) -> list[Gesture]:
        """The motion gesture when the window shows one, else the static recognizer's answers."""
        answer = self.observe(operator, t)
        if answer is not None and answer.name != NOTHING:
            return [Gesture(answer.name, answer.score, t, self.name, answer.payload)]
        if self.static is not None:
            return self.static.recognize(skeletons, operator, t)
        return [] if answer is None else [Gesture(NOTHING, 0.0, t, self.name, answer.payload)]
