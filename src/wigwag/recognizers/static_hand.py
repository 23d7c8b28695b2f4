"""A trainable static hand-gesture classifier (the "static gestures" of seed 001,
docs/seeds.md), scikit-learn style.

Landmarks (N, 21, 2|3) go through a configurable feature pipeline (``takahashi``,
``shape`` or both, from :mod:`wigwag.features.hand`), are standardised, and are
classified by a small MLP (default) or a 1-nearest-neighbour baseline. An unknown pose
answers ``nothing``: when the top probability is under ``threshold``, or when the top class
is one of ``none_labels`` (an explicit "no gesture" class in the data).

Models are saved as one ``.npz`` holding arrays and a JSON metadata string, and are loaded
with ``allow_pickle=False``: a shared model file cannot run code. Prediction is a numpy
forward pass over the saved weights, so loading needs no scikit-learn object at all.
"""

from __future__ import annotations

import logging
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from wigwag.errors import ConfigError
from wigwag.features.hand import FEATURE_SETS, feature_vector
from wigwag.modelfile import (
    ModelArrays,
    open_model_file,
    require_bool,
    require_int,
    require_names,
    require_number,
    require_seed,
    write_model_file,
)
from wigwag.recognizers.base import ConstructorOptions, open_set_decision, open_set_truth
from wigwag.recognizers.mlp import fit_mlp_ensemble, net_weights, standardisation

__all__ = ["DEFAULT_NOVELTY", "RECOGNIZERS", "HandAnswers", "StaticHandClassifier"]

logger = logging.getLogger(__name__)

#: The kinds of classifier ``fit`` can train.
RECOGNIZERS = ("mlp", "knn")
_FORMAT = "wigwag.static_hand/1"
_Model = TypeVar("_Model", bound="StaticHandClassifier")
#: Bounds on options read from a file: far above any trained model, low enough that a
#: damaged value cannot ask for gigabytes.
_MAX_UNITS = 100_000
_MAX_MEMBERS = 1_000
#: Values (rows x templates x features) of one block of the 1-NN distances: 32 MB of floats.
_KNN_BLOCK = 2**22

#: What ``wigwag train`` asks of the novelty check (see StaticHandClassifier): a hand
#: farther from its class than 90% of the class's own held-out frames, and than 95% of every
#: class's held-out frames pooled, is ``nothing``. 0.99 let kazuhito's left-out Close and
#: Pointer through at 0.13 and 0.17; 0.9 gives 0.08 and 0.04 for 0.009 of known-class
#: accuracy (benchmarks/eval_open_set.py); on kazuhito 0.8 and 0.7 change nothing more.
DEFAULT_NOVELTY = 0.9


class HandAnswers(ABC):
    """``predict`` and ``score`` of a hand classifier, from its ``decision`` over landmarks
    (N, 21, D) and their handedness."""

    none_labels: tuple[str, ...]

    @abstractmethod
    def decision(
        self, points: np.ndarray, handedness: Sequence[str | None] | None = None
    ) -> tuple[np.ndarray, np.ndarray]: ...

    def predict(self, points: np.ndarray, handedness: Sequence[str | None] | None = None) -> np.ndarray:
        return self.decision(points, handedness)[0]

    def score(
        self, points: np.ndarray, labels: Sequence[str], handedness: Sequence[str | None] | None = None
    ) -> float:
        """Mean accuracy; a none label counts as correct when the answer is ``nothing``."""
        return float(np.mean(self.predict(points, handedness) == open_set_truth(labels, self.none_labels)))


class StaticHandClassifier(HandAnswers, ConstructorOptions):
    """Hand pose → gesture name, with a probability and the answer ``nothing``.

    ``__init__`` only stores options; ``fit`` learns ``classes_`` and the weights.
    ``hidden``, ``alpha`` (L2), ``noise`` (std of Gaussian jitter added to copies of the
    training features, a dropout-like regulariser) and ``early_stopping`` shape the MLP;
    ``undersample`` trims every class to the smallest one's count, as its source offers.
    ``n_models`` MLPs from different seeds are averaged: on consecutive-frame data a single
    net's held-out accuracy swings by a few points with its seed, and the average does not.
    """

    #: What a model file of this class says it is; the joints (J, 2) it classifies; its
    #: feature sets by name. A subclass for another body part changes these and
    #: :meth:`_features`.
    FORMAT = _FORMAT
    WHAT = "static hand model"
    JOINTS = 21
    FEATURE_NAMES: tuple[str, ...] = tuple(FEATURE_SETS)

    # Learned by fit (or read by load).
    classes_: np.ndarray
    mean_: np.ndarray
    scale_: np.ndarray
    n_features_in_: int
    coefs_: list[list[np.ndarray]]  # per ensemble member, per layer
    intercepts_: list[list[np.ndarray]]
    n_iter_: int
    templates_: np.ndarray
    template_labels_: np.ndarray
    meta_: dict[str, Any]
    novelty_: _Novelty | None = None
    _stack: tuple[list[np.ndarray], list[np.ndarray]] | None = None

    def __init__(
        self,
        *,
        recognizer: str = "mlp",
        features: Sequence[str] = ("shape",),
        hidden: Sequence[int] = (128,),
        alpha: float = 0.1,
        n_models: int = 3,
        noise: float = 0.1,
        copies: int = 1,
        early_stopping: bool = True,
        max_iter: int = 300,
        undersample: bool = False,
        threshold: float = 0.5,
        none_labels: Sequence[str] = ("none",),
        mirror_left: bool = True,
        random_state: int = 0,
        novelty: float | None = None,
    ) -> None:
        self.recognizer = recognizer
        self.features = tuple(features)
        self.hidden = tuple(hidden)
        self.alpha = alpha
        self.n_models = n_models
        self.noise = noise
        self.copies = copies
        self.early_stopping = early_stopping
        self.max_iter = max_iter
        self.undersample = undersample
        self.threshold = threshold
        self.none_labels = tuple(none_labels)
        self.mirror_left = mirror_left
        self.random_state = random_state
        self.novelty = novelty

    def validate(self) -> None:
        """Raise ConfigError when an option that shapes the model or its answers is invalid.

        Runs at the start of ``fit`` and on every load, where the options come from a file.
        """
        if self.recognizer not in RECOGNIZERS:
            raise ConfigError(f"unknown recognizer {self.recognizer!r}; choose from {', '.join(RECOGNIZERS)}")
        features = require_names(list(self.features), "features", min_count=1)
        unknown = [name for name in features if name not in self.FEATURE_NAMES]
        if unknown:
            raise ConfigError(
                f"unknown {self.WHAT} feature sets {unknown}; known: {', '.join(self.FEATURE_NAMES)}"
            )
        for size in self.hidden:
            require_int(size, "hidden layer size", low=1, high=_MAX_UNITS)
        require_int(self.n_models, "n_models", low=0, high=_MAX_MEMBERS)
        require_number(self.threshold, "threshold")  # above 1: never sure, which switches answers off
        require_names(list(self.none_labels), "none_labels")
        if self.novelty is not None:
            require_number(self.novelty, "novelty", low=0.5, high=1.0)
        require_bool(self.mirror_left, "mirror_left")
        # Training options: a loaded model does not use them, but fit must not trip on them.
        require_number(self.alpha, "alpha", low=0.0)
        require_number(self.noise, "noise", low=0.0)
        require_int(self.copies, "copies", low=0, high=1_000)
        require_int(self.max_iter, "max_iter", low=1, high=10**9)
        require_bool(self.early_stopping, "early_stopping")
        require_bool(self.undersample, "undersample")
        require_seed(self.random_state, "random_state")

    # -- features ---------------------------------------------------------------------------

    def transform(self, points: np.ndarray, handedness: Sequence[str | None] | None = None) -> np.ndarray:
        """Feature rows (N, F) for landmarks (N, 21, D); rows with NaN stay NaN."""
        return self._features(np.asarray(points, dtype=float), handedness)

    def _features(self, points: np.ndarray, handedness: Sequence[str | None] | None) -> np.ndarray:
        if handedness is None:
            return feature_vector(points, self.features, mirror_left=self.mirror_left)
        sides = np.asarray(handedness, dtype=object)
        rows = np.empty((len(points), 0))
        for side in dict.fromkeys(sides.tolist()):
            mask = sides == side
            block = feature_vector(points[mask], self.features, handedness=side, mirror_left=self.mirror_left)
            if rows.shape[1] == 0:
                rows = np.full((len(points), block.shape[1]), np.nan)
            rows[mask] = block
        return rows

    # -- training ---------------------------------------------------------------------------

    def fit(
        self,
        points: np.ndarray,
        labels: Sequence[str],
        handedness: Sequence[str | None] | None = None,
        sample_weight: np.ndarray | None = None,
    ) -> StaticHandClassifier:
        """Learn from landmarks (N, 21, D) and label names; rows with NaN features are dropped.

        ``sample_weight`` (N,) weighs rows in the MLP's loss (the negatives of an explicit
        ``none`` class weigh as one class together, however many rows they have).
        """
        self.validate()
        x = self.transform(points, handedness)
        y = np.asarray(labels, dtype=object)
        if len(x) != len(y):
            raise ValueError(f"{len(x)} samples but {len(y)} labels")
        w = None if sample_weight is None else np.asarray(sample_weight, dtype=float)
        if w is not None and w.shape != (len(y),):
            raise ValueError(f"{len(y)} samples but sample_weight has shape {w.shape}")
        keep = np.isfinite(x).all(axis=1)
        if not keep.all():
            logger.warning("dropping %d of %d samples with missing landmarks", (~keep).sum(), len(x))
        x, y = x[keep], y[keep]
        w = None if w is None else w[keep]
        rng = np.random.default_rng(self.random_state)
        if self.undersample:
            if w is not None:
                raise ValueError("undersample and sample_weight do not go together")
            x, y = _undersample(x, y, rng)
        self.classes_ = np.array(sorted(set(y.tolist())), dtype=object)
        if len(self.classes_) < 2:
            raise ValueError(f"need at least two classes to train, got {self.classes_.tolist()}")
        self.mean_, self.scale_ = standardisation(x)
        z = (x - self.mean_) / self.scale_
        self.n_features_in_ = x.shape[1]
        self.novelty_ = None if self.novelty is None else self._fit_novelty(z, y)
        if self.recognizer == "knn":
            self.templates_, self.template_labels_ = z, np.searchsorted(self.classes_, y)
            return self
        if self.noise > 0 and self.copies > 0:
            jitter = [z + rng.normal(0.0, self.noise, z.shape) for _ in range(self.copies)]
            z, y = np.vstack([z, *jitter]), np.concatenate([y] * (self.copies + 1))
            w = None if w is None else np.concatenate([w] * (self.copies + 1))
        self._stack = None
        nets = fit_mlp_ensemble(
            z,
            y,
            members=max(1, self.n_models),
            seed=self.random_state,
            sample_weight=w,
            hidden_layer_sizes=self.hidden,
            alpha=self.alpha,
            early_stopping=self.early_stopping,
            max_iter=self.max_iter,
        )
        self.coefs_, self.intercepts_ = net_weights(nets, self.classes_)
        self.n_iter_ = max(int(mlp.n_iter_) for mlp in nets)
        return self

    def _fit_novelty(self, z: np.ndarray, y: np.ndarray) -> _Novelty | None:
        """Templates and the radius of the novelty check, from standardised rows ``z``.

        Each class's rows are split as the blocked split does (its last quarter in file
        order against its first three quarters); the radius is the ``novelty`` quantile of
        the distances from those held-out rows to the nearest template of their own class,
        pooled over the classes: how far a class's own unseen frames stray. One radius for
        every class, because a per-class quantile of a small class's few held-out rows
        swings with the recording (0.16 to 1.85 across asl_jjocram's letters). Negatives
        (none rows) get no templates.
        """
        from wigwag.learn.splits import blocked_split

        gesture = np.array([label not in self.none_labels for label in y.tolist()], dtype=bool)
        index = np.searchsorted(self.classes_, y)
        has_templates = np.zeros(len(self.classes_), dtype=bool)
        templates, template_labels, held_out = [], [], []
        for k in range(len(self.classes_)):
            rows = np.flatnonzero(gesture & (index == k))
            if not len(rows):
                continue
            first, last = blocked_split(np.zeros(len(rows)))
            if len(first) and len(last):
                held_out.append((k, _nearest(z[rows[last]], _spread(z[rows[first]], _MAX_TEMPLATES))))
            templates.append(_spread(z[rows], _MAX_TEMPLATES))
            template_labels.append(np.full(len(templates[-1]), k))
            has_templates[k] = True
        if not templates or not held_out:
            return None
        pooled = float(np.quantile(np.concatenate([d for _, d in held_out]), _FLOOR_QUANTILE))
        radius = np.full(len(self.classes_), np.inf)
        for k, distances in held_out:
            radius[k] = max(float(np.quantile(distances, float(self.novelty or 1.0))), pooled)
        radius[~has_templates] = np.inf
        return _Novelty(np.vstack(templates), np.concatenate(template_labels), radius)

    def novel(self, features: np.ndarray, names: np.ndarray) -> np.ndarray:
        """(N,) True where a row named a class lies farther from that class's templates
        than its radius; all False without a novelty check."""
        novelty = self.novelty_
        out = np.zeros(len(names), dtype=bool)
        if novelty is None:
            return out
        z = (features - self.mean_) / self.scale_
        if len(names) == 1:  # the live path: one hand, no grouping
            k = int(np.searchsorted(self.classes_, names[0]))
            far: np.ndarray = novelty.nearest(z, k) > novelty.radius[k]
            return far
        index = np.searchsorted(self.classes_, names)
        for k in np.unique(index).tolist():
            if not np.isfinite(novelty.radius[k]):
                continue
            rows = index == k
            out[rows] = novelty.nearest(z[rows], k) > novelty.radius[k]
        return out

    # -- prediction -------------------------------------------------------------------------

    def _proba_from_features(self, x: np.ndarray) -> np.ndarray:
        if self.recognizer == "knn":
            z = (x - self.mean_) / self.scale_
            proba = np.zeros((len(z), len(self.classes_)))
            proba[np.arange(len(z)), self.template_labels_[_closest_template(z, self.templates_)]] = 1.0
            return proba
        # All ensemble members at once: weights stacked (members, in, out), one matmul a
        # layer, the standardisation folded into the first layer.
        weights, biases = self._stacked()
        h = x  # (n, in) @ (members, in, out) broadcasts to (members, n, out)
        for w, b in zip(weights[:-1], biases[:-1], strict=True):
            h = np.maximum(h @ w + b, 0.0)
        out = h @ weights[-1] + biases[-1]  # (members, n, outputs)
        if out.shape[2] == 1:  # scikit-learn's binary MLP has one logistic output
            p = (1.0 / (1.0 + np.exp(-out[..., 0]))).mean(axis=0)
            return np.stack([1.0 - p, p], axis=1)
        out = np.exp(out - out.max(axis=2, keepdims=True))
        result: np.ndarray = (out / out.sum(axis=2, keepdims=True)).sum(axis=0) / len(out)
        return result

    def _stacked(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        if self._stack is None:
            layers = range(len(self.coefs_[0]))
            weights = [np.stack([member[i] for member in self.coefs_]) for i in layers]
            biases = [np.stack([member[i] for member in self.intercepts_])[:, None, :] for i in layers]
            # ((x - mean) / scale) @ W + b  ==  x @ (W / scale) + (b - (mean / scale) @ W)
            biases[0] = biases[0] - ((self.mean_ / self.scale_) @ weights[0])[:, None, :]
            weights[0] = weights[0] / self.scale_[:, None]
            self._stack = (weights, biases)
        stack: tuple[list[np.ndarray], list[np.ndarray]] = self._stack
        return stack

    def proba_from_features(self, features: np.ndarray) -> np.ndarray:
        """Class probabilities for rows of :meth:`transform` output; rows with NaN are all zero.

        For callers that already hold the features (the live hand stage computes the
        ``shape`` set once for the model and the finger code).
        """
        ok = np.isfinite(features).all(axis=1)
        if ok.all():
            return self._proba_from_features(features)
        proba = np.zeros((len(features), len(self.classes_)))
        if ok.any():
            proba[ok] = self._proba_from_features(features[ok])
        return proba

    def predict_proba(self, points: np.ndarray, handedness: Sequence[str | None] | None = None) -> np.ndarray:
        """Class probabilities (N, len(classes_)); rows with missing landmarks are all zero."""
        return self.proba_from_features(self.transform(points, handedness))

    def decision(
        self, points: np.ndarray, handedness: Sequence[str | None] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Names (``nothing`` for unknown or unsure poses) and the top probability."""
        features = self.transform(points, handedness)
        return self.decision_from_proba(self.proba_from_features(features), features)

    def decision_from_proba(
        self, proba: np.ndarray, features: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Names and top probabilities from class probabilities, with the open-set rule.

        With ``features`` (the rows the probabilities came from) and a novelty check, a
        row far from every template of its top class is ``nothing`` as well.
        """
        novel = None if features is None or self.novelty_ is None else partial(self._novel_rows, features)
        return open_set_decision(
            proba, self.classes_, threshold=self.threshold, none_labels=self.none_labels, novel=novel
        )

    def _novel_rows(self, features: np.ndarray, rows: np.ndarray, names: np.ndarray) -> np.ndarray:
        """:meth:`novel` for the rows of ``features`` that the mask ``rows`` keeps."""
        return self.novel(features if rows.all() else features[rows], names)

    # -- persistence ------------------------------------------------------------------------

    def save(self, path: str | Path, **extra: Any) -> Path:
        """Write the model to one ``.npz`` (arrays + JSON metadata; no pickle)."""
        meta, arrays = self.to_parts()
        return write_model_file(path, meta | extra, arrays)

    def to_parts(self) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
        """The metadata and arrays :meth:`save` writes (for a model file that holds this
        one inside it); :meth:`from_parts` reads them back."""
        meta = {"format": self.FORMAT, "options": self._options(), "classes": self.classes_.tolist()}
        arrays: dict[str, np.ndarray] = {"mean": self.mean_, "scale": self.scale_}
        if self.recognizer == "knn":
            arrays |= {"templates": self.templates_, "template_labels": self.template_labels_}
        else:
            for m, (coefs, intercepts) in enumerate(zip(self.coefs_, self.intercepts_, strict=True)):
                arrays |= {f"coef_{m}_{i}": c for i, c in enumerate(coefs)}
                arrays |= {f"intercept_{m}_{i}": b for i, b in enumerate(intercepts)}
        if self.novelty_ is not None:
            arrays |= {
                "novelty_templates": self.novelty_.templates,
                "novelty_labels": self.novelty_.labels,
                # inf (a class without held-out rows: never novel) is stored as -1
                "novelty_radius": np.where(np.isfinite(self.novelty_.radius), self.novelty_.radius, -1.0),
            }
        return meta, arrays

    @classmethod
    def load(cls: type[_Model], path: str | Path) -> _Model:
        """Read a model written by :meth:`save`; never unpickles anything.

        Every array is checked against the metadata (see :mod:`wigwag.modelfile`): a file
        that loads can predict. Anything else is a ConfigError naming the file.
        """
        meta, arrays = open_model_file(path, format=cls.FORMAT, what=cls.WHAT)
        model = cls.from_parts(meta, arrays)
        arrays.finish()
        return model

    @classmethod
    def from_parts(cls: type[_Model], meta: dict[str, Any], arrays: ModelArrays) -> _Model:
        """The model from :meth:`to_parts`' metadata and arrays, every array checked as
        :meth:`load` checks it; the caller calls ``arrays.finish()``."""
        if meta.get("format") != cls.FORMAT:
            raise arrays.error(f"not a wigwag {cls.WHAT} (format {meta.get('format')!r})")
        options = meta.get("options")
        if not isinstance(options, dict):
            raise arrays.error(f"no options in the {cls.WHAT}'s metadata")
        try:
            model = cls(**options)
            model.validate()
            classes = require_names(meta.get("classes"), "classes", min_count=2, unique=True)
        except (TypeError, ConfigError) as err:
            raise arrays.error(f"bad metadata in the {cls.WHAT}: {err}") from err
        model.meta_ = meta
        model.classes_ = np.array(classes, dtype=object)
        width = model.transform(np.zeros((0, cls.JOINTS, 2))).shape[-1]
        model.mean_ = arrays.floats("mean", (width,))
        model.scale_ = arrays.floats("scale", (width,), positive=True)
        model.n_features_in_ = width
        if model.recognizer == "knn":
            model.templates_ = arrays.floats("templates", (None, width))
            if not len(model.templates_):
                raise arrays.error("a nearest-neighbour model without templates")
            model.template_labels_ = arrays.ints(
                "template_labels", (len(model.templates_),), low=0, high=len(classes) - 1
            )
        else:
            # scikit-learn's binary MLP has a single logistic output.
            outputs = 1 if len(classes) == 2 else len(classes)
            model.coefs_, model.intercepts_ = arrays.mlp(
                inputs=width, hidden=model.hidden, outputs=outputs, members=max(1, model.n_models)
            )
        model.novelty_ = None
        if model.novelty is not None:
            templates = arrays.floats("novelty_templates", (None, width))
            labels = arrays.ints("novelty_labels", (len(templates),), low=0, high=len(classes) - 1)
            radius = arrays.floats("novelty_radius", (len(classes),))
            model.novelty_ = _Novelty(templates, labels, np.where(radius < 0, np.inf, radius))
        return model


#: No class's novelty radius is under this quantile of every class's held-out distances
#: pooled: a small class's own quantile comes from a few rows of one stretch of recording.
_FLOOR_QUANTILE = 0.95
#: Templates kept per class for the novelty check, spread over its rows: a bound on the
#: per-hand cost of the nearest-template distance.
_MAX_TEMPLATES = 300


@dataclass(frozen=True)
class _Novelty:
    templates: np.ndarray  # (T, F) standardised feature rows
    labels: np.ndarray  # (T,) class index
    radius: np.ndarray  # (classes,) inf: never novel
    # Per class: its templates transposed and their squared norms (the live path checks one
    # hand at a time, so nothing is recomputed per call).
    by_class: list[tuple[np.ndarray, np.ndarray]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        parts = []
        for k in range(len(self.radius)):
            mine = self.templates[self.labels == k]
            parts.append((np.ascontiguousarray(mine.T), (mine**2).sum(axis=1)))
        object.__setattr__(self, "by_class", parts)

    def nearest(self, z: np.ndarray, k: int) -> np.ndarray:
        """Distance from each row of ``z`` to the nearest template of class ``k``."""
        transposed, norms = self.by_class[k]
        if not len(norms):
            return np.full(len(z), np.inf)
        # |z - t|^2 = |z|^2 + (|t|^2 - 2 z.t): the minimum over t needs only the bracket.
        closest = (norms - 2.0 * (z @ transposed)).min(axis=1)
        result: np.ndarray = np.sqrt(np.maximum(np.einsum("ij,ij->i", z, z) + closest, 0.0))
        return result


def _spread(rows: np.ndarray, at_most: int) -> np.ndarray:
    """At most ``at_most`` of ``rows``, evenly spread over their order."""
    if len(rows) <= at_most:
        return rows
    picked: np.ndarray = rows[np.linspace(0, len(rows) - 1, at_most).round().astype(int)]
    return picked


def _closest_template(z: np.ndarray, templates: np.ndarray) -> np.ndarray:
    """(len(z),) index of each row's nearest template by squared distance, a block of rows at
    a time: all rows at once held a (rows, templates, features) array, 7.9 GB and 20 s for
    openpose_hand27's blocked split, where blocks of _KNN_BLOCK values take 2 s with the
    same sums."""
    rows = max(1, _KNN_BLOCK // max(1, templates.size))
    closest = np.empty(len(z), dtype=np.intp)
    for start in range(0, len(z), rows):
        d = ((z[start : start + rows, None, :] - templates[None, :, :]) ** 2).sum(axis=2)
        closest[start : start + rows] = np.argmin(d, axis=1)
    return closest


def _nearest(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(len(a),) Euclidean distance from each row of ``a`` to its nearest row of ``b``."""
    squared = (a**2).sum(axis=1)[:, None] + (b**2).sum(axis=1)[None, :] - 2.0 * a @ b.T
    result: np.ndarray = np.sqrt(np.maximum(squared.min(axis=1), 0.0))
    return result


def _undersample(x: np.ndarray, y: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Every class trimmed, at random, to the size of the smallest."""
    names, counts = np.unique(y, return_counts=True)
    keep = np.concatenate(
        [rng.choice(np.flatnonzero(y == name), counts.min(), replace=False) for name in names]
    )
    keep.sort()
    return x[keep], y[keep]
