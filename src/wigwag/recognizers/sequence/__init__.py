"""Whole-sequence (dynamic gesture) classifiers: HMMs, DTW nearest neighbours, history nets,
MiniRocket, and an ensemble of them.

All follow :class:`SequenceClassifier`: ``fit(X, y, lengths)`` on stacked frames, then
``predict_proba`` / ``predict`` / ``score``, ``save`` to one ``.npz`` and ``load``.
:func:`create_sequence_recognizer` builds one by registry name; :func:`load_sequence_model`
reads any saved one by its format tag.
"""

from __future__ import annotations

import difflib
import inspect
from pathlib import Path
from typing import Any

from wigwag.errors import ConfigError
from wigwag.recognizers.sequence.base import SequenceClassifier, read_model_file
from wigwag.recognizers.sequence.dtw import DTWNearestNeighbor, dtw_distance_matrix
from wigwag.recognizers.sequence.ensemble import EnsembleClassifier
from wigwag.recognizers.sequence.fused_hmm import FusedHMMClassifier
from wigwag.recognizers.sequence.history import HistoryLSTM, HistoryMLP
from wigwag.recognizers.sequence.hmm import HMMSequenceClassifier
from wigwag.recognizers.sequence.rocket import MiniRocketClassifier

__all__ = [
    "SEQUENCE_RECOGNIZERS",
    "DTWNearestNeighbor",
    "EnsembleClassifier",
    "FusedHMMClassifier",
    "HMMSequenceClassifier",
    "HistoryLSTM",
    "HistoryMLP",
    "MiniRocketClassifier",
    "SequenceClassifier",
    "create_sequence_recognizer",
    "dtw_distance_matrix",
    "load_sequence_model",
]

#: Registry name → class.
SEQUENCE_RECOGNIZERS: dict[str, type[SequenceClassifier]] = {
    cls.name: cls
    for cls in (
        HMMSequenceClassifier,
        FusedHMMClassifier,
        DTWNearestNeighbor,
        HistoryMLP,
        HistoryLSTM,
        MiniRocketClassifier,
        EnsembleClassifier,
    )
}


def create_sequence_recognizer(name: str, **options: Any) -> SequenceClassifier:
    """An unfitted recognizer; ConfigError for an unknown name, option or option value."""
    cls = SEQUENCE_RECOGNIZERS.get(name)
    if cls is None:
        close = difflib.get_close_matches(name, SEQUENCE_RECOGNIZERS, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(
            f"unknown sequence recognizer {name!r}{hint}; known: {', '.join(SEQUENCE_RECOGNIZERS)}"
        )
    known = [p for p in inspect.signature(cls.__init__).parameters if p != "self"]
    try:
        model = cls(**options)
    except TypeError as err:
        raise ConfigError(f"{name}: {err}; options are: {', '.join(known)}") from err
    model.validate()
    return model


def load_sequence_model(path: str | Path) -> SequenceClassifier:
    """Read any model :meth:`SequenceClassifier.save` wrote, choosing the class by its format tag."""
    meta, arrays = read_model_file(path)
    for cls in SEQUENCE_RECOGNIZERS.values():
        if cls.format == meta["format"]:
            return cls.from_saved(meta, arrays, source=str(path))
    raise ConfigError(f"{path}: not a wigwag sequence model (format {meta['format']!r})")
