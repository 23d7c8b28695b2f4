"""Temporal filter: noisy per-frame gestures in, stable events out.

A gesture becomes an event only when it is the top answer in at least ``k`` of the last
``n`` frames and has stayed so for ``min_hold`` seconds. A frame's top answer is its best
scored one, but an ``immediate`` one before any other (two hands in view: an open palm
beside a surer thumb up). Answers below ``min_score`` count
as "nothing". Gestures in ``immediate`` (``stop`` by default) need only ``immediate_k``
votes and no hold time, because stopping late is the failure that hurts people. When
several gestures pass, one no longer shown (no vote in the last ``k`` frames) gives way to
one that is, unless it is an ``immediate`` one; then the one earlier in ``priority`` wins,
then the most frequent. (A window of at least twice ``k``, which bridges the gaps of a
moving signal, would otherwise let the last signal's votes hold off the next one for up to
``n - k`` frames; with ``n`` under ``2 k`` a gesture without a vote in its last ``k`` frames
cannot pass, so there the rule changes nothing.) While
an event holds, the filter repeats it every frame (``Event.since`` tells when it began),
so a controller can tell "still shown" from "gone".

A fast path, off by default, confirms a gesture sooner when the recognizer is sure: once
the last ``sure_frames`` frames all name the same gesture with a score of at least
``sure_score``, it is an event at once, without the window's votes or the hold. Less certain
frames still go through the vote and the hold, so a recognizer that is unsure of what it
sees while a hand moves costs the slow path's delay and not false events.

The fast path can also ask for a still operator (``sure_max_speed``, off by default): a
static gesture is a hand held still, and a recognizer can be as sure of a hand on its way
somewhere. A frame is then sure only when the caller's ``speed`` for it (the operator's,
:func:`wigwag.features.stillness.skeleton_speed`, in hand sizes or shoulder widths per
second) is at most ``sure_max_speed``; an unknown speed (None, NaN: no skeleton reached the
filter, the operator just appeared) is not still, and the gesture goes through the votes.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

from pydantic import BaseModel, ConfigDict, Field, model_validator

from wigwag.types import NOTHING, Event, Gesture

__all__ = ["MAX_WINDOW", "FilterConfig", "StabilityFilter"]

#: Longest voting window, in frames (half a minute at 30 fps): the window is a deque the
#: filter keeps and counts every frame, so its length must stay a number of frames.
MAX_WINDOW = 1000


class FilterConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    k: int = Field(default=4, ge=1, description="Votes it needs in the window.")
    n: int = Field(default=6, ge=1, le=MAX_WINDOW, description="The voting window, in frames.")
    min_hold: float = Field(
        default=0.3, ge=0.0, allow_inf_nan=False, description="Seconds held before it fires."
    )
    min_score: float = Field(default=0.0, ge=0.0, le=1.0, description="Lower scores count as nothing.")
    immediate: list[str] = Field(
        default_factory=lambda: ["stop"],
        description="Gestures that skip min_hold and need only immediate_k votes.",
    )
    immediate_k: int = Field(default=2, ge=1, description="Votes an immediate gesture needs in the window.")
    priority: list[str] = Field(default_factory=lambda: ["stop"], description="Tie-break order, first wins.")
    # The fast path (see the module's docstring); the help stays short for `run --help`.
    sure_frames: int = Field(
        default=0,
        ge=0,
        le=MAX_WINDOW,
        description="Frames in a row at sure_score or more that fire at once (0: off).",
    )
    sure_score: float | None = Field(default=None, ge=0.0, le=1.0, description="Score a sure frame needs.")
    sure_max_speed: float | None = Field(
        default=None,
        gt=0.0,
        allow_inf_nan=False,
        description="A sure frame's top speed, sizes/s.",
    )

    @model_validator(mode="after")
    def _k_fits_window(self) -> FilterConfig:
        for name in ("k", "immediate_k"):
            if getattr(self, name) > self.n:
                raise ValueError(f"{name} ({getattr(self, name)}) cannot exceed the window n ({self.n})")
        if self.sure_frames and self.sure_score is None:
            raise ValueError(
                f"sure_frames ({self.sure_frames}) needs sure_score, the score each frame must reach"
            )
        return self


class StabilityFilter:
    """k-of-n voting with a minimum hold time, and the fast path for sure frames. ``update``
    once per frame, in time order."""

    def __init__(self, config: FilterConfig | None = None) -> None:
        self.config = config or FilterConfig()
        self._votes: deque[str] = deque()
        # Votes per gesture in the window, nothing excluded, kept as votes come and go:
        # cheaper per frame than counting the window again.
        self._counts: dict[str, int] = {}
        # Frames voted so far, and the frame of each gesture's latest vote.
        self._frames = 0
        self._last_vote: dict[str, int] = {}
        self._candidate: str | None = None
        self._candidate_since = 0.0
        self._fired_at: float | None = None
        self._scores: dict[str, float] = {}
        # The fast path's run: the gesture the last frames named with a sure score, and how
        # many frames in a row they did.
        self._sure_name: str | None = None
        self._sure_run = 0

    def reset(self) -> None:
        self._votes.clear()
        self._counts.clear()
        self._last_vote.clear()
        self._candidate, self._fired_at = None, None
        self._sure_name, self._sure_run = None, 0

    @property
    def wants_speed(self) -> bool:
        """Whether :meth:`update` reads ``speed`` (``sure_max_speed`` is set): without it a
        caller need not measure the operator's."""
        return self.config.sure_max_speed is not None

    def _still(self, speed: float | None) -> bool:
        limit = self.config.sure_max_speed
        if limit is None:
            return True
        # NaN compares False: an unknown speed is not still.
        return isinstance(speed, int | float) and speed <= limit

    def _vote(self, gestures: Sequence[Gesture], still: bool) -> str:
        # A score that is not a finite number (NaN, None from a foreign recognizer) is no
        # answer at all: it must neither vote nor compare.
        valid = [
            g
            for g in gestures
            if g.name != NOTHING
            and isinstance(g.score, int | float)
            and math.isfinite(g.score)
            and g.score >= self.config.min_score
        ]
        if not valid:
            self._count_sure(None, 0.0)
            return NOTHING
        # A stop in the frame gets its vote whatever else scores higher: with two hands in
        # view, an open palm beside a surer thumb up must still stop the robot.
        immediate = self.config.immediate
        best = max(valid, key=lambda g: (g.name in immediate, g.score))
        self._scores[best.name] = best.score
        self._count_sure(best.name if still else None, best.score)
        return best.name

    def _count_sure(self, name: str | None, score: float) -> None:
        sure_score = self.config.sure_score
        if name is None or sure_score is None or score < sure_score:
            self._sure_name, self._sure_run = None, 0
        elif name == self._sure_name:
            self._sure_run += 1
        else:
            self._sure_name, self._sure_run = name, 1

    def _sure(self) -> str | None:
        """The gesture the fast path confirms on this frame, or None."""
        frames = self.config.sure_frames
        return self._sure_name if frames and self._sure_run >= frames else None

    def _add_vote(self, vote: str) -> None:
        votes, counts = self._votes, self._counts
        if len(votes) == self.config.n:
            gone = votes.popleft()
            if gone != NOTHING:
                left = counts[gone] - 1
                if left:
                    counts[gone] = left
                else:
                    del counts[gone]
        votes.append(vote)
        self._frames += 1
        if vote != NOTHING:
            counts[vote] = counts.get(vote, 0) + 1
            self._last_vote[vote] = self._frames

    def _winner(self) -> str | None:
        counts = self._counts
        if not counts:
            return None
        config = self.config
        passing = [
            name
            for name, count in counts.items()
            if count >= (config.immediate_k if name in config.immediate else config.k)
        ]
        if not passing:
            return None
        if len(passing) > 1:
            shown = [
                name
                for name in passing
                if name in config.immediate or self._frames - self._last_vote[name] < config.k
            ]
            passing = shown or passing
        return min(passing, key=lambda name: (self._priority(name), -counts[name]))

    def _priority(self, name: str) -> int:
        order = self.config.priority
        return order.index(name) if name in order else len(order)

    def update(self, gestures: Sequence[Gesture], t: float, *, speed: float | None = None) -> Event | None:
        """The stable event at time ``t``, or None when no gesture is stable. ``speed`` is
        the operator's on this frame (see the module's docstring), read only with
        ``sure_max_speed``."""
        self._add_vote(self._vote(gestures, self._still(speed)))
        winner, sure = self._winner(), self._sure()
        # A sure gesture wins over the window's, unless the window's comes first in priority
        # (a stop voted in the window still beats a sure forward).
        fast = sure is not None and (winner is None or self._priority(sure) <= self._priority(winner))
        if fast:
            winner = sure
        if winner != self._candidate:
            self._candidate, self._candidate_since, self._fired_at = winner, t, None
        if winner is None:
            return None
        held = t - self._candidate_since
        # Once fired, an event holds while its gesture keeps winning: the hold is only for
        # its start, so a fast-path event does not drop when a frame is less sure.
        waiting = self._fired_at is None and not fast and winner not in self.config.immediate
        if waiting and held < self.config.min_hold:
            return None
        if self._fired_at is None:
            self._fired_at = t
        return Event(name=winner, t=t, since=self._fired_at, score=self._scores.get(winner, 1.0))
