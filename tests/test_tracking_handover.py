"""The tracker's operator policy on stick figures: a crossing bystander, the hand-over
gesture and its hold, the events, and bad input (synthetic skeletons; the same on real
streams is tests/test_crossing.py)."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from wigwag.app import build_pipeline
from wigwag.errors import ConfigError
from wigwag.handover import MAX_GAP_S, HandoverHold, handover_test, raised_hand
from wigwag.robots.log import LogRobot
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.sources.base import SourceBase
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator
from wigwag.spec import PipelineSpec
from wigwag.tracking import OperatorTracker, TrackerConfig
from wigwag.types import Frame, Skeleton, Velocity

W, H = 640, 480


def _figure(x: float, y: float, neck: float, *, arm: str = "down", width: float = 1.6) -> Skeleton:
    """A person facing the camera, shoulders' midpoint at (x, y) px, nose ``neck`` px above
    it, shoulders ``width`` necks apart; ``arm``: the right arm down, up (raised) or out
    with the forearm up (marshalling's forearms-up signals)."""
    half = width * neck / 2
    named = {
        "nose": (x, y - neck),
        "left_eye": (x + 0.15 * neck, y - 1.15 * neck),
        "right_eye": (x - 0.15 * neck, y - 1.15 * neck),
        "left_ear": (x + 0.35 * neck, y - 1.05 * neck),
        "right_ear": (x - 0.35 * neck, y - 1.05 * neck),
        "left_shoulder": (x + half, y),
        "right_shoulder": (x - half, y),
        "left_elbow": (x + half, y + 1.2 * neck),
        "left_wrist": (x + half, y + 2.3 * neck),
        "left_hip": (x + 0.7 * half, y + 2.8 * neck),
        "right_hip": (x - 0.7 * half, y + 2.8 * neck),
    }
    elbow, wrist = {
        "down": ((x - half, y + 1.2 * neck), (x - half, y + 2.3 * neck)),
        "up": ((x - half - 0.2 * neck, y - 1.1 * neck), (x - half - 0.3 * neck, y - 2.2 * neck)),
        "forearm": ((x - half - 1.2 * neck, y), (x - half - 1.2 * neck, y - 1.4 * neck)),
    }[arm]
    named |= {"right_elbow": elbow, "right_wrist": wrist}
    points = np.full((len(MP_POSE33), 3), np.nan)
    scores = np.zeros(len(MP_POSE33))
    for joint, (px, py) in named.items():
        points[MP_POSE33.index(joint)] = (px / W, py / H, 0.0)
        scores[MP_POSE33.index(joint)] = 0.9
    return Skeleton(layout=MP_POSE33, points=points, scores=scores, image_size=(W, H))


# --- The gesture and its hold -----------------------------------------------------------


def test_a_raised_arm_is_a_raised_hand_and_an_arm_down_or_a_forearm_up_is_not() -> None:
    assert raised_hand(_figure(320, 300, 50, arm="up"))
    assert not raised_hand(_figure(320, 300, 50, arm="down"))
    assert not raised_hand(_figure(320, 300, 50, arm="forearm"))  # marshalling's, not a claim


def test_a_raised_hand_needs_trusted_joints() -> None:
    raised = _figure(320, 300, 50, arm="up")
    for joint in ("right_wrist", "right_elbow", "nose"):
        low = raised.scores.copy()
        low[MP_POSE33.index(joint)] = 0.1
        assert not raised_hand(Skeleton(MP_POSE33, raised.points, low, image_size=(W, H))), joint
    nan = raised.points.copy()
    nan[MP_POSE33.index("right_wrist")] = np.nan
    assert not raised_hand(Skeleton(MP_POSE33, nan, raised.scores, image_size=(W, H)))
    assert not raised_hand(Skeleton(MP_POSE33, np.full((33, 3), np.nan), np.full(33, np.nan)))
    hand = Skeleton(MP_HAND21, np.zeros((21, 3)), np.ones(21))
    assert not raised_hand(hand)


def test_the_hold_claims_once_held_for_its_time_and_not_before() -> None:
    hold = HandoverHold(1.0, lambda a, b: a == b)
    claims = [hold.update("anna", i / 10) for i in range(15)]
    assert claims.index(True) == 10 and claims.count(True) == 1


def test_the_hold_starts_again_after_a_gap_or_for_another_person() -> None:
    hold = HandoverHold(1.0, lambda a, b: a == b)
    assert not any(hold.update("anna", i / 10) for i in range(8))
    assert not hold.update(None, 0.8) and not hold.update(None, 0.8 + MAX_GAP_S + 0.05)
    assert not any(hold.update("anna", 1.1 + i / 10) for i in range(9))  # counted from 1.1
    assert hold.update("anna", 2.1)
    hold.reset()
    assert not any(hold.update("anna", i / 10) for i in range(6))
    assert not any(hold.update("ben", 0.6 + i / 10) for i in range(10))  # ben from 0.6
    assert hold.update("ben", 1.6)


def test_a_short_gap_does_not_restart_the_hold() -> None:
    hold = HandoverHold(1.0, lambda a, b: a == b)
    answers = [hold.update(None if i == 4 else "anna", i / 10) for i in range(11)]
    assert answers[-1] is True  # a frame missed (seen again 0.2 s after), held from 0


def test_bad_hand_over_options_are_clear_errors() -> None:
    with pytest.raises(ValueError, match="unknown hand-over gesture 'wave'; known: off, raised_hand"):
        handover_test("wave")
    with pytest.raises(ValueError, match="more than 0 s"):
        HandoverHold(0.0, lambda a, b: True)
    with pytest.raises(ValidationError, match="unknown hand-over gesture"):
        TrackerConfig(handover="wave")
    with pytest.raises(ValidationError):
        TrackerConfig(handover_hold=-1.0)
    with pytest.raises(ConfigError, match=r"tracker\.handover: unknown hand-over gesture 'raised'"):
        PipelineSpec().replace(tracker_handover="raised")


# --- The tracker ------------------------------------------------------------------------


def _events(tracker: OperatorTracker) -> list[str]:
    return [f"{e.event} {e.track}" for e in tracker.events_]


def test_a_bigger_bystander_crossing_in_front_is_never_taken_for_the_operator() -> None:
    tracker = OperatorTracker()
    operator = _figure(320, 260, 40)
    seen: list[str] = []
    for i in range(40):
        t = i / 25
        x = -100 + 25 * i  # the bystander, 1.6x as big, walks across at 625 px/s
        bystander = _figure(x, 280, 64)
        hidden = abs(x - 320) < 40  # their shoulders cover the operator's
        people = [bystander] if hidden else [operator, bystander] if i else [operator]
        got = tracker.update(people, t)
        seen += _events(tracker)
        if hidden:
            assert got is None, t
        else:
            assert got is not None and got.track_id == 0 and got.points[0, 0] == operator.points[0, 0], t
    assert seen == ["chosen 0", "hidden 0", "covered 0", "reacquired 0"]


def test_one_person_in_view_stays_the_operator_however_their_proportions_jump() -> None:
    # Nobody else in view: the size and shape checks are off, as before them (a single
    # estimate whose shoulders jump must not stop the robot).
    tracker = OperatorTracker()
    for i, width in enumerate([1.6, 0.5, 2.4, 1.6]):
        got = tracker.update([_figure(320, 260, 40, width=width)], i / 25)
        assert got is not None and got.track_id == 0


def test_with_a_hand_over_gesture_nobody_is_operator_until_one_holds_it() -> None:
    tracker = OperatorTracker(handover="raised_hand", handover_hold=1.0)
    still, asking = _figure(160, 260, 60), _figure(480, 260, 40, arm="up")
    answers = [tracker.update([still, asking], i / 25) for i in range(30)]
    assert all(a is None for a in answers[:25])  # the bigger person never asked
    claimed = answers[25]
    assert claimed is not None and claimed.points[0, 0] == asking.points[0, 0]
    assert [e.as_dict() for e in tracker.reported_events] == []  # the frame after
    tracker = OperatorTracker(handover="raised_hand")
    for i in range(26):
        tracker.update([still, asking], i / 25)
    assert [e.as_dict() for e in tracker.reported_events] == [{"event": "handover", "track": 0}]


def test_a_bystanders_hand_over_gesture_does_not_take_a_present_operators_robot() -> None:
    tracker = OperatorTracker(handover="raised_hand", handover_hold=0.2)
    operator, bystander = _figure(160, 260, 40, arm="up"), _figure(480, 260, 40)
    for i in range(10):
        tracker.update([operator], i / 25)
    assert tracker.track_id_ == 0
    raising = _figure(480, 260, 40, arm="up")
    lowered = _figure(160, 260, 40)
    for i in range(10, 60):
        got = tracker.update([lowered, raising if i > 20 else bystander], i / 25)
        assert got is not None and got.track_id == 0 and got.points[0, 0] == lowered.points[0, 0]


def test_the_events_are_reported_only_when_asked_for() -> None:
    default, asked = OperatorTracker(), OperatorTracker(events=True)
    for tracker in (default, asked):
        tracker.update([_figure(320, 260, 40)], 0.0)
        assert _events(tracker) == ["chosen 0"]
    assert default.reported_events == [] and [e.as_dict() for e in asked.reported_events] == [
        {"event": "chosen", "track": 0}
    ]


def test_bad_skeletons_with_a_hand_over_gesture_give_nobody() -> None:
    tracker = OperatorTracker(handover="raised_hand", handover_hold=0.1)
    nan = Skeleton(MP_POSE33, np.full((33, 3), np.nan), np.full(33, np.nan), image_size=(W, H))
    low = Skeleton(MP_POSE33, _figure(320, 260, 40, arm="up").points, np.full(33, 0.05), image_size=(W, H))
    for i in range(20):
        assert tracker.update([nan, low], i / 25) is None
    assert tracker.events_ == []


def test_somebody_of_another_size_in_the_operators_place_is_not_them() -> None:
    # The operator steps out of view as a stranger 1.6x their size steps into their place
    # (seen the first time: no path of theirs to follow), with a third person in view.
    tracker = OperatorTracker()
    operator, third = _figure(320, 260, 40), _figure(560, 260, 30)
    for i in range(5):
        assert tracker.update([operator, third], i / 25) is not None
    stranger = _figure(322, 262, 64)
    assert tracker.update([stranger, third], 5 / 25) is None
    same_size = _figure(324, 262, 41)  # the operator, back a little to the right
    got = tracker.update([same_size, third], 6 / 25)
    assert got is not None and got.track_id == 0


class _TwoPeople(SourceBase):
    """The synthetic operator at rest, and beside them (from 1 s, 1.5x their size, partly
    in front) a synthetic bystander signalling marshalling's ``forward``; ``who`` says
    which of the two are in the frames."""

    name, fps, keypoints = "two people", 15.0, True

    def __init__(self, who: tuple[str, ...]) -> None:
        self.operator = SyntheticOperator([ScriptStep("rest", 5.0)], fps=15.0, dropout=0.0)
        self.bystander = SyntheticOperator([ScriptStep("forward", 5.0)], fps=15.0, dropout=0.0, seed=1)
        self.who = who

    def read(self) -> Frame | None:
        mine, theirs = self.operator.read(), self.bystander.read()
        if mine is None or theirs is None:
            return None
        people = []
        if "operator" in self.who:
            people += list(mine.skeletons or ())
        if "bystander" in self.who and theirs.t >= 1.0:
            for skeleton in theirs.skeletons or ():
                points = skeleton.points.copy()
                points[:, :2] = (points[:, :2] - 0.5) * 1.5 + (0.75, 0.55)  # nearer, to the right
                people.append(Skeleton(MP_POSE33, points, skeleton.scores, image_size=(W, H)))
        return Frame(t=mine.t, index=mine.index, skeletons=tuple(people), source=self.name)


def _velocities(who: tuple[str, ...]) -> int:
    robot = LogRobot()
    build_pipeline(_TwoPeople(who), gestures="marshalling", robot=robot).run()
    return sum(isinstance(command, Velocity) for _, command in robot.commands)


def test_a_bystanders_forward_signal_beside_the_operator_sends_no_command() -> None:
    assert _velocities(("bystander",)) > 0  # alone, the bystander's signal drives the robot
    assert _velocities(("operator", "bystander")) == 0  # beside the operator, nothing
