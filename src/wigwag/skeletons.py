"""Keypoint layouts with named joints, and conversion between them.

Features ask for joints by name, so any layout that has them works. Joints a layout lacks
but that can be derived (BODY_25's neck is the midpoint of the shoulders in MediaPipe's
33-point pose) are synthesised here, in one place.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np

from wigwag.types import Layout, Skeleton

__all__ = [
    "BODY25",
    "COCO18",
    "LAYOUTS",
    "MP_HAND21",
    "MP_POSE33",
    "SYNTHESISED",
    "convert",
    "joints",
    "layout_by_name",
]


def _chain(*names: str) -> tuple[tuple[str, str], ...]:
    return tuple(itertools.pairwise(names))


def _right_then_left(*parts: str) -> tuple[str, ...]:
    """The joints ``parts`` of the right side, then the same of the left: OpenPose's order."""
    return tuple(f"{side}_{part}" for side in ("right", "left") for part in parts)


_ARMS_AND_TORSO = (
    _chain("left_wrist", "left_elbow", "left_shoulder", "right_shoulder", "right_elbow", "right_wrist")
    + _chain("left_shoulder", "left_hip", "right_hip", "right_shoulder")
    + _chain("left_hip", "left_knee", "left_ankle")
    + _chain("right_hip", "right_knee", "right_ankle")
)

MP_POSE33 = Layout(
    name="MP_POSE33",
    joints=(
        "nose",
        "left_eye_inner",
        "left_eye",
        "left_eye_outer",
        "right_eye_inner",
        "right_eye",
        "right_eye_outer",
        "left_ear",
        "right_ear",
        "mouth_left",
        "mouth_right",
        "left_shoulder",
        "right_shoulder",
        "left_elbow",
        "right_elbow",
        "left_wrist",
        "right_wrist",
        "left_pinky",
        "right_pinky",
        "left_index",
        "right_index",
        "left_thumb",
        "right_thumb",
        "left_hip",
        "right_hip",
        "left_knee",
        "right_knee",
        "left_ankle",
        "right_ankle",
        "left_heel",
        "right_heel",
        "left_foot_index",
        "right_foot_index",
    ),
    bones=_ARMS_AND_TORSO
    + _chain("left_wrist", "left_index")
    + _chain("right_wrist", "right_index")
    + _chain("left_ear", "left_eye", "nose", "right_eye", "right_ear")
    + _chain("left_ankle", "left_heel", "left_foot_index")
    + _chain("right_ankle", "right_heel", "right_foot_index"),
)

BODY25 = Layout(
    name="BODY25",
    joints=(
        "nose",
        "neck",
        *_right_then_left("shoulder", "elbow", "wrist"),
        "mid_hip",
        *_right_then_left("hip", "knee", "ankle"),
        *_right_then_left("eye"),
        *_right_then_left("ear"),
        *(f"{side}_{part}" for side in ("left", "right") for part in ("big_toe", "small_toe", "heel")),
    ),
    bones=_chain(
        "left_wrist", "left_elbow", "left_shoulder", "neck", "right_shoulder", "right_elbow", "right_wrist"
    )
    + _chain("nose", "neck", "mid_hip")
    + _chain("left_knee", "left_hip", "mid_hip", "right_hip", "right_knee")
    + _chain("left_knee", "left_ankle", "left_heel")
    + _chain("right_knee", "right_ankle", "right_heel")
    + _chain("left_ear", "left_eye", "nose", "right_eye", "right_ear"),
)

COCO18 = Layout(
    name="COCO18",
    joints=(
        "nose",
        "neck",
        *_right_then_left("shoulder", "elbow", "wrist"),
        *_right_then_left("hip", "knee", "ankle"),
        *_right_then_left("eye"),
        *_right_then_left("ear"),
    ),
    bones=_chain(
        "left_wrist", "left_elbow", "left_shoulder", "neck", "right_shoulder", "right_elbow", "right_wrist"
    )
    + _chain("right_hip", "neck", "left_hip")
    + _chain("left_hip", "left_knee", "left_ankle")
    + _chain("right_hip", "right_knee", "right_ankle")
    + _chain("nose", "neck")
    + _chain("left_ear", "left_eye", "nose", "right_eye", "right_ear"),
)

_FINGERS = ("thumb", "index_finger", "middle_finger", "ring_finger", "pinky")
_FINGER_JOINTS = {
    "thumb": ("cmc", "mcp", "ip", "tip"),
    "index_finger": ("mcp", "pip", "dip", "tip"),
    "middle_finger": ("mcp", "pip", "dip", "tip"),
    "ring_finger": ("mcp", "pip", "dip", "tip"),
    "pinky": ("mcp", "pip", "dip", "tip"),
}

MP_HAND21 = Layout(
    name="MP_HAND21",
    joints=("wrist", *(f"{f}_{j}" for f in _FINGERS for j in _FINGER_JOINTS[f])),
    bones=tuple(bone for f in _FINGERS for bone in _chain("wrist", *(f"{f}_{j}" for j in _FINGER_JOINTS[f])))
    + _chain("index_finger_mcp", "middle_finger_mcp", "ring_finger_mcp", "pinky_mcp"),
)

LAYOUTS: dict[str, Layout] = {layout.name: layout for layout in (MP_POSE33, BODY25, COCO18, MP_HAND21)}

#: Joints some layouts lack, made as the midpoint of two they have.
SYNTHESISED: dict[str, tuple[str, str]] = {
    "neck": ("left_shoulder", "right_shoulder"),
    "mid_hip": ("left_hip", "right_hip"),
}


def layout_by_name(name: str) -> Layout:
    try:
        return LAYOUTS[name.upper()]
    except KeyError as err:
        raise KeyError(f"unknown layout {name!r}; known: {', '.join(LAYOUTS)}") from err


def _row(layout: Layout, array: np.ndarray, name: str) -> np.ndarray:
    """One joint's row from a (..., J, D) array, synthesised or NaN when the layout lacks it."""
    if name in layout:
        return np.asarray(array[..., layout.index(name), :], dtype=float)
    if name in SYNTHESISED:
        a, b = SYNTHESISED[name]
        if a in layout and b in layout:
            midpoint: np.ndarray = (array[..., layout.index(a), :] + array[..., layout.index(b), :]) / 2.0
            return midpoint
    return np.full(array.shape[:-2] + array.shape[-1:], np.nan)


@functools.cache
def joint_sources(layout: Layout, names: tuple[str, ...]) -> tuple[tuple[int, int] | None, ...]:
    """Where each named joint comes from, as :func:`joints` finds it: the layout's rows
    ``(i, i)`` for a joint it has, ``(a, b)`` for a midpoint it synthesises, None for NaN.
    For per-frame code that reads a few joints from Python lists (cached per layout)."""
    sources: list[tuple[int, int] | None] = []
    for name in names:
        if name in layout:
            sources.append((layout.index(name), layout.index(name)))
        elif name in SYNTHESISED and all(part in layout for part in SYNTHESISED[name]):
            a, b = SYNTHESISED[name]
            sources.append((layout.index(a), layout.index(b)))
        else:
            sources.append(None)
    return tuple(sources)


def joints(layout: Layout, points: np.ndarray, names: tuple[str, ...] | list[str]) -> np.ndarray:
    """Rows of ``points`` (..., J, D) for named joints, as (..., len(names), D).

    Joints the layout lacks are synthesised where :data:`SYNTHESISED` says how, else NaN.
    """
    return np.stack([_row(layout, points, name) for name in names], axis=-2)


def convert(skeleton: Skeleton, layout: Layout) -> Skeleton:
    """The same person in another layout; joints that cannot be had are NaN."""
    points = joints(skeleton.layout, skeleton.points, layout.joints)
    scores = joints(skeleton.layout, skeleton.scores[:, None], layout.joints)[:, 0]
    world = None if skeleton.world is None else joints(skeleton.layout, skeleton.world, layout.joints)
    return Skeleton(
        layout=layout,
        points=points,
        scores=scores,
        world=world,
        handedness=skeleton.handedness,
        track_id=skeleton.track_id,
        image_size=skeleton.image_size,
    )
