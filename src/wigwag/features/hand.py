"""Hand features from 21 MediaPipe landmarks (MP_HAND21): arrays (..., 21, D) in, arrays out.

Every function takes x, y (and ignores z), vectorises over leading dimensions, and wants
coordinates that share one scale on both axes (:func:`hand_points` makes them so from a
skeleton); y points down, as in images. A NaN landmark makes the values that use it NaN
(or "unknown"), never an exception.

Two families:

- descriptors for classifiers: Kazuhito Takahashi's 42-value vector and a scale- and
  rotation-free shape vector, combined by name through :data:`FEATURE_SETS`;
- finger states for the finger codes ("10000" is thumb open, the rest closed),
  by the seed's own distance rules or by joint bend angles, in the image plane or with
  MediaPipe's relative depth (``angles_3d``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Literal, Protocol

import numpy as np

from wigwag import jit
from wigwag.skeletons import MP_HAND21
from wigwag.types import Skeleton

__all__ = [
    "ANGLE_THRESHOLDS",
    "FEATURE_SETS",
    "FINGERS",
    "SHAPE_FEATURE_NAMES",
    "FeatureSet",
    "FingerRule",
    "angle_margins_from_shape",
    "angles_3d_margins_of_one",
    "feature_vector",
    "finger_code",
    "finger_margins",
    "finger_states",
    "finger_states_from_angles",
    "hand_points",
    "hand_shape_features",
    "hands_apart",
    "palm_centre",
    "palm_facing",
    "palm_size",
    "pointing_side",
    "states_from_margins",
    "takahashi_features",
]

#: Order of every per-finger array (states, margins, codes).
FINGERS = ("thumb", "index_finger", "middle_finger", "ring_finger", "pinky")

# Each finger's chain from the wrist out; bends are measured at the three inner joints.
_CHAIN_JOINTS = {
    "thumb": ("cmc", "mcp", "ip", "tip"),
    **{finger: ("mcp", "pip", "dip", "tip") for finger in FINGERS[1:]},
}
_CHAINS = tuple(
    (MP_HAND21.index("wrist"), *(MP_HAND21.index(f"{finger}_{j}") for j in _CHAIN_JOINTS[finger]))
    for finger in FINGERS
)
_WRIST = MP_HAND21.index("wrist")
_TIPS = tuple(chain[-1] for chain in _CHAINS)
_INDEX_MCP = MP_HAND21.index("index_finger_mcp")
_INDEX_PIP = MP_HAND21.index("index_finger_pip")
_MIDDLE_MCP = MP_HAND21.index("middle_finger_mcp")
_MIDDLE_PIP = MP_HAND21.index("middle_finger_pip")
_PINKY_MCP = MP_HAND21.index("pinky_mcp")
_PINKY_PIP = MP_HAND21.index("pinky_pip")
_THUMB_MCP = MP_HAND21.index("thumb_mcp")

# Landmark pairs of hand_shape_features' lengths, in column order, then the palm (the unit).
_LENGTH_PAIRS = np.array(
    [(tip, _WRIST) for tip in _TIPS]
    + list(itertools.pairwise(_TIPS))
    + [(_TIPS[0], _INDEX_MCP), (_WRIST, _MIDDLE_MCP)]
)

#: Column order of :func:`hand_shape_features` (25 columns).
SHAPE_FEATURE_NAMES: tuple[str, ...] = (
    *(f"bend_{finger}_{joint}" for finger in FINGERS for joint in _CHAIN_JOINTS[finger][:3]),
    *(f"{finger}_tip_to_wrist" for finger in FINGERS),
    *(f"{a}_tip_to_{b}_tip" for a, b in itertools.pairwise(FINGERS)),
    "thumb_tip_to_index_finger_mcp",
)

#: The angle rule's limits: a finger is open when its PIP + DIP bend is below ``finger_bend``
#: (radians); the thumb when its MCP + IP bend is below ``thumb_bend`` and its tip is at
#: least ``thumb_reach`` palm sizes from the index MCP (a straight thumb laid along the
#: index finger is closed).
ANGLE_THRESHOLDS: dict[str, float] = {
    "finger_bend": math.radians(60.0),
    "thumb_bend": math.radians(60.0),
    "thumb_reach": 0.25,
}


#: The finger-state rules of :func:`finger_margins`.
FingerRule = Literal["seed002", "angles", "angles_3d"]


class FeatureSet(Protocol):
    """A named hand descriptor: (..., 21, D) landmarks to (..., F) features."""

    def __call__(self, points: np.ndarray, *, handedness: str | None, mirror_left: bool) -> np.ndarray: ...


def _xy(points: np.ndarray) -> np.ndarray:
    xy = np.asarray(points, dtype=float)
    if xy.ndim < 2 or xy.shape[-2] != len(MP_HAND21) or xy.shape[-1] not in (2, 3):
        raise ValueError(f"hand landmarks must be (..., {len(MP_HAND21)}, 2 or 3), got {xy.shape}")
    return xy[..., :2]


def _mirrored(xy: np.ndarray, handedness: str | None, mirror_left: bool) -> np.ndarray:
    side = None if handedness is None else handedness.lower()
    if side not in (None, "left", "right"):
        raise ValueError(f"handedness must be 'left', 'right' or None, got {handedness!r}")
    if mirror_left and side == "left":
        flipped: np.ndarray = xy * np.array([-1.0, 1.0])
        return flipped
    return xy


def _norm(v: np.ndarray) -> np.ndarray:
    # sqrt of a sum is several times cheaper than np.linalg.norm on one small hand.
    n: np.ndarray = np.sqrt((v * v).sum(axis=-1))
    return n


def _distance(xy: np.ndarray, a: int, b: int) -> np.ndarray:
    return _norm(xy[..., a, :] - xy[..., b, :])


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    c: np.ndarray = u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    return c


def _bends(xy: np.ndarray) -> np.ndarray:
    """(..., 5, 3) bend at each finger's three inner joints, radians; 0 is straight."""
    chains = xy[..., np.array(_CHAINS), :]  # (..., 5, 5, 2)
    segments = chains[..., 1:, :] - chains[..., :-1, :]  # (..., 5, 4, 2)
    u, v = segments[..., :-1, :], segments[..., 1:, :]
    # Two landmarks on one pixel (small fingers often are) make a zero-length segment:
    # atan2(0, 0) is 0, so no visible bend counts as straight. Missing landmarks stay NaN.
    bend: np.ndarray = np.arctan2(np.abs(_cross(u, v)), (u * v).sum(axis=-1))
    return bend


def palm_size(points: np.ndarray) -> np.ndarray:
    """Wrist to middle-finger MCP distance (...,), the unit of every scale-free length here."""
    return _distance(_xy(points), _WRIST, _MIDDLE_MCP)


#: The palm's corners: the wrist and the four finger MCPs.
_PALM_CORNERS = np.array([_WRIST, _INDEX_MCP, _MIDDLE_MCP, MP_HAND21.index("ring_finger_mcp"), _PINKY_MCP])


def palm_centre(points: np.ndarray) -> np.ndarray:
    """The mean (..., 2) of the wrist and the four finger MCPs: where a hand is, steadier
    than the wrist alone as the fingers move; NaN when one of them is missing."""
    centre: np.ndarray = _xy(points)[..., _PALM_CORNERS, :].mean(axis=-2)
    return centre


def hands_apart(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """How far apart two hands (..., 21, D) are, in hand sizes: the distance between their
    :func:`palm_centre` over the mean of their :func:`palm_size` (NaN when either is
    missing or a palm has no size). Scale-free, so the same at any distance from the camera."""
    gap = _norm(palm_centre(first) - palm_centre(second))
    return _per_palm(gap, (palm_size(first) + palm_size(second)) / 2)


def _per_palm(length: np.ndarray, palm: np.ndarray) -> np.ndarray:
    out = np.full(np.broadcast(length, palm).shape, np.nan)
    ratio: np.ndarray = np.divide(length, palm, out=out, where=palm > 0)
    return ratio


def takahashi_features(points: np.ndarray) -> np.ndarray:
    """Kazuhito Takahashi's 42 values (..., 42): x0, y0, x1, y1, ... of each
    landmark relative to the wrist, divided by the largest absolute value of the row.

    Rows of Takahashi's ``keypoint.csv`` reshaped to (21, 2) come back unchanged. A row
    with any missing landmark, or with every landmark on the wrist, is all NaN.
    """
    xy = _xy(points)
    flat = (xy - xy[..., _WRIST : _WRIST + 1, :]).reshape(*xy.shape[:-2], 2 * len(MP_HAND21))
    scale = np.abs(flat).max(axis=-1, keepdims=True)  # NaN anywhere makes it NaN
    with np.errstate(divide="ignore", invalid="ignore"):
        result: np.ndarray = np.where(scale > 0, flat / scale, np.nan)
    return result


def hand_shape_features(
    points: np.ndarray, *, handedness: str | None = None, mirror_left: bool = True
) -> np.ndarray:
    """A 25-column descriptor (..., 25) free of scale, translation, in-plane rotation and
    mirroring (so the same for either hand, and for data of unknown handedness).

    Columns, in :data:`SHAPE_FEATURE_NAMES` order:

    - 0..14: bend angles in radians (0 straight, pi folded back) at the thumb's CMC, MCP,
      IP, then each finger's MCP, PIP, DIP (index, middle, ring, pinky);
    - 15..19: each fingertip's distance to the wrist, thumb first;
    - 20..23: distances between neighbouring fingertips (thumb-index ... ring-pinky);
    - 24: thumb tip to index MCP.

    Lengths are over :func:`palm_size`. ``handedness`` and ``mirror_left`` are accepted
    for the :data:`FEATURE_SETS` signature; mirroring changes nothing here.
    """
    xy = _xy(points)
    rows = xy.reshape(-1, len(MP_HAND21), 2)
    if len(rows) < jit.BATCH_ROWS:
        return np.array(_scalar_shape(rows.tolist())).reshape(*xy.shape[:-2], len(SHAPE_FEATURE_NAMES))
    if jit.ENABLED:
        shape: np.ndarray = _SHAPE_FEATURES.compiled(np.ascontiguousarray(rows))
        return shape.reshape(*xy.shape[:-2], len(SHAPE_FEATURE_NAMES))
    return _reference_shape(xy)


def _reference_shape(xy: np.ndarray) -> np.ndarray:
    """The numpy form of :func:`hand_shape_features` over (..., 21, 2): the reference the
    scalar and compiled forms are tested against."""
    # Every length in one gather: the live path classifies one hand at a time, where
    # numpy's per-call cost, not arithmetic, is the price.
    lengths = _norm(xy[..., _LENGTH_PAIRS[:, 0], :] - xy[..., _LENGTH_PAIRS[:, 1], :])
    bends = _bends(xy).reshape(*xy.shape[:-2], 3 * len(FINGERS))
    return np.concatenate([bends, _per_palm(lengths[..., :-1], lengths[..., -1:])], axis=-1)


def _shape_kernel(xy: np.ndarray) -> np.ndarray:
    """:func:`hand_shape_features`' numpy form as loops, for numba, over hands (N, 21, 2):
    the same operations in the same order, so the same bits (but on a CPU with AVX-512,
    where numpy's own arctan2 kernel rounds the bends differently in the last bit)."""
    n_bends = 3 * len(_CHAINS)
    n_lengths = _LENGTH_PAIRS.shape[0] - 1
    out = np.empty((xy.shape[0], n_bends + n_lengths))
    for i in range(xy.shape[0]):
        for f in range(len(_CHAINS)):
            chain = _CHAINS[f]
            for j in range(3):
                ux = xy[i, chain[j + 1], 0] - xy[i, chain[j], 0]
                uy = xy[i, chain[j + 1], 1] - xy[i, chain[j], 1]
                vx = xy[i, chain[j + 2], 0] - xy[i, chain[j + 1], 0]
                vy = xy[i, chain[j + 2], 1] - xy[i, chain[j + 1], 1]
                # numpy's sum starts from +0.0, so a dot product of two -0.0 terms is +0.0 there.
                out[i, 3 * f + j] = np.arctan2(abs(ux * vy - uy * vx), 0.0 + ux * vx + uy * vy)
        dx = xy[i, _LENGTH_PAIRS[n_lengths, 0], 0] - xy[i, _LENGTH_PAIRS[n_lengths, 1], 0]
        dy = xy[i, _LENGTH_PAIRS[n_lengths, 0], 1] - xy[i, _LENGTH_PAIRS[n_lengths, 1], 1]
        palm = np.sqrt(dx * dx + dy * dy)
        for m in range(n_lengths):
            dx = xy[i, _LENGTH_PAIRS[m, 0], 0] - xy[i, _LENGTH_PAIRS[m, 1], 0]
            dy = xy[i, _LENGTH_PAIRS[m, 0], 1] - xy[i, _LENGTH_PAIRS[m, 1], 1]
            out[i, n_bends + m] = np.sqrt(dx * dx + dy * dy) / palm if palm > 0 else np.nan
    return out


_SHAPE_FEATURES = jit.Kernel(_shape_kernel)

# The scalar path's landmark indices as plain ints: (bend triples per finger), length pairs.
_BEND_TRIPLES = tuple((chain[j], chain[j + 1], chain[j + 2]) for chain in _CHAINS for j in range(3))
_SCALAR_PAIRS = tuple((int(a), int(b)) for a, b in _LENGTH_PAIRS[:-1])
_PALM_PAIR = (int(_LENGTH_PAIRS[-1, 0]), int(_LENGTH_PAIRS[-1, 1]))


def _scalar_shape(hands: list[list[list[float]]]) -> list[list[float]]:
    """:func:`_shape_kernel` over Python floats, per hand (21, 2): the same operations in
    the same order, so the same bits, without numba (a live frame's one or two hands)."""
    result = []
    for xy in hands:
        row = []
        for a, b, c in _BEND_TRIPLES:
            ax, ay = xy[a]
            bx, by = xy[b]
            cx, cy = xy[c]
            ux, uy = bx - ax, by - ay
            vx, vy = cx - bx, cy - by
            # numpy's sum starts from +0.0, so a dot product of two -0.0 terms is +0.0 there.
            row.append(math.atan2(abs(ux * vy - uy * vx), 0.0 + ux * vx + uy * vy))
        (ax, ay), (bx, by) = xy[_PALM_PAIR[0]], xy[_PALM_PAIR[1]]
        dx, dy = ax - bx, ay - by
        palm = math.sqrt(dx * dx + dy * dy)
        for a, b in _SCALAR_PAIRS:
            (ax, ay), (bx, by) = xy[a], xy[b]
            dx, dy = ax - bx, ay - by
            row.append(math.sqrt(dx * dx + dy * dy) / palm if palm > 0 else math.nan)
        result.append(row)
    return result


def palm_facing(points: np.ndarray, *, handedness: str | None = None, mirror_left: bool = True) -> np.ndarray:
    """(..., 1): cross(wrist→index MCP, wrist→pinky MCP) over palm size², y down.

    Positive when a right hand (or a mirrored left one) shows its palm to an unmirrored
    camera, negative for its back. It means something only when the hand's side is known:
    on data that mixes unlabelled left and right hands its sign is noise, so it is a
    feature set of its own (``palm``), not part of ``shape``.
    """
    xy = _mirrored(_xy(points), handedness, mirror_left)
    wrist = xy[..., _WRIST, :]
    cross = _cross(xy[..., _INDEX_MCP, :] - wrist, xy[..., _PINKY_MCP, :] - wrist)[..., None]
    return _per_palm(cross, _distance(xy, _WRIST, _MIDDLE_MCP)[..., None] ** 2)


def _takahashi_set(points: np.ndarray, *, handedness: str | None, mirror_left: bool) -> np.ndarray:
    return takahashi_features(_mirrored(_xy(points), handedness, mirror_left))


#: Named descriptors for :func:`feature_vector`: ``takahashi`` (42), ``shape`` (25), ``palm`` (1).
FEATURE_SETS: dict[str, FeatureSet] = {
    "takahashi": _takahashi_set,
    "shape": hand_shape_features,
    "palm": palm_facing,
}


def feature_vector(
    points: np.ndarray, names: Sequence[str], *, handedness: str | None = None, mirror_left: bool = True
) -> np.ndarray:
    """The named :data:`FEATURE_SETS` concatenated in order (..., sum F).

    Left hands are mirrored onto right ones for every set when ``mirror_left``; raises
    KeyError listing the known sets for an unknown name.
    """
    unknown = [name for name in names if name not in FEATURE_SETS]
    if unknown or not names:
        raise KeyError(f"unknown hand feature sets {unknown}; known: {', '.join(FEATURE_SETS)}")
    parts = [FEATURE_SETS[name](points, handedness=handedness, mirror_left=mirror_left) for name in names]
    return np.concatenate(parts, axis=-1)


def finger_margins(points: np.ndarray, *, rule: FingerRule = "seed002") -> np.ndarray:
    """How clearly each finger is open (..., 5), thumb first: > 0 open, < 0 closed, NaN unknown.

    Margins are dimensionless, so that 0.2 means "20 % past the threshold" for every finger.

    ``seed002`` (the finger-code paper's section 3.3; seed 002, docs/seeds.md): a finger
    (index..pinky) is open when its tip is further from the wrist than the hand width, the
    index PIP to pinky PIP distance (the seed's "middle-base" joints); margin = tip distance
    / width − 1. The thumb is open when its tip is further from the middle finger's PIP than
    from its own MCP; margin = the ratio of those distances − 1. Distances alone make the
    rule rotation-free, but a fist seen from the front has its curled tips about a hand
    width from the wrist, so it often reads as open fingers, and a curled index of a
    thumbs-up as open (``11000``).

    ``angles``: a finger is open when nearly straight, its PIP + DIP bend below
    ``ANGLE_THRESHOLDS["finger_bend"]``; margin = 1 − bend / threshold. The thumb is open
    when its MCP + IP bend is below ``thumb_bend`` and its tip reaches ``thumb_reach`` palm
    sizes from the index MCP; margin = the smaller of the two relative margins. In the
    image plane (z ignored).

    ``angles_3d``: the ``angles`` rule with the same limits, its bends, reach and palm size
    measured in x, y and z (MediaPipe's relative depth, in x's units: what
    :func:`hand_points` gives). A thumb held out towards the camera, whose tip the image
    shows over the index MCP, is open by it and closed by ``angles``. Points without z
    (..., 21, 2) get the ``angles`` answer.
    """
    if rule == "angles_3d":
        return _angle_margins_3d(_xyz(points))
    xy = _xy(points)
    if rule == "seed002":
        width = _distance(xy, _INDEX_PIP, _PINKY_PIP)[..., None]
        tips = np.array(_TIPS[1:])
        tip_to_wrist = _norm(xy[..., tips, :] - xy[..., _WRIST : _WRIST + 1, :])
        to_middle = _distance(xy, _TIPS[0], _MIDDLE_PIP)
        to_own_mcp = _distance(xy, _TIPS[0], _THUMB_MCP)
        with np.errstate(divide="ignore", invalid="ignore"):
            fingers = np.where(width > 0, tip_to_wrist / width - 1.0, np.nan)
            thumb = np.where(to_own_mcp > 0, to_middle / to_own_mcp - 1.0, np.nan)
        return np.concatenate([thumb[..., None], fingers], axis=-1)
    if rule == "angles":
        return angle_margins_from_shape(hand_shape_features(xy))
    raise ValueError(f"unknown finger-state rule {rule!r}; known: seed002, angles, angles_3d")


def _xyz(points: np.ndarray) -> np.ndarray:
    xyz = np.asarray(points, dtype=float)
    if xyz.ndim < 2 or xyz.shape[-2] != len(MP_HAND21) or xyz.shape[-1] not in (2, 3):
        raise ValueError(f"hand landmarks must be (..., {len(MP_HAND21)}, 2 or 3), got {xyz.shape}")
    return xyz


def _angle_margins_3d(points: np.ndarray) -> np.ndarray:
    """The ``angles_3d`` margins (..., 5) of landmarks (..., 21, 2 or 3)."""
    chains = points[..., np.array(_CHAINS), :]  # (..., 5, 5, D)
    segments = chains[..., 1:, :] - chains[..., :-1, :]
    # The two outer joints of each chain: PIP and DIP of a finger, MCP and IP of the thumb.
    u, v = segments[..., 1:3, :], segments[..., 2:4, :]
    turn = _norm(np.cross(u, v)) if points.shape[-1] == 3 else np.abs(_cross(u, v))
    bend = np.arctan2(turn, (u * v).sum(axis=-1)).sum(axis=-1)  # (..., 5)
    margins: np.ndarray = 1.0 - bend / _BEND_LIMITS
    palm = _norm(points[..., _MIDDLE_MCP, :] - points[..., _WRIST, :])
    reach = _per_palm(_norm(points[..., _TIPS[0], :] - points[..., _INDEX_MCP, :]), palm)
    margins[..., 0] = np.minimum(margins[..., 0], reach / ANGLE_THRESHOLDS["thumb_reach"] - 1.0)
    return margins


def angles_3d_margins_of_one(rows: list[list[float]]) -> list[float]:
    """:func:`finger_margins` (``rule="angles_3d"``) of one hand given as Python rows
    (21 of x, y, z), over Python floats: a live frame's finger code without a dozen numpy
    calls on 21 points. Equal to the numpy rule up to rounding (the last bit or two)."""
    margins = []
    for finger, (_, a, b, c, d) in enumerate(_CHAINS):
        bend = 0.0
        for p, q, r in ((a, b, c), (b, c, d)):
            ux, uy, uz = rows[q][0] - rows[p][0], rows[q][1] - rows[p][1], rows[q][2] - rows[p][2]
            vx, vy, vz = rows[r][0] - rows[q][0], rows[r][1] - rows[q][1], rows[r][2] - rows[q][2]
            cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            bend += math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ux * vx + uy * vy + uz * vz)
        margins.append(1.0 - bend / _BEND_LIMIT_LIST[finger])

    def distance(i: int, j: int) -> float:
        dx, dy, dz = rows[i][0] - rows[j][0], rows[i][1] - rows[j][1], rows[i][2] - rows[j][2]
        return math.sqrt(dx * dx + dy * dy + dz * dz)

    palm = distance(_MIDDLE_MCP, _WRIST)
    reach = distance(_TIPS[0], _INDEX_MCP) / palm if palm > 0 else math.nan
    thumb = reach / ANGLE_THRESHOLDS["thumb_reach"] - 1.0
    # min() would keep a margin over NaN; NaN, unknown, must win as np.minimum lets it.
    margins[0] = math.nan if thumb != thumb or margins[0] != margins[0] else min(margins[0], thumb)
    return margins


def seed002_margins_of_one(rows: list[list[float]]) -> list[float]:
    """:func:`finger_margins` (``rule="seed002"``) of one hand given as Python rows
    (21 of x, y[, z]), over Python floats: the same operations in the same order, so the
    same bits. For a live frame, where a dozen numpy calls on 21 points cost several
    times the arithmetic."""

    def distance(a: int, b: int) -> float:
        dx, dy = rows[a][0] - rows[b][0], rows[a][1] - rows[b][1]
        return math.sqrt(dx * dx + dy * dy)

    width = distance(_INDEX_PIP, _PINKY_PIP)
    to_own_mcp = distance(_TIPS[0], _THUMB_MCP)
    margins = [distance(_TIPS[0], _MIDDLE_PIP) / to_own_mcp - 1.0 if to_own_mcp > 0 else math.nan]
    margins += [distance(tip, _WRIST) / width - 1.0 if width > 0 else math.nan for tip in _TIPS[1:]]
    return margins


def angle_margins_from_shape(shape: np.ndarray) -> np.ndarray:
    """The ``angles`` rule's margins (..., 5) from :func:`hand_shape_features` (..., 25).

    The shape features already hold every bend and the thumb's reach, so a caller that has
    them gets the finger code without computing the geometry again.
    """
    bends = shape[..., : 3 * len(FINGERS)].reshape(*shape.shape[:-1], len(FINGERS), 3)
    margins: np.ndarray = 1.0 - (bends[..., 1] + bends[..., 2]) / _BEND_LIMITS
    reach = shape[..., SHAPE_FEATURE_NAMES.index("thumb_tip_to_index_finger_mcp")]
    margins[..., 0] = np.minimum(margins[..., 0], reach / ANGLE_THRESHOLDS["thumb_reach"] - 1.0)  # NaN stays
    return margins


# Per finger, the bend its two outer joints may add up to while it still counts as open.
_BEND_LIMIT_LIST = [ANGLE_THRESHOLDS["thumb_bend"]] + [ANGLE_THRESHOLDS["finger_bend"]] * (len(FINGERS) - 1)
_BEND_LIMITS = np.array(_BEND_LIMIT_LIST)


def states_from_margins(margins: np.ndarray) -> np.ndarray:
    """Finger states from :func:`finger_margins`: 1.0 open, 0.0 closed, NaN unknown."""
    return np.where(np.isnan(margins), np.nan, (margins > 0).astype(float))


def finger_states(points: np.ndarray) -> np.ndarray:
    """The finger-code paper's finger states (..., 5), thumb first: 1.0 open, 0.0 closed,
    NaN unknown.

    See :func:`finger_margins` (``rule="seed002"``) for the rules and where they fail.
    """
    return states_from_margins(finger_margins(points, rule="seed002"))


def finger_states_from_angles(points: np.ndarray) -> np.ndarray:
    """Finger states (..., 5) from joint bend angles: 1.0 open, 0.0 closed, NaN unknown.

    Sturdier than :func:`finger_states` on fists and foreshortened hands; see
    :func:`finger_margins` (``rule="angles"``).
    """
    return states_from_margins(finger_margins(points, rule="angles"))


def finger_code(states: np.ndarray) -> str | None:
    """One hand's states (5,) as a finger-code bit string, thumb first ("10000": thumb
    only).

    None when any state is unknown (NaN): a partial code would name the wrong gesture.
    """
    row = np.asarray(states, dtype=float)
    if row.shape != (len(FINGERS),):
        raise ValueError(f"finger states must be ({len(FINGERS)},), got {row.shape}")
    if np.isnan(row).any():
        return None
    return "".join("1" if state > 0 else "0" for state in row)


def pointing_side(points: np.ndarray, *, mirrored: bool = False) -> Literal["left", "right"] | None:
    """Which way one hand (21, D) points when its index tip is its extreme point sideways.

    The finger-code paper calls the hand "Left" when the index tip has the smallest x of all
    21 landmarks and "Right" when it has the largest. The answer is the person's own side
    (the operator facing the camera): in a plain camera image the person's left is the
    image's right, so the smallest x means "right"; with ``mirrored`` (a selfie view flipped
    horizontally, as the paper's MediaPipe demo shows it) it means "left". None when the
    index tip is not the extreme point or any landmark is missing.
    """
    xy = _xy(points)
    if xy.shape != (len(MP_HAND21), 2):
        raise ValueError(f"pointing_side takes one hand ({len(MP_HAND21)}, D), got {np.shape(points)}")
    if np.isnan(xy).any():
        return None
    x = xy[:, 0]
    tip = x[_TIPS[1]]
    if tip == x.min():
        return "left" if mirrored else "right"
    if tip == x.max():
        return "right" if mirrored else "left"
    return None


def hand_points(skeleton: Skeleton) -> np.ndarray:
    """An MP_HAND21 skeleton's points (21, 3) in isotropic, pixel-proportional units.

    x and y are scaled by the image size (:meth:`Skeleton.pixel_scale`); z by the width,
    the scale MediaPipe gives relative depth in. Raises ValueError for other layouts.
    """
    if skeleton.layout != MP_HAND21:
        raise ValueError(f"hand_points needs an {MP_HAND21.name} skeleton, got {skeleton.layout.name}")
    scale = skeleton.pixel_scale()
    result: np.ndarray = skeleton.points * np.array([scale[0], scale[1], scale[0]])
    return result


def hand_rows(skeleton: Skeleton) -> list[list[float]]:
    """:func:`hand_points` as Python rows (21 of x, y, z), computed over Python floats
    (bit-identical): a live frame's finger code reads them without a numpy call."""
    if skeleton.layout != MP_HAND21:
        raise ValueError(f"hand_rows needs an {MP_HAND21.name} skeleton, got {skeleton.layout.name}")
    sx, sy = skeleton.pixel_factors()
    return [[x * sx, y * sy, z * sx] for x, y, z in skeleton.points.tolist()]
