from __future__ import annotations

import numpy as np
import pytest

from wigwag.skeletons import MP_POSE33
from wigwag.tracking import OperatorTracker
from wigwag.types import Skeleton

_J = len(MP_POSE33)


def _person(cx: float, cy: float, size: float, score: float = 0.9) -> Skeleton:
    """A person as a grid of joints filling a ``size`` x ``size`` box centred at (cx, cy)."""
    grid = np.linspace(-size / 2, size / 2, _J)
    points = np.stack([cx + grid, cy + grid[::-1] * 0.5, np.zeros(_J)], axis=1)
    return Skeleton(layout=MP_POSE33, points=points, scores=np.full(_J, score), image_size=(640, 480))


def test_the_largest_person_becomes_the_operator() -> None:
    tracker = OperatorTracker()
    operator = tracker.update([_person(0.2, 0.5, 0.1), _person(0.7, 0.5, 0.3)], t=0.0)
    assert operator is not None and operator.track_id == 0
    assert operator.joint("nose")[0] == pytest.approx(0.7 - 0.15)


def test_the_central_policy_picks_the_person_nearest_the_image_centre() -> None:
    tracker = OperatorTracker(policy="central")
    operator = tracker.update([_person(0.52, 0.5, 0.1), _person(0.85, 0.5, 0.3)], t=0.0)
    assert operator is not None and operator.joint("nose")[0] == pytest.approx(0.52 - 0.05)


def test_the_operator_stays_while_a_newcomer_grows_larger() -> None:
    tracker = OperatorTracker()
    for i in range(30):
        t = i / 30
        operator_x = 0.3 + 0.005 * i  # the operator (size 0.2) drifts right
        newcomer = _person(0.75, 0.5, 0.1 + 0.3 * t)  # ends 2x the operator's size
        operator = tracker.update([newcomer, _person(operator_x, 0.5, 0.2)], t)
        assert operator is not None and operator.track_id == 0
        assert operator.joint("nose")[0] == pytest.approx(operator_x - 0.1)


def test_a_briefly_hidden_operator_is_kept_and_not_replaced() -> None:
    tracker = OperatorTracker(lost_after=0.5)
    first = tracker.update([_person(0.3, 0.5, 0.2)], t=0.0)
    assert tracker.update([_person(0.8, 0.5, 0.4)], t=0.2) is None  # only a stranger in view
    again = tracker.update([_person(0.31, 0.5, 0.2), _person(0.8, 0.5, 0.4)], t=0.4)
    assert first is not None and again is not None and again.track_id == first.track_id


def test_an_operator_lost_for_longer_than_lost_after_is_replaced_with_a_new_id() -> None:
    tracker = OperatorTracker(lost_after=0.5)
    first = tracker.update([_person(0.3, 0.5, 0.2)], t=0.0)
    assert tracker.update([], t=0.3) is None
    assert tracker.update([_person(0.8, 0.5, 0.2)], t=0.4) is None
    new = tracker.update([_person(0.8, 0.5, 0.2)], t=0.6)
    assert first is not None and first.track_id == 0
    assert new is not None and new.track_id == 1
    # The old operator coming back does not take over from the new one.
    back = tracker.update([_person(0.3, 0.5, 0.3), _person(0.8, 0.5, 0.2)], t=0.7)
    assert back is not None and back.track_id == 1 and back.joint("nose")[0] == pytest.approx(0.7)


def test_reset_starts_a_new_track() -> None:
    tracker = OperatorTracker()
    tracker.update([_person(0.3, 0.5, 0.2)], t=0.0)
    tracker.reset()
    operator = tracker.update([_person(0.3, 0.5, 0.2)], t=0.1)
    assert operator is not None and operator.track_id == 1


def test_joints_below_min_joint_score_become_nan_in_a_copy() -> None:
    person = _person(0.5, 0.5, 0.3)
    person.scores[:10] = 0.1
    person.scores[10] = np.nan
    operator = OperatorTracker(min_joint_score=0.3).update([person], t=0.0)
    assert operator is not None
    assert np.isnan(operator.points[:11]).all()
    assert not np.isnan(operator.points[11:]).any()
    assert not np.isnan(person.points).any()  # the input is untouched


def test_each_frame_gets_its_own_low_joints_masked_as_they_come_and_go() -> None:
    tracker = OperatorTracker(min_joint_score=0.3)
    rng = np.random.default_rng(0)
    # More sets of low joints than the tracker keeps masks for, some of them again.
    sets = [sorted(rng.choice(_J, size=int(rng.integers(1, 8)), replace=False).tolist()) for _ in range(90)]
    for frame, low in enumerate(sets + sets[:10]):
        person = _person(0.5, 0.5, 0.3)
        person.scores[low] = 0.1
        world = np.arange(_J * 3, dtype=float).reshape(_J, 3)
        person = Skeleton(
            layout=MP_POSE33, points=person.points, scores=person.scores, world=world, image_size=(640, 480)
        )
        operator = tracker.update([person], t=frame / 30)
        assert operator is not None and operator.world is not None
        masked = np.isnan(operator.points).all(axis=1)
        assert np.flatnonzero(masked).tolist() == low
        assert np.flatnonzero(np.isnan(operator.world).all(axis=1)).tolist() == low
        kept = ~masked
        assert np.array_equal(operator.points[kept], person.points[kept])
        assert np.array_equal(operator.world[kept], world[kept])


def test_an_all_nan_skeleton_gives_none() -> None:
    person = _person(0.5, 0.5, 0.3)
    nan = Skeleton(layout=MP_POSE33, points=np.full((_J, 3), np.nan), scores=person.scores)
    assert OperatorTracker().update([nan], t=0.0) is None


def test_a_skeleton_with_a_single_valid_joint_is_not_usable() -> None:
    person = _person(0.5, 0.5, 0.3)
    person.points[1:] = np.nan
    tracker = OperatorTracker()
    assert tracker.update([person], t=0.0) is None
    assert tracker.update([person, _person(0.2, 0.5, 0.1)], t=0.1) is not None


def test_low_scores_everywhere_give_none() -> None:
    assert OperatorTracker().update([_person(0.5, 0.5, 0.3, score=0.1)], t=0.0) is None


def test_an_unknown_policy_is_rejected() -> None:
    with pytest.raises(ValueError, match="nearest"):
        OperatorTracker(policy="nearest")
