"""Training windows for the spotting detector: isolated gestures played back to back.

:class:`~wigwag.recognizers.spotting.detector.GestureSpotter`'s detector asks, every few
frames, whether the last ``window`` frames show a gesture or a still hand. A model trained on
whole, isolated gestures has never seen a window that holds the end of a gesture and the
start of a pause, so :func:`spotting_dataset` builds what it will meet: the training
gestures played back to back with pauses of a held hand (the gesture's last frame plus
sensor-like jitter), cut into windows labelled by the gesture they mostly hold, or
``static``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wigwag.learn.sequences import SequenceDataset

__all__ = ["pause_stream", "spotting_dataset", "spotting_windows", "still_jitter"]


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
