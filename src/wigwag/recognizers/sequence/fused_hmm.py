"""The HMM paper's third experiment (seed 004, docs/seeds.md): one HMM set per feature set,
fused by the most confident."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from wigwag.errors import ConfigError
from wigwag.modelfile import ModelArrays, require_int
from wigwag.recognizers.sequence.base import MAX_FEATURES, SequenceClassifier, softmax, stack_sequences
from wigwag.recognizers.sequence.hmm import HMMSequenceClassifier

__all__ = ["FusedHMMClassifier"]


class FusedHMMClassifier(SequenceClassifier):
    """The HMM paper's third experiment: one HMM set per feature set, the more confident one
    decides.

    ``feature_sets`` lists column groups of X (lists of column indices; slices are turned
    into lists at construction). Each group trains its own :class:`HMMSequenceClassifier`
    (every other keyword goes to each). For a sequence, each class's score is the maximum
    of its log-likelihoods over the groups, and the class with the highest score wins: the
    answer of whichever (group, class) HMM explains the sequence best. Log-likelihoods are
    only comparable across groups when the emission models are alike — discrete emissions
    with the same ``n_symbols`` and ``resample_to``, as in the paper — so that is what this
    is for. ``predict_proba`` is the softmax of the fused scores.
    """

    name: ClassVar[str] = "fused_hmm"
    format: ClassVar[str] = "wigwag.sequence.fused_hmm/1"

    members_: list[HMMSequenceClassifier]

    def __init__(
        self,
        *,
        feature_sets: Sequence[Sequence[int] | slice],
        threshold: float = 0.0,
        none_labels: Sequence[str] = ("none", "static"),
        **hmm_options: Any,
    ) -> None:
        self.feature_sets = [list(s) if not isinstance(s, slice) else _slice_columns(s) for s in feature_sets]
        self.threshold = threshold
        self.none_labels = tuple(none_labels)
        self.hmm_options = hmm_options

    def _member(self) -> HMMSequenceClassifier:
        return HMMSequenceClassifier(threshold=0.0, none_labels=self.none_labels, **self.hmm_options)

    def validate(self) -> None:
        super().validate()
        if len(self.feature_sets) < 1 or any(len(cols) < 1 for cols in self.feature_sets):
            raise ConfigError("fused_hmm: feature_sets must be one or more non-empty column lists")
        for cols in self.feature_sets:
            for col in cols:
                require_int(col, "fused_hmm: a feature-set column", low=0, high=MAX_FEATURES - 1)
        try:
            self._member().validate()
        except TypeError as err:
            raise ConfigError(f"fused_hmm: bad HMM option: {err}") from err

    def _options(self) -> dict[str, Any]:
        # The member HMMs' keywords (**hmm_options) are saved beside the fused model's own.
        return {**super()._options(), **self.hmm_options}

    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        if max(max(cols) for cols in self.feature_sets) >= self.n_features_in_:
            raise ValueError(f"fused_hmm: a feature set names a column beyond {self.n_features_in_}")
        self.members_ = []
        for cols in self.feature_sets:
            X, lengths = stack_sequences([seq[:, cols] for seq in sequences])
            member = self._member()
            member.fit(X, labels.tolist(), lengths)
            self.members_.append(member)

    def _log_likelihood(self, sequences: list[np.ndarray]) -> np.ndarray:
        per_set = [
            member._log_likelihood([seq[:, cols] for seq in sequences])
            for member, cols in zip(self.members_, self.feature_sets, strict=True)
        ]
        result: np.ndarray = np.max(per_set, axis=0)
        return result

    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        return softmax(self._log_likelihood(sequences))

    def _arrays(self) -> dict[str, np.ndarray]:
        return {f"m{g}.{k}": v for g, member in enumerate(self.members_) for k, v in member._arrays().items()}

    def _restore(self, arrays: ModelArrays) -> None:
        beyond = [col for cols in self.feature_sets for col in cols if col >= self.n_features_in_]
        if beyond:
            raise arrays.error(f"feature set column {beyond[0]} is beyond the {self.n_features_in_} features")
        self.members_ = []
        for g, cols in enumerate(self.feature_sets):
            member = self._member()
            member.classes_, member.n_features_in_ = self.classes_, len(cols)
            member._restore(arrays.under(f"m{g}."))
            self.members_.append(member)


def _slice_columns(columns: slice) -> list[int]:
    if columns.stop is None or columns.stop < 0 or (columns.start or 0) < 0:
        raise ConfigError(f"fused_hmm: a feature-set slice needs explicit non-negative bounds, got {columns}")
    return list(range(columns.stop))[columns]
