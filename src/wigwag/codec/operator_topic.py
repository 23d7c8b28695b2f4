"""The split pipeline's ``operator`` message: whom the recognizer node's tracker keeps as
the operator, sent back to the estimator node so that a multi-person estimator updates that
person on every frame (:func:`wigwag.estimators.follow.follow_operator`), as ``wigwag run``
tells it in-process.

One message per frame the recognizer tracked (strict JSON, :func:`~wigwag.codec.jsonl.encode`)::

    {"frame": 12, "t": 0.48, "operator": {"layout", "points", "scores", "world": null,
                                          "handedness", "track_id", "image_size"} | null}

``operator`` is the tracker's skeleton as :func:`~wigwag.codec.jsonl.skeleton_json` writes
it (its blanked points null, bit for bit), without its world points: the estimator finds
its person by the image points alone (:func:`~wigwag.estimators.follow.followed_index`),
and they are a third of the bytes. ``null``: the tracker has no operator (not yet chosen,
or lost), so the estimator goes back to the largest person. Plain Python and numpy; no
ROS, DDS or pipeline import.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from wigwag.codec.jsonl import skeleton_from_json, skeleton_json
from wigwag.types import Skeleton

__all__ = ["OperatorMessage", "operator_message", "read_operator_message"]


@dataclass(frozen=True, eq=False)
class OperatorMessage:
    """The tracker's operator after the frame ``index`` at time ``t`` (None: nobody)."""

    index: int
    t: float
    operator: Skeleton | None


def operator_message(index: int, t: float, operator: Skeleton | None) -> dict[str, Any]:
    """The ``operator`` message of one frame (before encoding; add ``*_ns`` fields freely)."""
    said = None if operator is None else skeleton_json(dataclasses.replace(operator, world=None))
    return {"frame": int(index), "t": float(t), "operator": said}


def read_operator_message(data: dict[str, Any]) -> OperatorMessage:
    """A decoded ``operator`` message; ValueError saying what is wrong when it is not one
    (a frame index, a finite time, and a skeleton or null)."""
    index, t, said = data.get("frame"), data.get("t"), data.get("operator", ...)
    if isinstance(index, bool) or not isinstance(index, int) or index < 0:
        raise ValueError(f"an operator message needs a frame index >= 0, got {index!r}")
    if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
        raise ValueError(f"an operator message needs a finite time t, got {t!r}")
    if said is ...:
        raise ValueError(f"an operator message needs operator (a skeleton or null), got keys {sorted(data)}")
    if said is not None and not isinstance(said, dict):
        raise ValueError(f"operator: a skeleton or null, got {type(said).__name__}")
    try:
        operator = None if said is None else skeleton_from_json(said)
    except (TypeError, ValueError, IndexError, KeyError) as err:
        raise ValueError(f"operator: {err}") from err
    return OperatorMessage(index=index, t=float(t), operator=operator)
