"""Training streams and scores for the frame spotter, from real recordings.

Real recordings have no still pauses: the hand wanders between gestures. The
:class:`~wigwag.recognizers.spotting.frames.FrameSpotter` learns from them directly, a label
per frame (:func:`spotter_training_streams`), and is scored on recordings held apart
(:func:`held_apart_recordings`) by the SFINGE3D or the SHREC 2022 rule (:func:`score_recordings`).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any

import numpy as np

from wigwag.errors import ConfigError
from wigwag.learn.sequences import LabelledRecording, SequenceDataset
from wigwag.recognizers.spotting.detector import MATCHING_RULES, Detection

__all__ = [
    "SCORING_RULES",
    "TRAINED_SPOTTER_OPTIONS",
    "held_apart_recordings",
    "score_recordings",
    "spotter_training_streams",
]

#: What ``wigwag train --recordings`` sets on top of the frame spotter's constructor
#: defaults (which model files written before these options existed load with):
#: ``confirm``, report a performance live the frame its run is long enough to keep
#: (``min_frames``), not when it ends; ``merge_gap`` and ``extend_end``, bridge a gesture
#: split by a short lapse and add back the tail the frame labels cut short. The last two
#: were chosen by leave-3-recordings-out cross-validation over Sequences_dev 1-18 (the
#: SHREC 2022 rule's detection minus false, all and dynamic gestures); never on 19-24.
TRAINED_SPOTTER_OPTIONS: dict[str, int] = {"confirm": 12, "merge_gap": 10, "extend_end": 8}

#: The rules :func:`score_recordings` knows, the dataset's own first.
SCORING_RULES = tuple(MATCHING_RULES)


def spotter_training_streams(
    dictionary: SequenceDataset | None, recordings: Sequence[LabelledRecording], *, none_label: str = "none"
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """A :class:`~wigwag.recognizers.spotting.frames.FrameSpotter`'s training data: the
    recordings with a label per frame (their gestures, ``none_label`` between them), and
    every isolated gesture of ``dictionary`` as a stream all of whose frames carry its name.

    The recordings teach what a hand does between gestures; the dictionary, many more
    performances of each gesture than the recordings hold."""
    streams = [r.frames for r in recordings]
    labels = [r.frame_labels(none_label) for r in recordings]
    if dictionary is not None:
        for sequence, name in zip(dictionary.sequences(), dictionary.labels, strict=True):
            streams.append(sequence)
            labels.append(np.full(len(sequence), str(name), dtype=object))
    return streams, labels


def held_apart_recordings(
    recordings: Sequence[LabelledRecording], split: str
) -> tuple[list[LabelledRecording], list[LabelledRecording]]:
    """Train and test recordings: ``blocked`` holds the last quarter apart (at least one),
    ``all`` trains on every recording and tests on none."""
    if split == "all":
        return list(recordings), []
    if split != "blocked":
        raise ConfigError(f"recordings split {split!r}: use blocked (the last quarter held apart) or all")
    if len(recordings) < 2:
        raise ConfigError("a blocked split of recordings needs at least two recordings")
    cut = len(recordings) - max(1, len(recordings) // 4)
    return list(recordings[:cut]), list(recordings[cut:])


def score_recordings(
    detections: Sequence[Sequence[Detection]],
    recordings: Sequence[LabelledRecording],
    *,
    only: Collection[str] | None = None,
    rule: str = "sfinge3d",
) -> dict[str, Any]:
    """Detection rate (true gestures found) and false detections per true gesture over many
    recordings, by ``rule``: ``sfinge3d`` (label right, start in [start - 20, end]; see
    :func:`~wigwag.recognizers.spotting.detector.match_detections`) or ``shrec2022`` (label
    right, covers half the gesture, at most twice its length; see
    :func:`~wigwag.recognizers.spotting.detector.match_detections_shrec2022`). ``only``
    keeps the detections and gestures of those names (say, the dynamic ones)."""
    if rule not in MATCHING_RULES:
        raise ConfigError(f"scoring rule {rule!r}: use one of {', '.join(MATCHING_RULES)}")
    match_detections = MATCHING_RULES[rule]
    found = total = wrong = 0
    for spotted, recording in zip(detections, recordings, strict=True):
        kept = [d for d in spotted if only is None or d.name in only]
        truth = [t for t in recording.truth if only is None or t[0] in only]
        match = match_detections(kept, truth)
        found, total, wrong = (
            found + match["correct"],
            total + len(truth),
            wrong + len(kept) - match["correct"],
        )
    return {
        "rule": rule,
        "gestures": total,
        "detected": found,
        "false_detections": wrong,
        "detection_rate": found / total if total else None,
        "false_per_gesture": wrong / total if total else None,
    }
