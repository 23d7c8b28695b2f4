"""Training data and scores for spotting gestures in streams.

Two kinds of spotter learn here. :class:`~wigwag.recognizers.spotting.detector.GestureSpotter`'s
detector asks, every few frames, whether the last ``window`` frames show a gesture or a
still hand; a model trained on whole, isolated gestures has never seen a window that holds
the end of a gesture and the start of a pause, so :func:`spotting_dataset` builds what it
will meet: the training gestures played back to back with pauses of a held hand (the
gesture's last frame plus sensor-like jitter), cut into windows labelled by the gesture
they mostly hold, or ``static``.

Real recordings have no still pauses: the hand wanders between gestures. The
:class:`~wigwag.recognizers.spotting.frames.FrameSpotter` learns from them directly,
a label per frame (:func:`spotter_training_streams`), and is scored on recordings held
apart by the SFINGE3D rule (:func:`score_recordings`).
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import Any

import numpy as np

from wigwag.errors import ConfigError
from wigwag.learn.sequences import LabelledRecording, SequenceDataset
from wigwag.recognizers.spotting.detector import Detection, match_detections

__all__ = [
    "held_apart_recordings",
    "pause_stream",
    "score_recordings",
    "spotter_training_streams",
    "spotting_dataset",
    "spotting_windows",
    "still_jitter",
]


def still_jitter(sequences: Sequence[np.ndarray], fraction: float = 0.05) -> float:
    """A still hand's per-feature jitter: ``fraction`` of the gestures' frame-to-frame spread."""
    return float(np.std(np.concatenate([np.diff(s, axis=0) for s in sequences]))) * fraction


def pause_stream(
    sequences: Sequence[np.ndarray],
    labels: Sequence[str],
    *,
    pause: tuple[int, int] = (30, 30),
    jitter: float,
    rng: np.random.Generator,
) -> tuple[np.ndarray, list[tuple[str, int, int]]]:
    """The sequences in the given order, each preceded and the last followed by a pause of
    ``pause`` (lowest, highest) frames holding the neighbouring frame still with Gaussian
    ``jitter``. Returns the (T, D) stream and (label, first frame, last frame) per gesture."""
    if not sequences:
        raise ValueError("a stream needs at least one sequence")

    def held(frame: np.ndarray) -> np.ndarray:
        length = int(rng.integers(pause[0], pause[1] + 1))
        return np.asarray(frame + rng.normal(0.0, jitter, (length, frame.size)))

    parts = [held(sequences[0][0])]
    truth: list[tuple[str, int, int]] = []
    at = len(parts[0])
    for sequence, label in zip(sequences, labels, strict=True):
        truth.append((str(label), at, at + len(sequence) - 1))
        parts += [sequence, held(sequence[-1])]
        at += len(sequence) + len(parts[-1])
    return np.concatenate(parts), truth


def spotting_windows(
    stream: np.ndarray,
    truth: Sequence[tuple[str, int, int]],
    *,
    window: int,
    step: int = 2,
    static_label: str = "static",
) -> SequenceDataset:
    """Every ``window``-frame window of ``stream`` ending on a multiple of ``step``, labelled
    by the gesture covering at least half of it, or ``static`` when it holds no gesture
    frame. Windows holding a little of a gesture are left out: neither answer is right."""
    frame_labels = np.full(len(stream), "", dtype=object)
    for label, first, last in truth:
        frame_labels[first : last + 1] = label
    windows: list[np.ndarray] = []
    labels: list[str] = []
    for end in range(window - 1, len(stream), step):
        held = frame_labels[end - window + 1 : end + 1]
        names, counts = np.unique(held[held != ""], return_counts=True)
        if not len(names):
            labels.append(static_label)
        elif counts.max() * 2 >= window:
            labels.append(str(names[int(np.argmax(counts))]))
        else:
            continue
        windows.append(stream[end - window + 1 : end + 1])
    return SequenceDataset.from_sequences(windows, labels)


def spotting_dataset(
    dataset: SequenceDataset,
    *,
    window: int = 16,
    shuffles: int = 2,
    pause: tuple[int, int] = (15, 60),
    seed: int = 0,
) -> SequenceDataset:
    """A spotting detector's training windows from isolated gestures: the dataset's
    sequences played ``shuffles`` times in random orders with pauses, cut into windows."""
    rng = np.random.default_rng(seed)
    sequences = dataset.sequences()
    jitter = still_jitter(sequences)
    parts = []
    for _ in range(shuffles):
        order = rng.permutation(len(sequences))
        stream, truth = pause_stream(
            [sequences[i] for i in order], [str(dataset.labels[i]) for i in order],
            pause=pause, jitter=jitter, rng=rng,
        )  # fmt: skip
        parts.append(spotting_windows(stream, truth, window=window))
    return SequenceDataset.from_sequences(
        [w for part in parts for w in part.sequences()], [str(v) for part in parts for v in part.labels]
    )


# -- frame-wise spotting in real recordings ------------------------------------------------------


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
) -> dict[str, Any]:
    """The SFINGE3D rule over many recordings (see :func:`match_detections`): detection
    rate (true gestures found) and false detections per true gesture. ``only`` keeps the
    detections and gestures of those names (say, the dynamic ones)."""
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
        "gestures": total,
        "detected": found,
        "false_detections": wrong,
        "detection_rate": found / total if total else None,
        "false_per_gesture": wrong / total if total else None,
    }
