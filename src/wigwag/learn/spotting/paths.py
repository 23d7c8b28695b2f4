"""Training data for spotting fingertip-path gestures live: real gestures between real
non-gesture motion.

A live hand does not rest between gestures: it drifts, reaches, scratches, turns back. A
spotter trained on gestures separated by a still fingertip fires on all of that. The
:class:`~wigwag.recognizers.spotting.frames.FrameSpotter` of the live pipeline (features
``path``) is therefore trained on streams in which point-history gestures (Kazuhito00's
``point_history.csv``: 16 frames of the index fingertip, image-normalised, relative to the
first point) alternate with stretches of a real hand's non-gesture motion.

The non-gesture motion comes from SFINGE3D's continuous recordings: the frames no
ground-truth gesture covers, where the hand moves between gestures. Their index fingertip
(Leap joint ``index_end``) is projected onto the image plane (Leap x → image x, Leap y →
image −y, since image y points down), resampled from the Leap's 20 fps to the live 30 fps,
and scaled to image units by matching the sizes of the gestures themselves (see
:func:`sfinge3d_tip_scale`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wigwag.learn.sequences import SFINGE3D_DYNAMIC, SFINGE3D_JOINTS, LabelledRecording, SequenceDataset

__all__ = [
    "LEAP_FPS",
    "LIVE_FPS",
    "chained_path",
    "non_gesture_motion",
    "path_extent",
    "path_spotter_recordings",
    "sfinge3d_fingertip",
    "sfinge3d_tip_scale",
]

#: SFINGE3D's frame rate (its README) and the live pipeline's (a webcam's).
LEAP_FPS = 20.0
LIVE_FPS = 30.0
_VALUES_PER_JOINT = 7  # x, y, z, qx, qy, qz, qw
_INDEX_TIP = SFINGE3D_JOINTS.index("index_end")


def sfinge3d_fingertip(frames: np.ndarray) -> np.ndarray:
    """SFINGE3D rows (T, 140) → the index fingertip projected onto the image plane (T, 2),
    in the Leap's units: (x, −y), since the Leap's y points up and an image's down."""
    column = _INDEX_TIP * _VALUES_PER_JOINT
    return np.asarray(frames[:, column : column + 2] * np.array([1.0, -1.0]))


def path_extent(path: np.ndarray) -> float:
    """How far a path (T, 2) spreads: the diagonal of its bounding box."""
    return float(np.linalg.norm(path.max(axis=0) - path.min(axis=0)))


def sfinge3d_tip_scale(
    recordings: Sequence[LabelledRecording], history: SequenceDataset, *, still_labels: Sequence[str] = ()
) -> float:
    """Image units per Leap unit: the median extent of ``history``'s moving gestures (every
    class but ``still_labels``) over that of the recordings' dynamic gestures' fingertip
    paths. Both are deliberate hand gestures, so a SFINGE3D hand's wandering, scaled so,
    has the size it would have in front of Kazuhito's camera."""
    sequences, names = history.sequences(), history.labels
    moving = [s for s, name in zip(sequences, names, strict=True) if name not in still_labels]
    leap = [
        path_extent(sfinge3d_fingertip(r.frames[first : last + 1]))
        for r in recordings
        for name, first, last in r.truth
        if name in SFINGE3D_DYNAMIC
    ]
    if not moving or not leap:
        raise ValueError("need moving point-history gestures and dynamic SFINGE3D gestures to match sizes")
    return float(np.median([path_extent(s) for s in moving]) / np.median(leap))


def _resampled(path: np.ndarray, ratio: float) -> np.ndarray:
    """``path`` (T, D) at ``ratio`` times its frame rate, linearly interpolated."""
    times = np.arange(0.0, len(path) - 1 + 1e-9, 1.0 / ratio)
    frames = np.arange(len(path))
    return np.column_stack([np.interp(times, frames, path[:, d]) for d in range(path.shape[1])])


def non_gesture_motion(
    recordings: Sequence[LabelledRecording],
    *,
    scale: float,
    margin: int = 10,
    min_frames: int = 20,
    fps: float = LIVE_FPS,
) -> list[np.ndarray]:
    """The recordings' stretches that no ground-truth gesture covers, as projected fingertip
    paths (T, 2) in image units at ``fps``, each starting at (0, 0).

    ``margin`` frames (at the Leap's rate) are cut next to each gesture: an annotated span
    need not hold the whole lead-in and follow-through, which are part of the gesture.
    Stretches shorter than ``min_frames`` (at ``fps``) are left out."""
    stretches = []
    for recording in recordings:
        covered = np.zeros(len(recording.frames), dtype=bool)
        for _, first, last in recording.truth:
            covered[max(first - margin, 0) : last + margin + 1] = True
        tip = sfinge3d_fingertip(recording.frames) * scale
        edges = np.flatnonzero(np.diff(np.concatenate([[1], covered.astype(int), [1]])))
        for start, end in zip(edges[::2], edges[1::2], strict=True):
            if end - start < 2:
                continue
            path = _resampled(tip[start:end], fps / LEAP_FPS)
            if len(path) >= min_frames and np.isfinite(path).all():
                stretches.append(path - path[0])
    return stretches


def chained_path(history: SequenceDataset, rows: Sequence[int], allowed: set[int]) -> np.ndarray:
    """The path of ``rows[0]`` continued by the rows after it while they are of its class,
    in ``allowed`` and slide on by one frame (point-history rows are 16-frame windows of
    one running history): each adds its last frame-to-frame step. A real, longer path."""
    sequences = history.sequences()
    first = rows[0]
    path = list(sequences[first])
    for row in rows[1:]:
        if row not in allowed or history.labels[row] != history.labels[first]:
            break
        previous, current = sequences[row - 1], sequences[row]
        if not np.allclose(previous[1:] - previous[1], current[:-1], atol=1e-3):
            break  # not the same running history: a new recording started here
        path.append(path[-1] + current[-1] - current[-2])
    return np.array(path)


def path_spotter_recordings(
    history: SequenceDataset,
    rows: Sequence[int] | np.ndarray,
    motion: Sequence[np.ndarray],
    *,
    rng: np.random.Generator,
    gestures_per_stream: int = 12,
    between: tuple[int, int] = (30, 90),
    chain: int = 8,
    name: str = "stream",
) -> list[LabelledRecording]:
    """Streams of ``history``'s ``rows`` (in random order, each chained with up to
    ``chain - 1`` following rows, see :func:`chained_path`) with a piece of real non-gesture
    ``motion`` of ``between`` (lowest, highest) frames before each and after the last.

    Every part continues from where the previous one ended; the truth names each row's
    frames by its class (still classes too: they are the learner's to name), all others
    are non-gesture frames."""
    if not len(rows) or not motion:
        raise ValueError("need point-history rows and non-gesture motion to build streams")
    allowed = {int(r) for r in rows}
    order = [int(r) for r in rng.permutation(np.asarray(rows))]

    def piece() -> np.ndarray:
        stretch = motion[int(rng.integers(len(motion)))]
        length = min(int(rng.integers(between[0], between[1] + 1)), len(stretch))
        first = int(rng.integers(len(stretch) - length + 1))
        part = stretch[first : first + length]
        return np.asarray(part - part[0])

    recordings = []
    for number, at in enumerate(range(0, len(order), gestures_per_stream)):
        parts = [piece()]
        truth: list[tuple[str, int, int]] = []
        frames = len(parts[0])
        for row in order[at : at + gestures_per_stream]:
            count = int(rng.integers(1, chain + 1))
            gesture = chained_path(history, list(range(row, row + count)), allowed)
            truth.append((str(history.labels[row]), frames, frames + len(gesture) - 1))
            for part in (gesture, piece()):
                parts.append(parts[-1][-1] + part - part[0])
                frames += len(part)
        stream = np.concatenate(parts)
        recordings.append(LabelledRecording(f"{name} {number}", stream, truth))
    return recordings
