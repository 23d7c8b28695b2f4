"""The operator's speed frame by frame, for a filter whose fast path asks for a still hand.

:func:`wigwag.features.stillness.skeleton_speed` is the pure measure between two frames;
:class:`OperatorSpeed` keeps the last frame's operator so that a stream of frames gets one
speed each. The in-process pipeline and the split pipeline's recognizer node both measure
it in :class:`wigwag.stages.Perception`, and ``benchmarks/bench_filter_curve.py`` with the
same class, so its replay sees the speeds the pipeline saw.
"""

from __future__ import annotations

import math

from wigwag.features.stillness import skeleton_speed
from wigwag.types import Skeleton

__all__ = ["OperatorSpeed"]


class OperatorSpeed:
    """``update`` once per frame, in time order, with the frame's operator (None when not
    seen): the operator's speed since the previous frame, in its sizes per second, or NaN
    when unknown (the first frame, a frame after one without the operator, another person)."""

    def __init__(self) -> None:
        self._last: Skeleton | None = None
        self._last_t = math.nan

    def update(self, operator: Skeleton | None, t: float) -> float:
        speed = skeleton_speed(self._last, operator, t - self._last_t)
        self._last, self._last_t = operator, t
        return speed

    def reset(self) -> None:
        self._last, self._last_t = None, math.nan
