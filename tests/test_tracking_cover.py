"""The tracker holds an operator covered by somebody standing in front of them for longer
than ``lost_after`` (up to ``COVER_HOLD_S``), and gives the role back only to a skeleton
with the operator's build in their place (synthetic stick figures; the same on real
streams and composited real video is tests/test_crossing.py and test_crossing_video.py)."""

from __future__ import annotations

from collections.abc import Callable

from tests.test_tracking_handover import _figure
from wigwag.tracking import COVER_HOLD_S, OperatorTracker
from wigwag.types import Skeleton

FPS = 25


def _events(tracker: OperatorTracker) -> list[str]:
    return [f"{e.event} {e.track}" for e in tracker.events_]


def _stand_in_front(
    for_s: float, *, back: Callable[[], Skeleton] | None = None, leaves: bool = False, arm: str = "down"
) -> list[list[Skeleton]]:
    """The operator (shoulders at 320, 260 px); a bystander 1.6x their size walks from the
    left (x 100, from the second frame) into their place in 0.4 s, stands there (covering them) for ``for_s``
    seconds, then walks off to the right (x 560) in 0.4 s and stays. Where the bystander's
    shoulders are within 40 px of the operator's, the operator is unseen. ``back``: who
    stands in the operator's place after the bystander has gone (default the operator);
    ``leaves``: the bystander is out of view once they step off, and nobody is in view for
    the next 0.4 s (then ``back`` alone); ``arm``: the bystander's right arm while they
    stand in front (``up``: the hand-over gesture)."""
    operator = _figure(320, 260, 40)
    frames: list[list[Skeleton]] = []
    steps_in, stand = int(0.4 * FPS), int(for_s * FPS)
    for i in range(10 + steps_in + stand + steps_in + 25):
        if i < 10:
            x = 100.0
        elif i < 10 + steps_in:
            x = 100 + 220 * (i - 10 + 1) / steps_in
        elif i < 10 + steps_in + stand:
            x = 320
        else:
            x = min(560.0, 320 + 240 * (i - 10 - steps_in - stand + 1) / steps_in)
        standing = 10 + steps_in <= i < 10 + steps_in + stand
        bystander = _figure(x, 280, 64, arm=arm if standing else "down")
        if i == 0:
            frames.append([operator])  # alone at first: the policy (largest) chooses them
        elif abs(x - 320) < 40:
            frames.append([bystander])
        else:
            gone = i >= 10 + steps_in + stand
            person = back() if gone and back is not None else operator
            if gone and leaves:
                frames.append([person] if i >= 10 + steps_in + stand + 10 else [])
            else:
                frames.append([bystander, person])
    return frames


def _run(frames: list[list[Skeleton]], **options: object) -> tuple[list[int | None], list[str]]:
    tracker = OperatorTracker(**options)  # type: ignore[arg-type]
    tracks: list[int | None] = []
    events: list[str] = []
    for i, people in enumerate(frames):
        got = tracker.update(people, i / FPS)
        tracks.append(None if got is None else got.track_id)
        events += _events(tracker)
        if got is not None and got.track_id == 0:
            assert got.points[0, 0] == people[-1].points[0, 0], i  # the operator, not the bystander
    return tracks, events


def test_an_operator_covered_for_longer_than_lost_after_keeps_their_track() -> None:
    frames = _stand_in_front(1.6)  # unseen for about 1.9 s: lost_after is 0.5
    tracks, events = _run(frames)
    unseen = [i for i, people in enumerate(frames) if i and len(people) == 1]
    assert len(unseen) / FPS > 1.5
    assert all(tracks[i] is None for i in unseen)
    assert all(tracks[i] == 0 for i in range(len(frames)) if i not in unseen)
    assert events == ["chosen 0", "hidden 0", "covered 0", "kept 0", "reacquired 0"]


def test_a_cover_longer_than_the_hold_loses_the_operator() -> None:
    frames = _stand_in_front(COVER_HOLD_S + 0.5)
    tracks, events = _run(frames)
    assert events[:5] == ["chosen 0", "hidden 0", "covered 0", "kept 0", "lost 0"]
    # The policy (largest) then chooses; the bystander, in view, is the largest.
    assert events[5] == "chosen 1" and 0 not in tracks[-20:]


def test_an_operator_who_walks_away_uncovered_is_lost_after_lost_after_as_before() -> None:
    operator, bystander = _figure(320, 260, 40), _figure(100, 280, 64)
    tracker = OperatorTracker()
    events: list[str] = []
    for i in range(60):
        people = [bystander] if i >= 20 else [operator, bystander] if i else [operator]  # leaves at 0.8 s
        tracker.update(people, i / FPS)
        events += _events(tracker)
        if "lost 0" in events:
            assert i == 32  # last seen at 0.76 s, lost on the first frame 0.5 s later (1.28 s)
            break
    assert events[:3] == ["chosen 0", "hidden 0", "lost 0"]


def test_a_held_operator_is_given_back_only_to_a_skeleton_of_their_build() -> None:
    # After a long cover, a narrower person (shoulders 1.0 necks apart, not 1.6) stands in
    # the operator's place, with the bystander walking off, or alone 0.4 s after they are
    # gone (nobody else in view: the tracker would otherwise skip the body checks).
    narrower = lambda: _figure(320, 260, 40, width=1.0)  # noqa: E731
    for leaves in (False, True):
        tracks, events = _run(_stand_in_front(1.2, back=narrower, leaves=leaves))
        assert "reacquired 0" not in events and all(t is None for t in tracks[10 + 10 + 1 :]), leaves
        assert events[:4] == ["chosen 0", "hidden 0", "covered 0", "kept 0"], leaves
    # The operator, alone once the bystander has gone, is given back their track.
    tracks, events = _run(_stand_in_front(1.2, leaves=True))
    assert events == ["chosen 0", "hidden 0", "covered 0", "kept 0", "reacquired 0"] and tracks[-1] == 0


def test_with_a_hand_over_gesture_the_covering_bystanders_raised_hand_claims_nothing() -> None:
    # The operator claims the robot with a raised hand held for 1.0 s, lowers it; then the
    # bystander stands in front of them for 1.6 s with their own hand raised.
    claim = [[_figure(320, 260, 40, arm="up")] for _ in range(30)]
    cover = _stand_in_front(1.6, arm="up")[1:]
    tracks, events = _run(claim + cover, handover="raised_hand")
    assert events == ["handover 0", "hidden 0", "covered 0", "kept 0", "reacquired 0"], events
    assert set(tracks) == {None, 0} and tracks[-1] == 0
