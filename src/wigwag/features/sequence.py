"""Features of gesture sequences: arrays (T, ...) in, arrays out.

- :func:`history_features`: Kazuhito00's point-history vector (seed 001, docs/seeds.md), so
  a live window of fingertips matches the ``point_history.csv`` files models are trained on;
- :func:`arm_sequence_features` and :func:`natops_features`: the HMM paper's arm angles
  (seed 004, docs/seeds.md) and joint-orientation quaternions per frame, from 3D keypoints;
- :func:`drop_near_duplicates`, :func:`resample`, :func:`discretise`: the HMM paper's
  discretisation to a fixed number of frames;
- :class:`VectorQuantizer`: k-means symbols for discrete HMMs.

Quaternions are (w, x, y, z) (the seed's a + bi + cj + dk), unit, with w >= 0. Angles are in
degrees. NaN joints make the values that use them NaN, never an exception.
"""

from __future__ import annotations

import numpy as np

from wigwag.skeletons import joints
from wigwag.types import Layout

__all__ = [
    "ARM_SEQUENCE_FEATURE_NAMES",
    "NATOPS_CHANNELS",
    "NATOPS_FEATURE_NAMES",
    "NATOPS_POINTS",
    "VectorQuantizer",
    "arm_sequence_features",
    "discretise",
    "drop_near_duplicates",
    "history_features",
    "leap_hand_features",
    "natops_features",
    "resample",
    "rotation_between",
]

_SIDES = ("left", "right")
_Q = ("qw", "qx", "qy", "qz")

#: Columns of :func:`arm_sequence_features`: 11 per arm, left arm first.
ARM_SEQUENCE_FEATURE_NAMES: tuple[str, ...] = tuple(
    name
    for side in _SIDES
    for name in (
        f"{side}_elbow_angle",
        f"{side}_shoulder_angle",
        f"{side}_shoulder_hip_angle",
        *(f"{side}_shoulder_{q}" for q in _Q),
        *(f"{side}_elbow_{q}" for q in _Q),
    )
)

#: NATOPS' eight tracked points, in the order of its 24 channels (x, y, z each).
NATOPS_POINTS = (
    "left_hand_tip",
    "right_hand_tip",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_thumb",
    "right_thumb",
)
#: Names of NATOPS' 24 channels, e.g. ``"left_hand_tip_x"``.
NATOPS_CHANNELS: tuple[str, ...] = tuple(f"{point}_{axis}" for point in NATOPS_POINTS for axis in "xyz")

#: Columns of :func:`natops_features`: 9 per arm, left arm first.
NATOPS_FEATURE_NAMES: tuple[str, ...] = tuple(
    name
    for side in _SIDES
    for name in (
        f"{side}_wrist_angle",
        *(f"{side}_forearm_{q}" for q in _Q),
        *(f"{side}_hand_{q}" for q in _Q),
    )
)

_ARM_JOINTS = tuple(f"{side}_{joint}" for side in _SIDES for joint in ("shoulder", "elbow", "wrist", "hip"))

# Reference direction of the direction quaternions. Forward, because the one direction with
# no unique shortest rotation from it (straight backward) is one an arm does not reach,
# whereas "down" would make a raised arm, common in signals, the singular pose.
_TORSO_FORWARD = np.array([0.0, 0.0, 1.0])
# NATOPS has no torso; in its sensor frame the hands sit in front of the elbows at rest with
# smaller z, so -z is forward there.
_NATOPS_FORWARD = np.array([0.0, 0.0, -1.0])


def history_features(points: np.ndarray, *, image_size: tuple[int, int] | None = None) -> np.ndarray:
    """Point-history rows (T, 2K) from a window of fingertips (T, K, 2) (or (T, 2)).

    Frame 0 is the oldest. Every point is taken relative to frame 0's first point and, when
    ``image_size`` (width, height) is given, ``points`` are pixels and are divided by it;
    without it they must already be image-normalised (0..1, as MediaPipe gives them). Row t
    is frame t's points in order (x, y each), so ``result.ravel()`` is a ``point_history.csv``
    row (after its label) and ``result`` a sequence as
    :func:`wigwag.learn.sequences.read_point_history_csv` returns it.
    """
    window = np.asarray(points, dtype=float)
    window = window[:, None, :] if window.ndim == 2 else window
    relative: np.ndarray = window - window[0, 0]
    if image_size is not None:
        relative = relative / np.asarray(image_size, dtype=float)
    return relative.reshape(len(window), -1)


def _unit(vectors: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(vectors, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit: np.ndarray = np.where(norm > 0, vectors / norm, np.nan)
    return unit


def _angle(vertex: np.ndarray, first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Unsigned 3D angle at ``vertex`` between the rays to ``first`` and ``second``, in [0, 180]."""
    a, b = _unit(first - vertex), _unit(second - vertex)
    angle: np.ndarray = np.degrees(
        np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))
    )
    return angle


def rotation_between(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """The shortest rotation turning direction ``start`` into ``end`` (..., 3), as (..., 4) (w, x, y, z).

    Directions need not be unit. w >= 0 always (the rotation angle is at most 180°); for
    opposite directions, where every perpendicular axis is as short, the axis is the one
    perpendicular to ``start`` and to the coordinate axis least aligned with it. NaN where
    either direction is NaN or zero.
    """
    a, b = np.broadcast_arrays(_unit(np.asarray(start, dtype=float)), _unit(np.asarray(end, dtype=float)))
    q = np.concatenate([1.0 + np.sum(a * b, axis=-1, keepdims=True), np.cross(a, b)], axis=-1)
    least = np.eye(3)[np.argmin(np.abs(np.nan_to_num(a)), axis=-1)]
    half_turn = np.concatenate([np.zeros((*a.shape[:-1], 1)), _unit(np.cross(a, least))], axis=-1)
    opposite = q[..., :1] < 1e-9
    return np.where(opposite, half_turn, _unit(q))


def _in_frame(vectors: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """``vectors`` (..., 3) in the coordinates of ``frame`` (..., 3, 3), whose rows are its axes."""
    rotated: np.ndarray = np.einsum("...ij,...j->...i", frame, vectors)
    return rotated


def arm_sequence_features(world: np.ndarray, layout: Layout) -> np.ndarray:
    """The HMM paper's per-frame arm features (..., 22) from 3D keypoints (..., J, 3) of
    ``layout``.

    Any layout with both shoulders, elbows, wrists and hips works (MediaPipe's 33-point pose
    world landmarks, BODY_25 with depth, Kinect); coordinates must be right-handed and in one
    unit (MediaPipe world, OpenCV camera and Kinect frames are). Per arm, left first,
    columns as :data:`ARM_SEQUENCE_FEATURE_NAMES`:

    - ``elbow_angle``: wrist-elbow-shoulder (θ1; 180 straight, 90 a right angle);
    - ``shoulder_angle``: elbow-shoulder-other shoulder, the upper arm against the shoulder
      line (θ2; 90 for an arm hanging down, 180 held straight out sideways);
    - ``shoulder_hip_angle``: elbow-shoulder-same-side hip, the upper arm against the side
      of the torso (θ3; 0 hanging down, 90 held out, 180 straight up);
    - ``shoulder_q*``: the rotation from the torso's forward direction to the upper arm
      (shoulder → elbow), in torso coordinates; an arm hanging down is 90° about the
      torso's left axis;
    - ``elbow_q*``: the rotation from the upper arm's direction to the forearm's
      (elbow → wrist), in torso coordinates: identity for a straight arm, and its angle is
      180 − ``elbow_angle``.

    Torso coordinates, so that the features do not depend on where the person stands or
    faces: x = the person's left (right shoulder → left shoulder), y = up (hip midpoint →
    shoulder midpoint, made perpendicular to x), z = x × y = forward.
    """
    missing = [name for name in _ARM_JOINTS if name not in layout]
    if missing:
        raise KeyError(f"layout {layout.name} lacks {missing}, which arm features need")
    points = joints(layout, np.asarray(world, dtype=float), _ARM_JOINTS)
    named = dict(zip(_ARM_JOINTS, np.moveaxis(points, -2, 0), strict=True))
    left = _unit(named["left_shoulder"] - named["right_shoulder"])
    up_raw = (named["left_shoulder"] + named["right_shoulder"] - named["left_hip"] - named["right_hip"]) / 2.0
    up = _unit(up_raw - np.sum(up_raw * left, axis=-1, keepdims=True) * left)
    torso = np.stack([left, up, np.cross(left, up)], axis=-2)
    columns: list[np.ndarray] = []
    for side, other in (("left", "right"), ("right", "left")):
        shoulder, elbow, wrist = (named[f"{side}_{j}"] for j in ("shoulder", "elbow", "wrist"))
        upper_arm = _in_frame(elbow - shoulder, torso)
        forearm = _in_frame(wrist - elbow, torso)
        columns += [
            _angle(elbow, wrist, shoulder)[..., None],
            _angle(shoulder, elbow, named[f"{other}_shoulder"])[..., None],
            _angle(shoulder, elbow, named[f"{side}_hip"])[..., None],
            rotation_between(_TORSO_FORWARD, upper_arm),
            rotation_between(upper_arm, forearm),
        ]
    return np.concatenate(columns, axis=-1)


def natops_features(X: np.ndarray) -> np.ndarray:
    """The arm features NATOPS' eight points allow, (..., 18) from its channels (..., 24).

    NATOPS tracks hand tips, elbows, wrists and thumbs (:data:`NATOPS_CHANNELS`) but no
    shoulders or hips, so there is neither a true elbow angle nor a torso frame. Per arm,
    left first (:data:`NATOPS_FEATURE_NAMES`): ``wrist_angle``, elbow-wrist-hand tip (180
    for a hand in line with the forearm); ``forearm_q*``, the rotation from the sensor's
    forward (-z) to the forearm (elbow → wrist); ``hand_q*``, the same for the hand (wrist →
    hand tip). Directions are in the sensor's frame, so they change if the signaller turns.
    """
    points = np.asarray(X, dtype=float).reshape(*np.shape(X)[:-1], len(NATOPS_POINTS), 3)
    named = dict(zip(NATOPS_POINTS, np.moveaxis(points, -2, 0), strict=True))
    columns: list[np.ndarray] = []
    for side in _SIDES:
        tip, elbow, wrist = (named[f"{side}_{p}"] for p in ("hand_tip", "elbow", "wrist"))
        columns += [
            _angle(wrist, elbow, tip)[..., None],
            rotation_between(_NATOPS_FORWARD, wrist - elbow),
            rotation_between(_NATOPS_FORWARD, tip - wrist),
        ]
    return np.concatenate(columns, axis=-1)


def drop_near_duplicates(seq: np.ndarray, epsilon: float) -> np.ndarray:
    """Discretisation step 1: drop each frame within ``epsilon`` of the last kept one.

    Distance is Euclidean over all D features of (T, D) (or (T,)); the first frame is always
    kept, and a frame is dropped when its distance is <= ``epsilon``, as in the seed. Frames
    with a NaN are dropped first: a gap has no position to compare.
    """
    frames = np.asarray(seq, dtype=float)
    frames = frames[:, None] if frames.ndim == 1 else frames
    frames = frames[~np.isnan(frames).any(axis=1)]
    kept: list[int] = []
    for t in range(len(frames)):
        if not kept or np.linalg.norm(frames[t] - frames[kept[-1]]) > epsilon:
            kept.append(t)
    dropped: np.ndarray = frames[kept]
    return dropped


def resample(seq: np.ndarray, T: int) -> np.ndarray:
    """``seq`` (N, D) (or (N,)) linearly interpolated to exactly ``T`` frames, endpoints kept.

    The HMM paper's steps 2-4 step through the points by d' = N'/T points, i.e. over the
    frame index, not over distance travelled; so does this, at T evenly spaced positions
    from the first frame to the last. After :func:`drop_near_duplicates` the index is close
    to arc length anyway, since frames that did not move are gone.
    """
    frames = np.asarray(seq, dtype=float)
    frames = frames[:, None] if frames.ndim == 1 else frames
    if len(frames) == 0 or T < 1:
        raise ValueError(f"cannot resample {len(frames)} frames to {T}")
    positions = np.linspace(0.0, len(frames) - 1.0, T)
    below = np.floor(positions).astype(int)
    above = np.minimum(below + 1, len(frames) - 1)
    weight = (positions - below)[:, None]
    resampled: np.ndarray = (1.0 - weight) * frames[below] + weight * frames[above]
    return resampled


def discretise(seq: np.ndarray, *, epsilon: float, T: int) -> np.ndarray:
    """The whole discretisation: :func:`drop_near_duplicates`, then :func:`resample` to
    T."""
    return resample(drop_near_duplicates(seq, epsilon), T)


class VectorQuantizer:
    """Vector quantisation for discrete HMMs: a k-means codebook mapping feature frames to
    symbols.

    ``fit(X)`` learns ``codebook_`` (n_symbols, D) from frames (N, D) with scikit-learn's
    KMeans (fixed ``random_state``, so the same data gives the same codebook);
    ``transform(X)`` gives each frame the index of its nearest code vector, (N,) int, the
    observations of a categorical HMM. :meth:`to_arrays` / :meth:`from_arrays` save and
    restore it as plain arrays (e.g. in an ``.npz``), without pickle.
    """

    def __init__(self, n_symbols: int = 12, random_state: int | None = 0) -> None:
        self.n_symbols = n_symbols
        self.random_state = random_state

    def fit(self, X: np.ndarray) -> VectorQuantizer:
        # Imported here: scikit-learn takes a second to import and live use needs only transform.
        from sklearn.cluster import KMeans

        frames = self._frames(X)
        if len(frames) < self.n_symbols:
            raise ValueError(f"{len(frames)} frames cannot make {self.n_symbols} symbols")
        kmeans = KMeans(n_clusters=self.n_symbols, n_init=10, random_state=self.random_state).fit(frames)
        self.codebook_: np.ndarray = np.asarray(kmeans.cluster_centers_, dtype=float)
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        frames = self._frames(X)
        if frames.shape[1] != self.codebook_.shape[1]:
            raise ValueError(
                f"frames have {frames.shape[1]} features, the codebook {self.codebook_.shape[1]}"
            )
        distances = np.linalg.norm(frames[:, None, :] - self.codebook_[None], axis=-1)
        symbols: np.ndarray = np.argmin(distances, axis=1)
        return symbols

    def fit_transform(self, X: np.ndarray) -> np.ndarray:
        return self.fit(X).transform(X)

    def to_arrays(self) -> dict[str, np.ndarray]:
        # -1 stands for None: np.array(None) is an object array, which a model file refuses.
        seed = -1 if self.random_state is None else self.random_state
        return {"codebook": self.codebook_.copy(), "random_state": np.array(seed, dtype=np.int64)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> VectorQuantizer:
        codebook = np.asarray(arrays["codebook"], dtype=float)
        seed = int(arrays["random_state"])
        quantizer = cls(n_symbols=len(codebook), random_state=None if seed == -1 else seed)
        quantizer.codebook_ = codebook
        return quantizer

    @staticmethod
    def _frames(X: np.ndarray) -> np.ndarray:
        frames = np.asarray(X, dtype=float)
        frames = frames[:, None] if frames.ndim == 1 else frames
        if frames.ndim != 2 or np.isnan(frames).any():
            raise ValueError(f"frames must be a finite (N, D) array, got shape {np.shape(X)} or NaN")
        return frames


#: SFINGE3D / Leap joints whose positions :func:`leap_hand_features` uses: the fingertips.
_LEAP_TIPS = (3, 7, 11, 15, 19)
_LEAP_VALUES = 7  # x, y, z, qx, qy, qz, qw per joint


def leap_hand_features(frames: np.ndarray) -> np.ndarray:
    """Per-frame features of SFINGE3D / Leap Motion rows (T, 140) → (T, 22).

    The five fingertips relative to the palm (15: the hand's shape, free of where it is),
    then the palm's position (3: the motion) and orientation quaternion (4). Joint j's
    values start at column 7 j; the palm is joint 0.
    """
    frames = np.asarray(frames, dtype=float)
    if frames.shape[-1] != 20 * _LEAP_VALUES:
        raise ValueError(f"Leap rows must have {20 * _LEAP_VALUES} values, got {frames.shape[-1]}")
    joints = frames.reshape(*frames.shape[:-1], 20, _LEAP_VALUES)
    palm = joints[..., 0, :3]
    tips = joints[..., _LEAP_TIPS, :3] - palm[..., None, :]
    shape = tips.reshape(*frames.shape[:-1], 3 * len(_LEAP_TIPS))
    features: np.ndarray = np.concatenate([shape, palm, joints[..., 0, 3:]], axis=-1)
    return features
