"""What happens around each frame of a stream: per-frame features for spotting gestures.

A frame-wise spotter (:class:`wigwag.recognizers.spotting.frames.FrameSpotter`) names every
frame of a continuous recording: one of the gestures, or ``none`` (the hand moving or
resting without meaning anything). One frame says little about a motion, so each frame's
features describe a window centred on it, ``half_width`` frames either side, sampled every
``step`` frames: where the hand goes relative to where it is now, how its shape changes,
how fast it moves. Frames before the first and after the last are the first and last
frame repeated, as if the hand had rested there.

Two kinds of stream are described:

- :func:`leap_context_features`: SFINGE3D / Leap Motion rows (T, 140), 20 joints x
  (x, y, z, qx, qy, qz, qw). The hand's shape is taken in the palm's own frame, so it does
  not change as the hand turns; the motion is the palm's path in the sensor's frame, since
  "swipe left" means left for the sensor, whichever way the palm faces.
- :func:`path_context_features`: a fingertip's path in the image (T, 2k) of x, y pairs,
  the live hand pipeline's view (as Kazuhito00's ``point_history.csv``).

Both are pure functions of the whole stream; the streaming spotter calls them on the
frames it holds and keeps the row of the frame whose window is complete.
"""

from __future__ import annotations

import numpy as np

__all__ = ["CONTEXT_FEATURES", "context_width", "leap_context_features", "path_context_features"]

_LEAP_JOINTS = 20
_LEAP_VALUES = 7  # x, y, z, qx, qy, qz, qw per joint
#: Leap joints that are fingertips: thumb end, then index, middle, ring and pinky ends.
_LEAP_TIPS = (3, 7, 11, 15, 19)


def _offsets(half_width: int, step: int) -> np.ndarray:
    if half_width < 1 or step < 1:
        raise ValueError(f"half_width and step must be at least 1, got {half_width} and {step}")
    return np.arange(-half_width, half_width + 1, step)


def _around(length: int, offsets: np.ndarray) -> np.ndarray:
    """(T, K) frame indices of each frame's window, clipped to the stream's ends."""
    return np.asarray(np.clip(np.arange(length)[:, None] + offsets[None, :], 0, max(length - 1, 0)))


def _rotate_into(quaternions: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``vectors`` (..., 3) expressed in the frames that unit ``quaternions`` (..., 4;
    x, y, z, w) rotate into: the inverse rotation, v + 2 (w (u x v) + u x (u x v)), u = -q_xyz."""
    u = -quaternions[..., :3]
    w = quaternions[..., 3:4]
    uv = np.cross(u, vectors)
    return np.asarray(vectors + 2.0 * (w * uv + np.cross(u, uv)))


def _speed_summary(positions: np.ndarray, half_width: int) -> np.ndarray:
    """Mean and highest frame-to-frame speed of ``positions`` (T, D) in each frame's window."""
    speeds = np.concatenate([[0.0], np.linalg.norm(np.diff(positions, axis=0), axis=1)])
    window = speeds[_around(len(positions), np.arange(-half_width, half_width + 1))]
    return np.stack([window.mean(axis=1), window.max(axis=1)], axis=1)


def leap_context_features(frames: np.ndarray, *, half_width: int = 15, step: int = 2) -> np.ndarray:
    """Per-frame context features of Leap rows (T, 140) → (T, F).

    Per frame: the hand's shape in the palm's frame (19 joints relative to the palm, 57);
    the palm's path around the frame relative to where it is (3 per sampled frame); the
    fingertips' distances to the palm and the thumb-index gap at each sampled frame (6
    each: opening, closing and pinching); the palm's turn from its orientation at the frame
    (1 each); the mean and highest palm speed in the window (2); the palm's orientation
    quaternion (4). A NaN value makes its frame's and its neighbours' rows NaN.
    """
    frames = np.asarray(frames, dtype=float)
    if frames.ndim != 2 or frames.shape[1] != _LEAP_JOINTS * _LEAP_VALUES:
        raise ValueError(f"Leap rows must be (T, {_LEAP_JOINTS * _LEAP_VALUES}), got {frames.shape}")
    offsets = _offsets(half_width, step)
    length = len(frames)
    joints = frames.reshape(length, _LEAP_JOINTS, _LEAP_VALUES)
    palm = joints[:, 0, :3]
    norm = np.linalg.norm(joints[:, 0, 3:], axis=1, keepdims=True)
    orientation = joints[:, 0, 3:] / np.where(norm > 1e-9, norm, 1.0)
    relative = joints[:, 1:, :3] - palm[:, None, :]
    shape = _rotate_into(orientation[:, None, :], relative).reshape(length, -1)
    tips = joints[:, _LEAP_TIPS, :3]
    opening = np.concatenate(
        [np.linalg.norm(tips - palm[:, None, :], axis=2), np.linalg.norm(tips[:, :1] - tips[:, 1:2], axis=2)],
        axis=1,
    )
    around = _around(length, offsets)
    path = (palm[around] - palm[:, None, :]).reshape(length, -1)
    # The angle between two orientations: 2 acos |<q1, q2>| (q and -q are one rotation).
    cosine = np.abs(np.einsum("tkc,tc->tk", orientation[around], orientation)).clip(0.0, 1.0)
    turn = 2.0 * np.arccos(cosine)
    return np.concatenate(
        [
            shape,
            path,
            opening[around].reshape(length, -1),
            turn,
            _speed_summary(palm, half_width),
            orientation,
        ],
        axis=1,
    )


def path_context_features(points: np.ndarray, *, half_width: int = 15, step: int = 2) -> np.ndarray:
    """Per-frame context features of fingertip paths (T, 2k: x, y per tip) → (T, F).

    Per frame: each tip's path around the frame relative to where it is (2 per tip and
    sampled frame), and the mean and highest speed of the first tip in the window (2).
    Units are the input's (image-normalised in the live pipeline), so a model learns how
    far a gesture travels, which tells a deliberate circle from a twitch.
    """
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] < 2 or points.shape[1] % 2:
        raise ValueError(f"fingertip paths must be (T, 2k) x, y pairs, got {points.shape}")
    offsets = _offsets(half_width, step)
    length = len(points)
    path = (points[_around(length, offsets)] - points[:, None, :]).reshape(length, -1)
    return np.concatenate([path, _speed_summary(points[:, :2], half_width)], axis=1)


#: Feature kind → function, by the name a model file records.
CONTEXT_FEATURES = {"leap": leap_context_features, "path": path_context_features}


def context_width(kind: str, values: int, *, half_width: int, step: int) -> int:
    """How many features ``kind`` makes from rows of ``values`` values (for checking files)."""
    sampled = len(_offsets(half_width, step))
    if kind == "leap":
        return 19 * 3 + sampled * (3 + 6 + 1) + 2 + 4
    if kind == "path":
        return sampled * values + 2
    raise ValueError(f"unknown context features {kind!r}; known: {', '.join(CONTEXT_FEATURES)}")
