"""Spotting gestures in real continuous recordings by naming every frame, scikit-learn style.

A real recording is not gestures separated by still pauses: the hand wanders between
gestures, gestures flow into each other, and a static gesture (one, two, OK) is a shape
held for a moment, not an absence of motion. :class:`FrameSpotter` therefore does not ask
"motion or stillness?". It names every frame: one of the gestures, or ``none`` (anything
else the hand does), from the frame's context (see :mod:`wigwag.recognizers.spotting.context`), with a
small MLP trained on frames of real recordings (their ground truth says which frames are
gestures; all others are ``none``) and of isolated gesture examples. Then:

1. frame probabilities are averaged over ``smooth`` frames centred on each frame;
2. a frame is a gesture frame when its most probable class is a gesture with at least
   ``threshold``;
3. a run of frames of one gesture is one performance; gaps of up to ``merge_gap`` frames
   of ``none`` inside it are bridged; a run shorter than ``min_frames`` is noise; an
   ended run's end is moved ``extend_end`` frames later (default 0);
4. each performance is reported once, when it has ended: name, first and last frame,
   and its mean probability. Online (``confirm`` > 0), :meth:`FrameSpotter.update`
   reports it earlier, the first frame its run has ``confirm`` frames (and at least
   ``min_frames``, so it is one that would be kept when it ends) with a mean probability
   of at least ``confirm_score``; its end is then that frame, its score the mean so far,
   and it is not reported again when it ends.

The same steps run in :meth:`FrameSpotter.spot` (a whole recording) and
:meth:`FrameSpotter.update` (one frame at a time, live); both give the same detections,
but for the end and score of an online report: ``spot`` always lists whole performances.
Live, a performance is reported ``half_width + smooth // 2 + merge_gap + 1`` frames after
its last frame: the context needs the frames after it, and a short gap may still close.
Online, a run is reported ``half_width + smooth // 2`` frames after the frame that
confirms it, often before the gesture ends. Model files written before ``confirm`` and
``extend_end`` existed load with them off.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, Self

import numpy as np

from wigwag.errors import ConfigError
from wigwag.modelfile import (
    model_format,
    open_model_file,
    require_int,
    require_names,
    require_number,
    require_seed,
    write_model_file,
)
from wigwag.recognizers.base import ConstructorOptions
from wigwag.recognizers.mlp import fit_mlp_ensemble, standardisation
from wigwag.recognizers.spotting.context import CONTEXT_FEATURES, context_width
from wigwag.recognizers.spotting.detector import Detection
from wigwag.types import NOTHING

__all__ = ["FORMAT", "FrameSpotter", "is_frame_spotter"]

logger = logging.getLogger(__name__)

#: The model file's format tag.
FORMAT = "wigwag.frame_spotter/1"
_MAX_UNITS = 100_000
_MAX_MEMBERS = 100
_MAX_FRAMES = 10_000  # far above any window, smoothing or gap a gesture could need


def is_frame_spotter(path: str | Path) -> bool:
    """Whether ``path`` is a model file written by :meth:`FrameSpotter.save`."""
    return model_format(path) == FORMAT


@dataclass
class _Run:
    label: int
    start: int
    end: int
    score_sum: float
    frames: int
    confirmed: bool = False  # reported while under way (online): not reported again when it ends


class _Report(NamedTuple):
    """A performance the runs give: ``ended`` when it is over (its whole extent, what
    :meth:`FrameSpotter.spot` lists), ``live`` when :meth:`FrameSpotter.update` reports it
    (an early report while under way, whose end is the frame so far, or an end not
    reported early)."""

    detection: Detection
    ended: bool
    live: bool


class _Performances:
    """Step 3 and 4 of the spotter: runs of one gesture's frames, each reported once; with
    ``confirm``, once it has lasted that long with a mean probability of ``confirm_score``."""

    def __init__(
        self,
        classes: Sequence[str],
        *,
        min_frames: int,
        merge_gap: int,
        confirm: int = 0,
        confirm_score: float = 0.0,
        extend_end: int = 0,
    ) -> None:
        self.classes = list(classes)
        self.min_frames = min_frames
        self.merge_gap = merge_gap
        self.confirm = confirm
        self.confirm_score = confirm_score
        self.extend_end = extend_end
        self.run: _Run | None = None

    def push(self, index: int, label: int | None, score: float) -> list[_Report]:
        """One frame's gesture (``None``: not a gesture frame); the performances it ends or confirms."""
        run = self.run
        if label is None:
            return self.close(index) if run is not None and index - run.end > self.merge_gap else []
        if run is not None and label == run.label and index - run.end - 1 <= self.merge_gap:
            run.end, run.score_sum, run.frames = index, run.score_sum + score, run.frames + 1
            return self._confirmed(run)
        ended = self.close(index - 1)
        self.run = _Run(label, index, index, score, 1)
        return ended + self._confirmed(self.run)

    def _confirmed(self, run: _Run) -> list[_Report]:
        """The run as an early report, the first frame it is certain: long enough to be kept
        when it ends (so ``spot`` lists it too) and to be trusted, and probable enough."""
        if (
            not self.confirm
            or run.confirmed
            or run.frames < self.confirm
            or run.end - run.start + 1 < self.min_frames
            or run.score_sum / run.frames < self.confirm_score
        ):
            return []
        run.confirmed = True
        return [_Report(self._detection(run), ended=False, live=True)]

    def close(self, upto: int) -> list[_Report]:
        """The run under way ends; ``upto`` is the newest frame seen, which ``extend_end``
        does not pass."""
        run, self.run = self.run, None
        if run is None or run.end - run.start + 1 < self.min_frames:
            return []
        whole = self._detection(run, end=max(min(run.end + self.extend_end, upto), run.end))
        return [_Report(whole, ended=True, live=not run.confirmed)]

    def _detection(self, run: _Run, *, end: int | None = None) -> Detection:
        return Detection(
            self.classes[run.label], run.start, run.end if end is None else end, run.score_sum / run.frames
        )


class FrameSpotter(ConstructorOptions):
    """Continuous recording (T, D) → the gestures in it, by naming every frame.

    ``__init__`` only stores options; ``fit`` learns ``classes_`` (the gestures and
    ``none_label``) and the network. ``features`` is a kind of
    :data:`~wigwag.recognizers.spotting.context.CONTEXT_FEATURES` with ``half_width`` and ``step``;
    ``hidden``, ``alpha`` and ``n_models`` shape the MLP ensemble; ``every`` trains on every
    n-th frame (neighbouring frames are near-copies); ``smooth``, ``threshold``,
    ``min_frames`` and ``merge_gap`` are the steps of the module's description;
    ``confirm`` (frames, 0: off) and ``confirm_score`` make :meth:`update` online;
    ``extend_end`` moves an ended performance's end that many frames later (never past the
    newest frame or into the next run), since frame labels cut gestures' ends short.
    """

    format = FORMAT

    classes_: np.ndarray
    mean_: np.ndarray
    scale_: np.ndarray
    n_features_in_: int  # values per raw frame, as ``spot`` and ``update`` take them
    coefs_: list[list[np.ndarray]]
    intercepts_: list[list[np.ndarray]]
    meta_: dict[str, Any]
    source_: str = ""

    def __init__(
        self,
        *,
        features: str = "leap",
        half_width: int = 15,
        step: int = 2,
        hidden: Sequence[int] = (128,),
        alpha: float = 0.01,
        n_models: int = 1,
        every: int = 2,
        max_iter: int = 200,
        smooth: int = 9,
        threshold: float = 0.6,
        min_frames: int = 12,
        merge_gap: int = 6,
        none_label: str = "none",
        random_state: int | None = 0,
        confirm: int = 0,
        confirm_score: float = 0.0,
        extend_end: int = 0,
    ) -> None:
        self.features = features
        self.half_width = half_width
        self.step = step
        self.hidden = tuple(hidden)
        self.alpha = alpha
        self.n_models = n_models
        self.every = every
        self.max_iter = max_iter
        self.smooth = smooth
        self.threshold = threshold
        self.min_frames = min_frames
        self.merge_gap = merge_gap
        self.none_label = none_label
        self.random_state = random_state
        self.confirm = confirm
        self.confirm_score = confirm_score
        self.extend_end = extend_end
        self.reset()

    def validate(self) -> None:
        """ConfigError for an option no model can have."""
        if self.features not in CONTEXT_FEATURES:
            raise ConfigError(
                f"frame spotter: unknown features {self.features!r}; known: {', '.join(CONTEXT_FEATURES)}"
            )
        for name in ("half_width", "step", "every", "max_iter", "smooth", "min_frames"):
            require_int(getattr(self, name), f"frame spotter: {name}", low=1, high=_MAX_FRAMES)
        require_int(self.merge_gap, "frame spotter: merge_gap", low=0, high=_MAX_FRAMES)
        require_int(self.confirm, "frame spotter: confirm", low=0, high=_MAX_FRAMES)
        require_int(self.extend_end, "frame spotter: extend_end", low=0, high=_MAX_FRAMES)
        require_number(self.confirm_score, "frame spotter: confirm_score", low=0.0, high=1.0)
        require_int(self.n_models, "frame spotter: n_models", low=1, high=_MAX_MEMBERS)
        for units in self.hidden:
            require_int(units, "frame spotter: hidden layer size", low=1, high=_MAX_UNITS)
        require_number(self.alpha, "frame spotter: alpha", low=0.0)
        require_number(self.threshold, "frame spotter: threshold", low=0.0, high=1.0)
        if not isinstance(self.none_label, str) or not self.none_label:
            raise ConfigError(f"frame spotter: none_label must be a name, got {self.none_label!r}")
        require_seed(self.random_state, "frame spotter: random_state")

    # -- features and frame probabilities ---------------------------------------------------

    def context(self, frames: np.ndarray) -> np.ndarray:
        """Each frame's context features (T, F)."""
        function = CONTEXT_FEATURES[self.features]
        return function(np.asarray(frames, dtype=float), half_width=self.half_width, step=self.step)

    def fit(self, streams: Sequence[np.ndarray], frame_labels: Sequence[Sequence[str] | np.ndarray]) -> Self:
        """Learn from recordings (each (T, D)) and a label per frame (a gesture or ``none_label``).

        Isolated gesture examples are streams whose frames all carry their gesture. Frames
        with NaN features (a lost hand) are left out.
        """
        self.validate()
        if not streams or len(streams) != len(frame_labels):
            raise ValueError(f"{len(streams)} streams but {len(frame_labels)} label lists")
        rows, names = [], []
        for stream, labels in zip(streams, frame_labels, strict=True):
            if len(stream) != len(labels):
                raise ValueError(f"a stream of {len(stream)} frames has {len(labels)} labels")
            x = self.context(stream)[:: self.every]
            y = np.asarray(labels, dtype=object)[:: self.every]
            keep = np.isfinite(x).all(axis=1)
            rows.append(x[keep])
            names.append(y[keep])
        x, y = np.concatenate(rows), np.concatenate(names)
        self.n_features_in_ = int(np.asarray(streams[0]).shape[1])
        self.classes_ = np.array(sorted(set(y.tolist()) | {self.none_label}), dtype=object)
        if len(self.classes_) < 2:
            raise ValueError("need at least one gesture besides none to train a spotter")
        self.mean_, self.scale_ = standardisation(x)
        z = (x - self.mean_) / self.scale_
        nets = fit_mlp_ensemble(
            z,
            y,
            members=self.n_models,
            seed=0 if self.random_state is None else self.random_state,
            hidden_layer_sizes=self.hidden,
            alpha=self.alpha,
            early_stopping=True,
            max_iter=self.max_iter,
        )
        self.coefs_, self.intercepts_ = [], []
        for mlp in nets:
            # A class with no training frame (none, when every stream is a gesture) gets no
            # output: widen the last layer so the weights match classes_, never winning.
            coefs, intercepts = [np.asarray(c) for c in mlp.coefs_], [np.asarray(b) for b in mlp.intercepts_]
            if len(mlp.classes_) == 2 or list(mlp.classes_) != list(self.classes_):
                coefs[-1], intercepts[-1] = _outputs_for(
                    mlp.classes_, self.classes_, coefs[-1], intercepts[-1]
                )
            self.coefs_.append(coefs)
            self.intercepts_.append(intercepts)
        logger.info("frame spotter: %d frames, %d classes", len(z), len(self.classes_))
        return self

    def proba_from_context(self, context: np.ndarray) -> np.ndarray:
        """Class probabilities (T, C) of context rows; a row with NaN is all ``none``."""
        ok = np.isfinite(context).all(axis=1)
        proba = np.zeros((len(context), len(self.classes_)))
        proba[~ok, self._none_index] = 1.0
        if ok.any():
            members = []
            for coefs, intercepts in zip(self.coefs_, self.intercepts_, strict=True):
                h = (context[ok] - self.mean_) / self.scale_
                for w, b in zip(coefs[:-1], intercepts[:-1], strict=True):
                    h = np.maximum(h @ w + b, 0.0)
                out = h @ coefs[-1] + intercepts[-1]
                out = np.exp(out - out.max(axis=1, keepdims=True))
                members.append(out / out.sum(axis=1, keepdims=True))
            proba[ok] = np.mean(members, axis=0)
        return proba

    def frame_proba(self, frames: np.ndarray) -> np.ndarray:
        """Each frame's class probabilities (T, len(classes_)), before smoothing."""
        return self.proba_from_context(self.context(frames))

    def predict_proba(self, frames: np.ndarray) -> np.ndarray:
        """Each frame's smoothed class probabilities (T, len(classes_)) of a recording (T, D):
        what :meth:`decision` and the spotter decide from."""
        self._check_width(frames)
        return self.smoothed(self.frame_proba(frames))

    def decision(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each frame's gesture (``nothing`` for the none class or under the threshold) and
        its smoothed probability, for a recording (T, D). Frame by frame: :meth:`spot`
        gives the performances."""
        answers = [self._gesture(row) for row in self.predict_proba(frames)]
        names = [NOTHING if label is None else str(self.classes_[label]) for label, _ in answers]
        return np.array(names, dtype=object), np.array([score for _, score in answers], dtype=float)

    def predict(self, frames: np.ndarray) -> np.ndarray:
        """The names of :meth:`decision`."""
        return self.decision(frames)[0]

    @property
    def _none_index(self) -> int:
        return int(np.flatnonzero(self.classes_ == self.none_label)[0])

    def _gesture(self, smoothed: np.ndarray) -> tuple[int | None, float]:
        top = int(np.argmax(smoothed))
        score = float(smoothed[top])
        if top == self._none_index or score < self.threshold:
            return None, score
        return top, score

    # -- a whole recording -------------------------------------------------------------------

    def smoothed(self, proba: np.ndarray) -> np.ndarray:
        """Probabilities averaged over ``smooth`` frames centred on each (fewer at the ends)."""
        half = self.smooth // 2
        padded = np.concatenate([np.zeros((1, proba.shape[1])), np.cumsum(proba, axis=0)])
        index = np.arange(len(proba))
        low, high = np.maximum(index - half, 0), np.minimum(index + half, len(proba) - 1) + 1
        return np.asarray((padded[high] - padded[low]) / (high - low)[:, None])

    def spot(self, frames: np.ndarray) -> list[Detection]:
        """Every performance in a recording (T, D), in order."""
        self._check_width(frames)
        return self.performances(self.frame_proba(frames))

    def performances(self, proba: np.ndarray) -> list[Detection]:
        """Steps 1 to 4 on a recording's frame probabilities (T, C), from :meth:`frame_proba`."""
        runs = self._performances()
        reports = []
        for index, row in enumerate(self.smoothed(proba)):
            reports += runs.push(index, *self._gesture(row))
        reports += runs.close(len(proba) - 1)
        return [r.detection for r in reports if r.ended]

    def _performances(self) -> _Performances:
        return _Performances(
            [str(c) for c in self.classes_],
            min_frames=self.min_frames,
            merge_gap=self.merge_gap,
            confirm=self.confirm,
            confirm_score=self.confirm_score,
            extend_end=self.extend_end,
        )

    def _check_width(self, frames: np.ndarray) -> None:
        shape = np.shape(frames)
        if len(shape) != 2 or shape[1] != self.n_features_in_:
            source = self.source_ or "the spotter"
            raise ValueError(f"{source} takes frames of {self.n_features_in_} values, got shape {shape}")

    # -- live, one frame at a time ---------------------------------------------------------------

    def reset(self) -> None:
        """Forget the stream (a new recording, or the hand was lost)."""
        self._seen = 0
        # Raw frames: a window and one before it, for the speed at the window's first frame.
        self._raw: deque[np.ndarray] = deque(maxlen=2 * self.half_width + 2)
        self._proba: deque[np.ndarray] = deque(maxlen=2 * (self.smooth // 2) + 1)
        self._proba_from = 0  # frame index of self._proba[0]
        self._ranked = 0  # frames handed to the performances so far
        self._runs: _Performances | None = None
        self._pending: list[Detection] = []  # reports an update has not returned yet

    @property
    def latency(self) -> int:
        """Frames between a performance's last frame and :meth:`update` reporting it when
        it ends (not online: an online report comes ``half_width + smooth // 2`` frames
        after the frame that confirms it)."""
        return self.half_width + self.smooth // 2 + self.merge_gap + 1

    @property
    def confirm_latency(self) -> int:
        """Frames between the frame that confirms a run (online) and :meth:`update` reporting it."""
        return self.half_width + self.smooth // 2

    @property
    def open_performance(self) -> str | None:
        """The gesture of the run of frames under way in the stream (reported once it
        ends, if long enough), or None. It trails the newest frame by ``half_width +
        smooth // 2`` frames."""
        run = None if self._runs is None else self._runs.run
        return None if run is None else str(self.classes_[run.label])

    def update(self, frame: np.ndarray, index: int | None = None) -> Detection | None:
        """Feed one frame (D,); returns a performance when one has just ended.

        Frame numbers in detections count from the first frame since :meth:`reset`;
        ``index`` is accepted for :class:`~wigwag.recognizers.spotting.detector.GestureSpotter`'s
        signature and not used.
        """
        row = np.asarray(frame, dtype=float).reshape(-1)
        if self._runs is None:  # the first frame: the window before it holds that frame
            self._raw.extend([row] * self._raw.maxlen)  # type: ignore[operator]
            self._runs = self._performances()
        self._raw.append(row)
        self._seen += 1
        centre = self._seen - 1 - self.half_width
        # One new frame is smoothed per update. It may end one performance and confirm the
        # next (confirm 1): the second waits for the next update, never lost.
        self._pending += self._rank(centre) if centre >= 0 else []
        return self._pending.pop(0) if self._pending else None

    def finish(self) -> list[Detection]:
        """Close the stream: the last frames' windows repeat the last frame. Returns every
        performance that ends with it (more than one when gestures end close together)."""
        if self._runs is None:
            return []
        found, self._pending = self._pending, []
        last = self._raw[-1]
        for centre in range(max(self._seen - self.half_width, 0), self._seen):
            self._raw.append(last)
            found += self._rank(centre)
        found += self._drain(upto=self._seen - 1)
        found += [r.detection for r in self._runs.close(self._seen - 1) if r.live]
        self.reset()
        return found

    def _rank(self, centre: int) -> list[Detection]:
        """Frame ``centre``'s window is complete: its probabilities, then every frame whose
        smoothing window is complete goes to the performances."""
        window = np.asarray(self._raw)
        context = self.context(window)[self.half_width + 1 : self.half_width + 2]
        self._proba.append(self.proba_from_context(context)[0])
        self._proba_from = centre - len(self._proba) + 1
        return self._drain(upto=centre - self.smooth // 2)

    def _drain(self, *, upto: int) -> list[Detection]:
        """Smoothed frames ``_ranked..upto`` to the performances; those that ended."""
        found: list[Detection] = []
        assert self._runs is not None
        half = self.smooth // 2
        newest = self._proba_from + len(self._proba) - 1
        while self._ranked <= upto:
            low, high = max(self._ranked - half, 0), min(self._ranked + half, newest)
            rows = [self._proba[i - self._proba_from] for i in range(low, high + 1)]
            label, score = self._gesture(np.mean(rows, axis=0))
            found += [r.detection for r in self._runs.push(self._ranked, label, score) if r.live]
            self._ranked += 1
        return found

    # -- files -----------------------------------------------------------------------------------

    def save(self, path: str | Path, **extra: Any) -> Path:
        """Write the model to one ``.npz`` (arrays + JSON metadata; no pickle)."""
        meta = {
            "format": FORMAT,
            "options": self._options(),
            "classes": self.classes_.tolist(),
            "values_per_frame": self.n_features_in_,
            **extra,
        }
        arrays: dict[str, np.ndarray] = {"mean": self.mean_, "scale": self.scale_}
        for m, (coefs, intercepts) in enumerate(zip(self.coefs_, self.intercepts_, strict=True)):
            arrays |= {f"coef_{m}_{i}": c for i, c in enumerate(coefs)}
            arrays |= {f"intercept_{m}_{i}": b for i, b in enumerate(intercepts)}
        return write_model_file(path, meta, arrays)

    @classmethod
    def load(cls, path: str | Path) -> FrameSpotter:
        """Read a model written by :meth:`save`; never unpickles anything (ConfigError otherwise)."""
        meta, arrays = open_model_file(path, format=FORMAT, what="frame spotter")
        options = meta.get("options")
        if not isinstance(options, dict):
            raise arrays.error("no options in the spotter's metadata")
        try:
            model = cls(**options)
            model.validate()
            classes = require_names(meta.get("classes"), "classes", min_count=2, unique=True)
            values = require_int(meta.get("values_per_frame"), "values_per_frame", low=1, high=100_000)
            if model.none_label not in classes:
                raise ConfigError(f"classes {classes} lack the none label {model.none_label!r}")
            width = context_width(model.features, values, half_width=model.half_width, step=model.step)
        except (TypeError, ValueError, ConfigError) as err:
            raise arrays.error(f"bad metadata in the spotting model: {err}") from err
        model.meta_ = meta
        model.source_ = str(path)
        model.classes_ = np.array(classes, dtype=object)
        model.n_features_in_ = values
        model.mean_ = arrays.floats("mean", (width,))
        model.scale_ = arrays.floats("scale", (width,), positive=True)
        model.coefs_, model.intercepts_ = arrays.mlp(
            inputs=width, hidden=model.hidden, outputs=len(classes), members=model.n_models
        )
        arrays.finish()
        return model


def _outputs_for(
    trained: np.ndarray, wanted: np.ndarray, coef: np.ndarray, intercept: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The last layer with one output per ``wanted`` class: scikit-learn's outputs where it
    trained one (its binary net has a single logistic output, ``[-z, z]`` as softmax), and
    a never-winning output for a class it never saw."""
    if len(trained) == 2:
        coef, intercept = (
            np.concatenate([-coef / 2, coef / 2], axis=1),
            np.concatenate([-intercept / 2, intercept / 2]),
        )
    out_coef = np.zeros((coef.shape[0], len(wanted)))
    out_intercept = np.full(len(wanted), -50.0)
    for j, name in enumerate(trained):
        k = int(np.flatnonzero(wanted == name)[0])
        out_coef[:, k], out_intercept[k] = coef[:, j], intercept[j]
    return out_coef, out_intercept
