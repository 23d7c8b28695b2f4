"""Pick one operator among the people (or hands) in view, and keep them.

The operator is sticky: once chosen, the tracker follows the skeleton whose box matches
the operator's last box, or that box moved on by its recent velocity (overlap, else a
nearby centre). With somebody else in view it must also have the operator's body (shoulder
width, neck and torso in the image change little from one frame to the next:
:mod:`wigwag.bodies`) and must not continue a bystander's path better, so a bystander
crossing in front of the operator (nearer the camera, so bigger; or walking side on, so
narrower) does not match even where their box covers the operator's. On video, with
somebody else in view, it must also look like the operator: their torso's colours
(:mod:`wigwag.operator_look`; the frame's image comes through :meth:`OperatorTracker.see`),
so a bystander of the operator's size in other clothes does not match either. While nobody
matches, the operator is hidden and the tracker answers None (the controller then stops
the robot, as for a lost operator); the operator seen again within ``lost_after`` seconds
keeps their track id; one covered by somebody in front of them (that person's box over
their last one) is held for up to :data:`COVER_HOLD_S`, and given the role back only when
their body and (on video) their look match again. Only after the operator has been out of
sight for longer is a new one chosen, with a new track id: by ``policy``, or, with ``handover`` set, only when
somebody makes the hand-over gesture (:mod:`wigwag.handover`). A bigger or more central
newcomer never takes over while the operator is in view, and neither does a bystander's
hand-over gesture: it claims only a free robot. Each update's decisions are
:attr:`OperatorTracker.events_`. Time comes from the frames (``t``), never the wall clock.
See docs/operator.md.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from wigwag.bodies import (
    MAX_VELOCITY_GAP_S,
    Body,
    Box,
    Track,
    box_centre,
    box_iou,
    pixel_aspect,
    point_distance,
    usable_box,
)
from wigwag.handover import HANDOVER_GESTURES, HandoverHold, handover_test
from wigwag.operator_look import OperatorLook
from wigwag.types import Skeleton
from wigwag.values import Seconds

__all__ = ["COVER_HOLD_S", "COVER_PART", "POLICIES", "OperatorEvent", "OperatorTracker", "TrackerConfig"]

logger = logging.getLogger(__name__)

POLICIES = ("largest", "central")

#: A candidate whose box centre is within this many previous-box diagonals still matches.
_MAX_CENTRE_SHIFT = 0.5
#: Seconds a covered operator (somebody else's box over their last one while they are hidden)
#: is held, hidden, before they are lost, when that is longer than ``lost_after``. A person
#: walking past in front at 1 m/s covers an operator's upper body for about 0.5-1 s; then
#: MultiPose needs a frame or a few to find the operator again (it searches their last
#: place every frame for SEARCH_S, estimators/operator_search.py). 3 s holds through a
#: slow passer-by or two one after the other, and bounds how long a stopped robot waits
#: for an operator who left behind the passer-by before somebody else may take it.
COVER_HOLD_S = 3.0
#: A hidden operator is covered when another person's box covers this part of their last box.
COVER_PART = 0.25
#: Masks of usable joints kept at most (one per set of low joints seen lately).
_MAX_MASKS = 64

#: A skeleton in view, its usable box, its joints that score too low, and its body.
_Candidate = tuple[Skeleton, Box, list[int], Body]


class TrackerConfig(BaseModel):
    """The tracker's options, declared once: :class:`OperatorTracker`'s keyword arguments
    and the pipeline spec's ``tracker`` section."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    policy: str = Field(
        "largest",
        description="Operator: largest or central.",
    )
    # The descriptions are --help's, one line each (tests/test_cli_help.py's budget).
    #: Joints scored lower than this count as missing.
    min_joint_score: float = Field(0.3, ge=0, le=1, description="Usable joint score.")
    #: Seconds the operator may be out of sight (hidden) and still keep their track.
    lost_after: Seconds = Field(0.5, description="Seconds till lost.")
    #: The gesture that claims a free robot (:data:`wigwag.handover.HANDOVER_GESTURES`);
    #: ``off``: the policy chooses, as before.
    handover: str = Field("off", description="raised_hand or off.")
    #: Seconds the hand-over gesture is held before it claims.
    handover_hold: Seconds = Field(1.0, description="Seconds to hold it.")
    #: The tracker's events in the log and the live view (on with ``handover`` too).
    events: bool = Field(False, description="Log the operator's changes.")
    #: With several people in view the tracker compares their clothes' colours with the
    #: operator's (:mod:`wigwag.operator_look`; needs the frame's image: video, not
    #: keypoints); this turns that off. A negative switch: off by default, one help line.
    skip_appearance: bool = Field(False, description="Skip the clothes-colour cue.")

    @field_validator("policy")
    @classmethod
    def _known_policy(cls, value: str) -> str:
        if value not in POLICIES:
            raise ValueError(f"unknown operator policy {value!r}; known: {', '.join(POLICIES)}")
        return value

    @field_validator("handover")
    @classmethod
    def _known_handover(cls, value: str) -> str:
        if value not in HANDOVER_GESTURES:
            raise ValueError(f"unknown hand-over gesture {value!r}; known: {', '.join(HANDOVER_GESTURES)}")
        return value


_DEFAULTS = TrackerConfig()


@dataclass(frozen=True)
class OperatorEvent:
    """What the tracker decided on a frame about the operator (``track``, a track id):

    - ``chosen``: a new operator, picked by the policy;
    - ``handover``: a new operator, who made the hand-over gesture;
    - ``hidden``: the operator is out of sight (or matches nobody), the track kept;
    - ``covered``: the hidden operator is covered by somebody in front of them;
    - ``kept``: the covered operator is held past ``lost_after`` (up to :data:`COVER_HOLD_S`);
    - ``reacquired``: the hidden operator is seen again, the same track;
    - ``lost``: the operator was out of sight for longer than ``lost_after``.
    """

    event: str
    track: int
    t: float

    def as_dict(self) -> dict[str, Any]:
        return {"event": self.event, "track": self.track}


class OperatorTracker:
    """Chooses and follows the operator; ``update`` once per frame.

    Options (keyword-only) are :class:`TrackerConfig`'s, and checked by it (a pydantic
    ValidationError, which is a ValueError); ``OperatorTracker(**config.model_dump())``
    builds one from a config. After each ``update``, ``events_`` holds what it decided
    (:class:`OperatorEvent`, usually none); :attr:`reported_events` is what the run's log
    and live view show (nothing unless ``events`` or ``handover`` is on, so that a default
    run's log stays as it was).
    """

    def __init__(
        self,
        *,
        min_joint_score: float = _DEFAULTS.min_joint_score,
        policy: str = _DEFAULTS.policy,
        lost_after: float = _DEFAULTS.lost_after,
        handover: str = _DEFAULTS.handover,
        handover_hold: float = _DEFAULTS.handover_hold,
        events: bool = _DEFAULTS.events,
        skip_appearance: bool = _DEFAULTS.skip_appearance,
    ) -> None:
        TrackerConfig(
            min_joint_score=min_joint_score,
            policy=policy,
            lost_after=lost_after,
            handover=handover,
            handover_hold=handover_hold,
            events=events,
            skip_appearance=skip_appearance,
        )
        self.min_joint_score = min_joint_score
        self.policy = policy
        self.lost_after = lost_after
        self.handover = handover
        self.handover_hold = handover_hold
        self.events = events
        self.skip_appearance = skip_appearance
        self._look = None if skip_appearance else OperatorLook(min_joint_score)
        #: The frame image :meth:`see` gave for the next update, and the one this update
        #: compares looks in (None: no image, the cue off, or one person in view).
        self._image: np.ndarray | None = None
        self._frame_image: np.ndarray | None = None
        self._gesture = handover_test(handover)
        self._hold: HandoverHold[Box] = HandoverHold(handover_hold, _same_place)
        self._next_id = 0  # never reset, so track ids stay unique for the tracker's life
        self._masks: dict[tuple[int, ...], np.ndarray] = {}
        self.events_: list[OperatorEvent] = []
        #: The other people in view lately (bystanders), each followed by its box alone.
        self._others: list[Track] = []
        self.reset()

    def reset(self) -> None:
        """Forget the operator; the next usable skeleton starts a new track."""
        self.track_id_: int | None = None
        self._track: Track | None = None
        self._others = []
        self._hold.reset()
        if self._look is not None:
            self._look.forget()

    @property
    def reported_events(self) -> list[OperatorEvent]:
        """The last update's events where the log and the live view show them (``events``
        or ``handover`` on), else none."""
        return self.events_ if self.events or self._gesture is not None else []

    def see(self, image: np.ndarray | None) -> None:
        """The image of the frame whose skeletons the next :meth:`update` gets (BGR), for
        the appearance cue; used by that update only, and read only with more than one
        person in view."""
        self._image = image

    def update(self, skeletons: Sequence[Skeleton], t: float) -> Skeleton | None:
        """The operator among ``skeletons`` at time ``t``, or None when not visible.

        The returned copy has low-score joints set to NaN and ``track_id`` set. None means
        nobody usable (at least 2 joints with x and y) is in view, the current operator is
        briefly out of sight and nobody matches them, or (with ``handover``) nobody has
        claimed the free robot yet.
        """
        self.events_ = []
        candidates: list[_Candidate] = []
        for skeleton in skeletons:
            box, low, body = usable_box(skeleton, self.min_joint_score)
            if box is not None and body is not None:
                candidates.append((skeleton, box, low, body))
        image, self._image = self._image, None
        # A covered operator is only held with somebody else seen (never in a one-person run).
        covered = self._track is not None and self._track.covered
        crowded = len(candidates) > 1 or bool(self._others) or covered
        self._frame_image = image if self._look is not None and crowded else None
        if self._frame_image is not None:
            assert self._look is not None
            self._look.new_frame()
        chosen = self._operator(candidates, t)
        others = [c[1] for c in candidates if c is not chosen]
        new = chosen is not None and any(e.event in ("chosen", "handover") for e in self.events_)
        if new and self._look is not None:
            self._look.forget()  # a new operator (with or without an image): a new look
        if self._frame_image is not None and chosen is not None:
            self._learn_look(chosen, others, t)
        self._follow_others(others, chosen[1] if new and chosen is not None else None, t)
        return None if chosen is None else self._follow(chosen, t)

    def _learn_look(self, chosen: _Candidate, others: list[Box], t: float) -> None:
        """The operator's look moved towards this frame's (see :class:`OperatorLook`)."""
        assert self._look is not None and self._frame_image is not None
        nearby = others + [other.predicted(t) for other in self._others]
        self._look.learn(self._frame_image, chosen[0], chosen[1], nearby)

    def _operator(self, candidates: list[_Candidate], t: float) -> _Candidate | None:
        """The operator's candidate this frame (None: not in view, or nobody yet), noting
        the events on the way."""
        track = self._track
        if track is not None and self.track_id_ is not None:
            match = self._match(candidates, track, t)
            if match is not None:
                if track.hidden:
                    self._event("reacquired", t)
                return match
            if t - track.last_seen <= self.lost_after:
                if not track.hidden:
                    track.hidden = True
                    self._event("hidden", t)
                self._note_cover(track, candidates, t)
                return None
            if track.covered and t - track.last_seen <= COVER_HOLD_S:
                if not track.held:
                    track.held = True
                    self._event("kept", t)
                return None
            logger.info("operator %s lost for more than %.2f s", self.track_id_, self.lost_after)
            self._event("lost", t)
            self._track = None
        if not candidates:
            self._hold.update(None, t)
            return None
        chosen = self._choose(candidates) if self._gesture is None else self._claim(candidates, t)
        if chosen is None:
            return None
        self.track_id_ = self._next_id
        self._next_id += 1
        how = "chosen" if self._gesture is None else "handover"
        logger.info(
            "new operator %d (%s, policy %s, %d candidates)",
            self.track_id_,
            how,
            self.policy,
            len(candidates),
        )
        self._event(how, t)
        return chosen

    def _note_cover(self, track: Track, candidates: list[_Candidate], t: float) -> None:
        """Whether somebody in view (none of ``candidates`` is the operator now) or a
        bystander followed lately covers :data:`COVER_PART` of the hidden operator's last
        box: covered by them, not walked away (event ``covered``, once)."""
        if track.covered:
            return
        boxes = [c[1] for c in candidates] + [other.predicted(t) for other in self._others]
        if any(_covers(box, track.box) >= COVER_PART for box in boxes):
            track.covered = True
            self._event("covered", t)

    def _event(self, name: str, t: float) -> None:
        assert self.track_id_ is not None
        self.events_.append(OperatorEvent(name, self.track_id_, t))

    def _claim(self, candidates: list[_Candidate], t: float) -> _Candidate | None:
        """The person who has now held the hand-over gesture for ``handover_hold`` seconds
        (the largest of those making it on a frame), else None."""
        assert self._gesture is not None
        gesture = self._gesture
        claiming = [c for c in candidates if gesture(c[0], self.min_joint_score)]
        claimant = max(claiming, key=lambda c: _area(c[1]), default=None)
        if self._hold.update(None if claimant is None else claimant[1], t):
            return claimant
        return None

    def _follow(self, candidate: _Candidate, t: float) -> Skeleton:
        skeleton, box, low, body = candidate
        if self._track is None:
            self._track = Track(box=box, body=body, last_seen=t)
        else:
            self._track.moved_to(box, body, t)
        points, world = skeleton.points, skeleton.world
        if low:
            # np.where, not a copy and a fancy-indexed assignment: half the time here.
            usable = self._usable_mask(len(points), low)
            points = np.where(usable, points, np.nan)
            if world is not None:
                world = np.where(usable, world, np.nan)
        return Skeleton(
            layout=skeleton.layout,
            points=points,
            scores=skeleton.scores,
            world=world,
            handedness=skeleton.handedness,
            track_id=self.track_id_,
            image_size=skeleton.image_size,
        )

    def _usable_mask(self, joints: int, low: list[int]) -> np.ndarray:
        """(joints, 1) True but at ``low``: kept per set of low joints, which changes little
        from frame to frame (building it is two numpy calls, cold after the estimator)."""
        key = (joints, *low)
        mask = self._masks.get(key)
        if mask is None:
            if len(self._masks) >= _MAX_MASKS:
                self._masks.clear()
            mask = np.ones((joints, 1), dtype=bool)
            mask[low] = False
            self._masks[key] = mask
        return mask

    def _match(self, candidates: list[_Candidate], track: Track, t: float) -> _Candidate | None:
        """The candidate in the operator's place: overlapping their last box or the one
        predicted from its velocity, else with a centre near either.

        With somebody else in view (now, or beside the operator lately), it must also have
        the operator's body and not continue a bystander's path better (see
        :meth:`_continues_bystander`). With one person in view and nobody beside them,
        that person is the operator, as ever: a single estimate whose proportions jump (a
        fast turn, a joint misplaced) must not stop the robot.

        A covered operator held past ``lost_after`` is matched as if somebody else were in
        view, and on video must look like the operator for certain (a look measured).
        """
        last = track.box
        reach = _MAX_CENTRE_SHIFT * max(math.hypot(last[2] - last[0], last[3] - last[1]), 0.05)
        others = len(candidates) > 1 or bool(self._others) or track.held
        if not others and candidates:
            # Alone in view: the first test alone decides, as before velocities (and fast:
            # this is every frame of a one-person run).
            box = candidates[0][1]
            if box_iou(box, last) > 0 or point_distance(box_centre(box), box_centre(last)) <= reach:
                return candidates[0]
        predicted = track.predicted(t)
        best: tuple[float, float, _Candidate] | None = None
        for candidate in candidates:
            box = candidate[1]
            overlap = max(box_iou(box, last), box_iou(box, predicted))
            distance = min(
                point_distance(box_centre(box), box_centre(last)),
                point_distance(box_centre(box), box_centre(predicted)),
            )
            if overlap <= 0 and distance > reach:
                continue
            if best is not None and (overlap, -distance) <= best[:2]:
                continue
            if others and self._continues_bystander(box, overlap, t) and not self._returns(candidate, track):
                continue  # the bystander who was beside the operator, now in their place
            if others and not track.body.matches(candidate[3], overlap):
                continue  # in the operator's place, but somebody else's size or shape
            if self._frame_image is not None and not self._look_matches(candidate[0], track.held):
                continue  # the operator's size, but somebody else's clothes
            best = (overlap, -distance, candidate)
        return None if best is None else best[2]

    def _returns(self, candidate: _Candidate, track: Track) -> bool:
        """Whether a candidate on a bystander's path is the hidden operator coming back all
        the same: on video, with their body and, measured, their look. MultiPose follows a
        person by their last region, which slides from a walker who passed in front of the
        operator back onto the operator: one box path, two people."""
        if not track.hidden or self._frame_image is None or self._look is None:
            return False
        return track.body.matches(candidate[3], 0.0) and self._look.like(self._frame_image, candidate[0])

    def _look_matches(self, skeleton: Skeleton, sure: bool) -> bool:
        assert self._look is not None and self._frame_image is not None
        return self._look.matches(self._frame_image, skeleton, sure=sure)

    def _continues_bystander(self, box: Box, overlap: float, t: float) -> bool:
        """Whether ``box`` overlaps a bystander's box of the last frame more than it
        overlaps the operator's predicted one (``overlap``): a person who walks in front of
        the operator was in view beside them the frame before."""
        return any(box_iou(box, other.predicted(t)) > overlap for other in self._others)

    def _follow_others(self, boxes: list[Box], operator: Box | None, t: float) -> None:
        """Follow the bystanders: each box continues the one it overlaps most (greedy, by
        the bystanders' predicted boxes), or starts one; a bystander unseen for longer than
        :data:`MAX_VELOCITY_GAP_S` is dropped, and so is the one the box of a new
        ``operator`` continues (a bystander who has just become the operator)."""
        if not boxes and not self._others:
            return
        free = [other for other in self._others if t - other.last_seen <= MAX_VELOCITY_GAP_S]
        if operator is not None and free:
            overlap, index = max((box_iou(operator, other.predicted(t)), i) for i, other in enumerate(free))
            if overlap > 0:
                free.pop(index)
        followed: list[Track] = []
        for box in boxes:
            scored = [(box_iou(box, other.predicted(t)), i) for i, other in enumerate(free)]
            overlap, index = max(scored, default=(0.0, -1))
            if overlap > 0:
                other = free.pop(index)
                other.moved_to(box, other.body, t)
            else:
                other = Track(box=box, body=Body(None, None, None, 0.0), last_seen=t)
            followed.append(other)
        self._others = followed + [other for other in free if other.last_seen < t]

    def _choose(self, candidates: list[_Candidate]) -> _Candidate:
        if self.policy == "largest":
            return max(candidates, key=lambda c: _area(c[1]))

        def off_centre(c: _Candidate) -> float:
            sx, sy = pixel_aspect(c[0])
            cx, cy = box_centre(c[1])
            return math.hypot(cx - sx / 2, cy - sy / 2)

        return min(candidates, key=off_centre)


def _area(box: Box) -> float:
    return (box[2] - box[0]) * (box[3] - box[1])


def _covers(box: Box, covered: Box) -> float:
    """The part of ``covered``'s area that ``box`` overlaps (0 to 1)."""
    w = min(box[2], covered[2]) - max(box[0], covered[0])
    h = min(box[3], covered[3]) - max(box[1], covered[1])
    area = _area(covered)
    return w * h / area if w > 0 and h > 0 and area > 0 else 0.0


def _same_place(previous: Box, box: Box) -> bool:
    """Whether two frames' boxes can be one person's (overlap, or a nearby centre): who
    holds the hand-over gesture from frame to frame."""
    reach = _MAX_CENTRE_SHIFT * max(math.hypot(previous[2] - previous[0], previous[3] - previous[1]), 0.05)
    return box_iou(previous, box) > 0 or point_distance(box_centre(previous), box_centre(box)) <= reach
