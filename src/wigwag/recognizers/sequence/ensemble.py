"""Several sequence recognizers' probabilities averaged: models that err on different
sequences outvote each other's mistakes.

The default is the left-right HMM (centred frames, one tied covariance per class),
MiniRocket and the history MLP. On NATOPS (5-fold on TRAIN, fold seeds 0-4) the three alone
score 0.913, 0.873 and 0.881 on average, and their average 0.935. The HMM's probabilities
are nearly one-hot, so it decides unless the other two agree against it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from wigwag import progress
from wigwag.errors import ConfigError
from wigwag.modelfile import ModelArrays
from wigwag.recognizers.sequence.base import SequenceClassifier, stack_sequences

__all__ = ["DEFAULT_MEMBERS", "EnsembleClassifier"]

#: The default members, as registry names and options (chosen on NATOPS fold seeds 0 and 1
#: among the pairs and the triple of these three; seeds 2-4 were scored once, after).
DEFAULT_MEMBERS: tuple[dict[str, Any], ...] = (
    {"name": "hmm", "emission": "gaussian", "center": True, "covariance_type": "tied", "n_iter": 5},
    {"name": "minirocket"},
    {"name": "mlp"},
)
_MAX_MEMBERS = 16


class EnsembleClassifier(SequenceClassifier):
    """The mean of its members' class probabilities; ``members`` are registry names with
    their options (``{"name": "dtw", "window": 5}``), any recognizer but another ensemble."""

    name: ClassVar[str] = "ensemble"
    format: ClassVar[str] = "wigwag.sequence.ensemble/1"
    members_: list[SequenceClassifier]

    def __init__(
        self,
        *,
        members: Sequence[Mapping[str, Any]] = DEFAULT_MEMBERS,
        threshold: float = 0.0,
        none_labels: Sequence[str] = ("none", "static"),
    ) -> None:
        self.members = [dict(m) for m in members] if isinstance(members, list | tuple) else members
        self.threshold = threshold
        self.none_labels = tuple(none_labels)

    def _build(self, spec: Mapping[str, Any]) -> SequenceClassifier:
        from wigwag.recognizers.sequence import create_sequence_recognizer  # the registry imports this module

        options = {k: v for k, v in spec.items() if k != "name"}
        return create_sequence_recognizer(str(spec["name"]), **options)

    def validate(self) -> None:
        super().validate()
        members = self.members
        if not isinstance(members, list) or not 1 <= len(members) <= _MAX_MEMBERS:
            raise ConfigError(f"ensemble: members must be a list of 1 to {_MAX_MEMBERS} recognizers")
        for i, spec in enumerate(members):
            if not isinstance(spec, dict) or not isinstance(spec.get("name"), str):
                raise ConfigError(f"ensemble: member {i + 1} must be a mapping with a recognizer name")
            if spec["name"] == self.name:
                raise ConfigError(f"ensemble: member {i + 1} is an ensemble; list its members instead")
            try:
                self._build(spec)
            except ConfigError as err:
                raise ConfigError(f"ensemble: member {i + 1}: {err}") from err

    def _fit(self, sequences: list[np.ndarray], labels: np.ndarray) -> None:
        X, lengths = stack_sequences(sequences)
        self.members_ = [
            self._build(spec).fit(X, labels.tolist(), lengths)
            for spec in progress.track(self.members, "ensemble members")
        ]

    def _proba(self, sequences: list[np.ndarray]) -> np.ndarray:
        proba: np.ndarray = np.mean([member._proba(sequences) for member in self.members_], axis=0)
        return proba

    def _arrays(self) -> dict[str, np.ndarray]:
        return {f"m{i}.{k}": v for i, member in enumerate(self.members_) for k, v in member._arrays().items()}

    def _restore(self, arrays: ModelArrays) -> None:
        self.members_ = []
        for i, spec in enumerate(self.members):
            member = self._build(spec)
            member.classes_ = self.classes_
            member.n_features_in_ = self.n_features_in_
            member.source_ = self.source_
            member._restore(arrays.under(f"m{i}."))
            self.members_.append(member)
