"""What every sequence classifier shares: the scikit-learn contract, the open-set rule and
the ``.npz`` persistence.

Sequences come as hmmlearn takes them: ``X`` (sum(lengths), D) stacks the frames of every
sequence and ``lengths`` (N,) says how many frames each has; a 1-D ``X`` is one channel.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from wigwag import modelfile
from wigwag.errors import ConfigError
from wigwag.modelfile import ModelArrays, require_int, require_names, require_number
from wigwag.recognizers.base import ConstructorOptions, open_set_decision, open_set_truth

if TYPE_CHECKING:
    from typing import Self

__all__ = [
    "MAX_FEATURES",
    "MAX_FRAMES",
    "SequenceClassifier",
    "read_model_file",
    "softmax",
    "split_sequences",
    "stack_sequences",
]

#: Bounds on sizes read from a model file: far above any trained model, low enough that a
#: damaged value cannot make one prediction take minutes or gigabytes.
MAX_FEATURES = 100_000
MAX_FRAMES = 10_000


def split_sequences(X: np.ndarray, lengths: Sequence[int]) -> list[np.ndarray]:
    """The sequences of stacked ``X`` as float64 (length, D) arrays; raises ValueError on bad input."""
    x = np.asarray(X, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2:
        raise ValueError(f"X must be (frames, features), got shape {x.shape}")
    counts = np.asarray(lengths, dtype=np.int64).ravel()
    if counts.size == 0 or (counts < 1).any():
        raise ValueError("lengths must hold at least one sequence, each of at least one frame")
    if counts.sum() != len(x):
        raise ValueError(f"lengths sum to {counts.sum()} but X has {len(x)} frames")
    if not np.isfinite(x).all():
        raise ValueError("X holds NaN or infinite values; fill or drop missing frames first")
    return np.split(x, np.cumsum(counts)[:-1])


def stack_sequences(sequences: list[np.ndarray]) -> tuple[np.ndarray, list[int]]:
    """Sequences back to stacked ``X`` and ``lengths`` (the inverse of :func:`split_sequences`)."""
    return np.vstack(sequences), [len(seq) for seq in sequences]


def softmax(scores: np.ndarray) -> np.ndarray:
    """Row-wise softmax of (N, C) scores (log-likelihoods or negative scaled distances).

    A row of -inf (a sequence impossible under every class) is uniform: no class is more
    likely than another.
    """
    top = scores.max(axis=1, keepdims=True)
    with np.errstate(invalid="ignore"):
        z = np.exp(scores - np.where(np.isneginf(top), 0.0, top))
    total = z.sum(axis=1, keepdims=True)
    result: np.ndarray = np.where(total > 0, z / np.where(total > 0, total, 1.0), 1.0 / scores.shape[1])
    return result


def read_model_file(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The JSON metadata and the arrays of a saved sequence model; never unpickles anything."""
    return modelfile.read_model_file(path, what="sequence model")


class SequenceClassifier(ConstructorOptions, ABC):
    """A whole sequence → gesture name, with a probability and the answer ``nothing``.

    ``__init__`` only stores options; :meth:`validate` checks them (raising ConfigError) and
    runs at the start of ``fit``. ``predict`` answers ``nothing`` when the top probability is
    under ``threshold`` (0.0 keeps the set closed) or when the top class is one of
    ``none_labels`` (an explicit "no gesture" class in the data).
    """

    #: Registry name and the format tag written into saved files.
    name: ClassVar[str]
    format: ClassVar[str]

    threshold: float
    none_labels: tuple[str, ...]
    # Learned by fit (or read by load).
    classes_: np.ndarray
    n_features_in_: int
    #: The file a loaded model came from ("" for one fitted here), for error messages.
    source_: str = ""

    # -- subclass hooks -----------------------------------------------------------------------

    @abstractmethod
    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        """Learn from validated sequences; ``classes_`` and ``n_features_in_`` are already set."""

    @abstractmethod
    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        """Class probabilities (N, len(classes_)) for validated sequences."""

    @abstractmethod
    def _arrays(self) -> dict[str, np.ndarray]:
        """The learned state as named arrays (names must not be ``meta``)."""

    @abstractmethod
    def _restore(self, arrays: ModelArrays) -> None:
        """Set the learned state from :meth:`_arrays` output, checking every array's shape
        and values against the options; ``classes_`` and ``n_features_in_`` are already set.
        Raise ``arrays.error(...)`` for anything a prediction could trip on."""

    def validate(self) -> None:
        """Raise ConfigError when an option is out of range; subclasses extend this.

        Runs at the start of ``fit`` and on every load, where the options come from a file,
        so it also checks types and bounds values a damaged file could make absurd.
        """
        require_number(self.threshold, f"{self.name}: threshold", low=0.0, high=1.0)
        require_names(list(self.none_labels), f"{self.name}: none_labels")

    # -- the scikit-learn contract --------------------------------------------------------------

    def fit(self, X: np.ndarray, y: Sequence[str], lengths: Sequence[int]) -> Self:
        """Learn from stacked sequences and one label name per sequence."""
        self.validate()
        sequences = split_sequences(X, lengths)
        labels = np.asarray(y, dtype=object)
        if len(labels) != len(sequences):
            raise ValueError(f"{len(sequences)} sequences but {len(labels)} labels")
        self.classes_ = np.array(sorted(set(labels.tolist())), dtype=object)
        if len(self.classes_) < 2:
            raise ValueError(f"need at least two classes to train, got {self.classes_.tolist()}")
        self.n_features_in_ = sequences[0].shape[1]
        self._fit(sequences, labels)
        return self

    def predict_proba(self, X: np.ndarray, lengths: Sequence[int]) -> np.ndarray:
        """Class probabilities (N, len(classes_)); every row sums to 1."""
        sequences = split_sequences(X, lengths)
        if sequences[0].shape[1] != self.n_features_in_:
            raise ValueError(
                f"{self.name}: trained on {self.n_features_in_} features, got {sequences[0].shape[1]}"
            )
        return self._proba(sequences)

    def decision_from_proba(self, proba: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Names and top probabilities from class probabilities, with the open-set rule."""
        return open_set_decision(proba, self.classes_, threshold=self.threshold, none_labels=self.none_labels)

    def decision(self, X: np.ndarray, lengths: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Names (``nothing`` for unsure or none-labelled sequences) and the top probability."""
        return self.decision_from_proba(self.predict_proba(X, lengths))

    def predict(self, X: np.ndarray, lengths: Sequence[int]) -> np.ndarray:
        return self.decision(X, lengths)[0]

    def score(self, X: np.ndarray, y: Sequence[str], lengths: Sequence[int]) -> float:
        """Mean accuracy; a none label counts as correct when the answer is ``nothing``."""
        return float(np.mean(self.predict(X, lengths) == open_set_truth(y, self.none_labels)))

    # -- persistence --------------------------------------------------------------------------

    def save(self, path: str | Path, **extra: Any) -> Path:
        """Write the model to one ``.npz`` (arrays + JSON metadata with a format tag; no pickle)."""
        meta = {
            "format": self.format,
            "options": self._options(),
            "classes": self.classes_.tolist(),
            "n_features_in": self.n_features_in_,
            **extra,
        }
        return modelfile.write_model_file(path, meta, self._arrays())

    @classmethod
    def load(cls, path: str | Path) -> Self:
        """Read a model this class saved; ConfigError for another format or a broken file."""
        meta, arrays = read_model_file(path)
        if meta["format"] != cls.format:
            raise ConfigError(f"{path}: not a {cls.__name__} model (format {meta['format']!r})")
        return cls.from_saved(meta, arrays, source=str(path))

    @classmethod
    def from_saved(
        cls, meta: dict[str, Any], arrays: dict[str, np.ndarray] | ModelArrays, *, source: str = ""
    ) -> Self:
        """Rebuild a model from :func:`read_model_file` output, checking the options and every
        array against each other; ConfigError naming ``source`` for anything wrong."""
        store = arrays if isinstance(arrays, ModelArrays) else ModelArrays(source, arrays)
        options = meta.get("options")
        if not isinstance(options, dict):
            raise store.error(f"no options in the {cls.__name__} model's metadata")
        try:
            model = cls(**options)
            model.validate()
            classes = require_names(meta.get("classes"), "classes", min_count=2, unique=True)
            model.n_features_in_ = require_int(
                meta.get("n_features_in"), "n_features_in", low=1, high=MAX_FEATURES
            )
        except (TypeError, ValueError, ConfigError) as err:
            raise store.error(f"cannot rebuild the {cls.__name__} model from its metadata: {err}") from err
        model.classes_ = np.array(classes, dtype=object)
        model.source_ = store.source
        model._restore(store)
        store.finish()
        return model
