"""The operator among bystanders, on real skeletons composited into one scene.

Every skeleton here is real: MediaPipe Pose (the wheel's model) on ``thumbs_up.mp4`` (the
operator, 25 fps) and on ``street_multi_person.avi`` (a walker: one-person Pose picks one
of the people walking; 50 fps, every 2nd frame taken), and rows of the real BODY_25 pose
dataset (a raised right arm, a standing person, the marshalling ``forward`` signal). The
*scenes* are synthetic compositions of those real streams: each skeleton is scaled and
moved to where the scene puts that person (a bystander nearer the camera is bigger), and
the operator's skeleton is dropped on the frames where a bystander covers most of their box
(occluded: no estimator would see them). Positions and sizes are in pixels of the
1280x720 frame both videos share.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag import tracking
from wigwag.app import build_pipeline
from wigwag.bodies import usable_box
from wigwag.handover import raised_hand
from wigwag.robots.log import LogRobot
from wigwag.skeletons import BODY25, MP_POSE33, convert
from wigwag.sources.base import SourceBase
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.tracking import OperatorTracker
from wigwag.types import Frame, Skeleton, Velocity

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

W, H = 1280, 720
FPS = 25.0
VIDEOS = SHARED_DATA / "media" / "videos"
BODY_POSES = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
#: The operator of thumbs_up.mp4 fills the frame (shoulders 550 px apart); the scenes
#: shrink them to 0.6 about this point, as if they stood further back, so that a bystander
#: nearer the camera still fits in the frame.
OPERATOR_SCALE, OPERATOR_ANCHOR = 0.6, np.array([W / 2, H / 3])


def _pose_stream(path: Path, every: int) -> list[Skeleton | None]:
    from wigwag.estimators.base import create_estimator
    from wigwag.sources.base import open_source

    estimator = create_estimator("pose")
    stream: list[Skeleton | None] = []
    try:
        with open_source(str(path)) as frames:
            for frame in frames:
                found = estimator.estimate(frame)
                if frame.index % every == 0:
                    stream.append(found[0] if found else None)
    finally:
        estimator.close()
    return stream


@pytest.fixture(scope="session")
def pose_streams() -> dict[str, list[Skeleton | None]]:
    """MediaPipe Pose on the two real videos, once per test session (a few seconds)."""
    paths = {"operator": VIDEOS / "thumbs_up.mp4", "walker": VIDEOS / "street_multi_person.avi"}
    for path in paths.values():
        if not path.is_file():
            pytest.skip(f"real video not found at {path} (tests read ../shared/data beside the repository)")
    return {"operator": _pose_stream(paths["operator"], 1), "walker": _pose_stream(paths["walker"], 2)}


@pytest.fixture(scope="session")
def body_poses() -> dict[str, list[Skeleton]]:
    """Rows of the real BODY_25 dataset by label, as 33-point skeletons (BODY_25's joints
    by name, :func:`wigwag.skeletons.convert`; y points down, the dataset's own scale)."""
    if not BODY_POSES.is_file():
        pytest.skip(f"real data not found at {BODY_POSES}")
    data = read_body_pose_csv(BODY_POSES)
    poses: dict[str, list[Skeleton]] = {}
    for label in ("Stand_RightArmRaised", "Stand", "Traffic_AllStop"):
        skeletons = []
        for xy in data.points[data.labels == label][:200]:
            if np.isnan(xy[[BODY25.index(j) for j in ("nose", "left_shoulder", "right_shoulder")]]).any():
                continue  # a row without a head and shoulders has no size to scale it by
            points = np.concatenate([xy, np.zeros((len(BODY25), 1))], axis=1)
            scores = np.where(np.isnan(xy).any(axis=1), 0.0, 1.0)
            # The dataset's x and y share one unit: an image of 1 x 1 keeps its proportions.
            body = Skeleton(layout=BODY25, points=points, scores=scores, image_size=(1, 1))
            skeletons.append(convert(body, MP_POSE33))
        poses[label] = skeletons
    return poses


# --- Composition -------------------------------------------------------------------------


def _pixels(skeleton: Skeleton) -> np.ndarray:
    return skeleton.points[:, :2] * skeleton.pixel_scale()


def _shoulders(skeleton: Skeleton) -> np.ndarray:
    xy = _pixels(skeleton)
    return np.asarray((xy[MP_POSE33.index("left_shoulder")] + xy[MP_POSE33.index("right_shoulder")]) / 2)


def _neck(skeleton: Skeleton) -> float:
    """Nose to the shoulders' midpoint: a person's size that turning does not change."""
    return float(np.linalg.norm(_pixels(skeleton)[MP_POSE33.index("nose")] - _shoulders(skeleton)))


def _place(skeleton: Skeleton, anchor: np.ndarray, target: np.ndarray, scale: float) -> Skeleton:
    """``skeleton`` scaled by ``scale`` about its point ``anchor``, which lands on
    ``target`` (pixels), in a 1280x720 frame; joints that leave the frame are missing."""
    moved = target + scale * (_pixels(skeleton) - anchor)
    points = skeleton.points.astype(float, copy=True)
    scores = skeleton.scores.astype(float, copy=True)
    points[:, :2] = moved / (W, H)
    outside = ~((moved >= 0) & (moved <= (W, H))).all(axis=1)
    points[outside] = np.nan
    scores[outside] = 0.0
    return Skeleton(layout=MP_POSE33, points=points, scores=scores, image_size=(W, H))


def _person_at(skeleton: Skeleton, shoulders: Sequence[float], neck: float) -> Skeleton:
    """``skeleton`` with its shoulders' midpoint at ``shoulders`` and a neck ``neck`` px long."""
    return _place(skeleton, _shoulders(skeleton), np.asarray(shoulders, dtype=float), neck / _neck(skeleton))


def _operators(
    pose_streams: dict[str, list[Skeleton | None]], scale: float = OPERATOR_SCALE
) -> list[Skeleton | None]:
    return [
        None if s is None else _place(s, OPERATOR_ANCHOR, OPERATOR_ANCHOR, scale)
        for s in pose_streams["operator"]
    ]


def _box(skeleton: Skeleton) -> tuple[float, float, float, float] | None:
    return usable_box(skeleton, 0.3)[0]


def _covered(operator: Skeleton, bystander: Skeleton) -> float:
    """How much of the operator's usable box the bystander's covers (0 to 1)."""
    a, b = _box(operator), _box(bystander)
    if a is None or b is None:
        return 0.0
    w, h = min(a[2], b[2]) - max(a[0], b[0]), min(a[3], b[3]) - max(a[1], b[1])
    return 0.0 if w <= 0 or h <= 0 else w * h / ((a[2] - a[0]) * (a[3] - a[1]))


@dataclass(frozen=True)
class SceneFrame:
    t: float
    people: dict[str, Skeleton]  # by who they are: "operator", "walker", "bystander"
    hidden: bool = False  # the operator is in the scene but covered: their skeleton dropped


def _crossing(
    operators: list[Skeleton | None],
    crosser: Sequence[Skeleton],
    *,
    size: float,
    start: int = 60,
    frames: int = 40,
    name: str = "walker",
    path: tuple[float, float] = (-0.4, 1.4),
) -> list[SceneFrame]:
    """The operator's stream, with ``crosser`` (one skeleton a frame) walking in front of
    them from ``path[0]`` to ``path[1]`` of the frame's width (beyond the left edge to
    beyond the right one) over ``frames`` frames from ``start``, ``size`` times the
    operator's size (their neck), shoulders half a neck below the operator's; the operator
    dropped where the crosser covers half their box."""
    known = [s for s in operators if s is not None]
    neck = float(np.median([_neck(s) for s in known]))
    shoulder_y = float(np.median([_shoulders(s)[1] for s in known]))
    scene = []
    for index, operator in enumerate(operators):
        people: dict[str, Skeleton] = {}
        step = index - start
        if 0 <= step < frames:
            x = W * (path[0] + (path[1] - path[0]) * step / (frames - 1))
            people[name] = _person_at(crosser[step % len(crosser)], (x, shoulder_y + 0.5 * neck), size * neck)
        hidden = operator is not None and name in people and _covered(operator, people[name]) >= 0.5
        if operator is not None and not hidden:
            people["operator"] = operator
        scene.append(SceneFrame(index / FPS, people, hidden))
    return scene


def _who(got: Skeleton | None, frame: SceneFrame) -> str | None:
    """Which of the scene's people the tracker answered (its copy masks low joints)."""
    if got is None:
        return None
    for name, person in frame.people.items():
        present = ~np.isnan(got.points[:, 0])
        if present.any() and np.array_equal(got.points[present, :2], person.points[present, :2]):
            return name
    raise AssertionError(f"t={frame.t}: the tracker answered nobody in the scene")


def _track(
    scene: Sequence[SceneFrame], **options: object
) -> Iterator[tuple[SceneFrame, Skeleton | None, list[str]]]:
    tracker = OperatorTracker(**options)  # type: ignore[arg-type]
    for frame in scene:
        got = tracker.update(list(frame.people.values()), frame.t)
        yield frame, got, [f"{e.event} {e.track}" for e in tracker.events_]


# --- The crossing ------------------------------------------------------------------------


@pytest.mark.parametrize("size", [1.2, 1.4, 1.6, 2.0])
def test_the_operator_is_kept_in_every_frame_a_real_walker_crosses_in_front(
    pose_streams: dict[str, list[Skeleton | None]], size: float
) -> None:
    walker = [s for s in pose_streams["walker"] if s is not None]
    scene = _crossing(_operators(pose_streams), walker, size=size)
    hidden = sum(frame.hidden for frame in scene)
    overlapping = sum(
        "operator" in f.people
        and "walker" in f.people
        and _covered(f.people["operator"], f.people["walker"]) > 0
        for f in scene
    )
    assert 3 <= hidden <= 11 and overlapping >= 6, (hidden, overlapping)  # the walker covers the operator
    events: list[str] = []
    for frame, got, happened in _track(scene):
        events += happened
        if frame.hidden:
            assert got is None, f"t={frame.t}: the walker was taken for the hidden operator"
        else:
            assert _who(got, frame) == "operator" and got is not None and got.track_id == 0, frame.t
    # Hidden, covered (the walker's box over theirs) and seen again (more than once where
    # the walker's box flickers), never lost.
    assert events[0] == "chosen 0" and events[-1] == "reacquired 0", events
    assert set(events[1:]) == {"hidden 0", "covered 0", "reacquired 0"}, events


def test_a_walker_who_hides_the_operator_for_longer_than_lost_after_is_not_given_their_robot(
    pose_streams: dict[str, list[Skeleton | None]], monkeypatch: pytest.MonkeyPatch
) -> None:
    # 2.5x the operator's size: hidden for 14 frames (0.56 s), longer than lost_after (0.5).
    walker = [s for s in pose_streams["walker"] if s is not None]
    scene = _crossing(_operators(pose_streams), walker, size=2.5)
    assert sum(frame.hidden for frame in scene) * (1 / FPS) > 0.5
    # Covered by the walker, the operator is held past lost_after (tracking.COVER_HOLD_S)
    # and given back their track when they are seen again with their build.
    answers = [(_who(got, frame), frame.hidden, happened) for frame, got, happened in _track(scene)]
    assert all(who == (None if hidden else "operator") for who, hidden, _ in answers)
    events = [e for _, _, happened in answers for e in happened]
    assert events == ["chosen 0", "hidden 0", "covered 0", "kept 0", "reacquired 0"], events
    # Without the hold (as before it), the operator is lost and the policy (no hand-over
    # gesture set) gives the robot to the largest person in view: the walker.
    monkeypatch.setattr(tracking, "COVER_HOLD_S", 0.0)
    answers = [(_who(got, frame), frame.hidden, happened) for frame, got, happened in _track(scene)]
    events = [e for _, _, happened in answers for e in happened]
    assert events[:4] == ["chosen 0", "hidden 0", "covered 0", "lost 0"] and "chosen 1" in events
    assert "walker" in {who for who, _, _ in answers}


# --- A bystander's gestures ------------------------------------------------------------


class Scene(SourceBase):
    """A scene as a source of frames that carry their skeletons (no image)."""

    name, fps, keypoints = "scene", FPS, True

    def __init__(self, scene: Sequence[SceneFrame], who: Sequence[str] = ("operator", "walker", "bystander")):
        self.scene, self.who, self.index = scene, who, 0

    def read(self) -> Frame | None:
        if self.index >= len(self.scene):
            return None
        frame = self.scene[self.index]
        people = tuple(person for name, person in frame.people.items() if name in self.who)
        self.index += 1
        return Frame(t=frame.t, index=self.index - 1, skeletons=people, source=self.name)


def _velocities(scene: Scene, **fields: object) -> int:
    robot = LogRobot()
    build_pipeline(scene, gestures="marshalling", robot=robot, **fields).run()
    return sum(isinstance(command, Velocity) for _, command in robot.commands)


def _signalling_bystander(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]], *, crossing: bool
) -> list[SceneFrame]:
    """The operator, and a bystander making marshalling's ``forward`` (real Traffic_AllStop
    rows): crossing in front of them at 1.6x their size from 1.2 s to 3.6 s (hiding them
    for 0.76 s: arms out, the bystander is wide), or standing beside them (partly in
    front) at 1.3x from 1.2 s on."""
    signal = body_poses["Traffic_AllStop"]
    operators = _operators(pose_streams, 0.4)  # further back: room for the bystander's arms
    if crossing:
        return _crossing(operators, signal, size=1.6, name="bystander", start=30, frames=60, path=(-0.3, 1.3))
    known = [s for s in operators if s is not None]
    neck = float(np.median([_neck(s) for s in known]))
    shoulders = np.median([_shoulders(s) for s in known], axis=0)
    scene = []
    for index, operator in enumerate(operators):
        people = {} if operator is None else {"operator": operator}
        if index >= 30:
            pose = signal[index % len(signal)]
            people["bystander"] = _person_at(pose, (W * 0.27, shoulders[1]), 1.3 * neck)
        scene.append(SceneFrame(index / FPS, people))
    return scene


@pytest.mark.parametrize("crossing", [False, True], ids=["beside", "crossing"])
def test_a_bystanders_command_pose_sends_no_command(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]], crossing: bool
) -> None:
    scene = _signalling_bystander(pose_streams, body_poses, crossing=crossing)
    # The crossing hides the operator for longer than the default lost_after: a busy aisle
    # asks for a longer one (with the default the policy would hand the robot to the
    # largest person in view, the bystander: see the test above).
    options = {"lost_after": 1.0} if crossing else {}
    fields = {f"tracker_{name}": value for name, value in options.items()}
    # Alone, the bystander drives the robot: their pose is a command pose.
    assert _velocities(Scene(scene, who=("bystander",)), **fields) > 0
    # Beside or in front of the operator, they send nothing: only the operator's skeleton
    # reaches the recognizer (thumbs_up.mp4's operator signals no motion).
    assert _velocities(Scene(scene), **fields) == 0
    assert _velocities(Scene(scene, who=("operator",)), **fields) == 0
    for frame, got, _ in _track(scene, **options):
        assert _who(got, frame) == (None if frame.hidden else "operator"), frame.t


# --- Hand-over ---------------------------------------------------------------------------


def _shape(skeleton: Skeleton) -> float:
    xy = _pixels(skeleton)
    width = np.linalg.norm(xy[MP_POSE33.index("left_shoulder")] - xy[MP_POSE33.index("right_shoulder")])
    return float(width / _neck(skeleton))


def _standing_like(body_poses: dict[str, list[Skeleton]], pose: Skeleton) -> Skeleton:
    """The real standing row whose build (shoulder width to neck) is nearest ``pose``'s: the
    same person's arm lowered, as near as the dataset has it."""
    return min(body_poses["Stand"], key=lambda s: abs(np.log(_shape(s) / _shape(pose))))


def _handover_scene(
    pose_streams: dict[str, list[Skeleton | None]],
    body_poses: dict[str, list[Skeleton]],
    *,
    raise_at: float = 4.0,
    raise_for: float = 1.2,
) -> list[SceneFrame]:
    """An operator (a real BODY_25 row of a raised right arm, held) who claims the robot
    with it, stands from 1.2 s (a real standing row) and leaves at 3 s; and a real walker
    (the street video's) 1.3x their size who walks slowly in the background, stops at
    ``raise_at`` and raises their right arm (another real row, held) for ``raise_for``
    seconds, then stands. Dataset rows are single photos, not a video, so each pose is one
    row held: consecutive rows are often other people."""
    operator_raised = body_poses["Stand_RightArmRaised"][0]
    walker_raised = body_poses["Stand_RightArmRaised"][45]
    operator_standing = _standing_like(body_poses, operator_raised)
    walker_standing = _standing_like(body_poses, walker_raised)
    walker = [s for s in pose_streams["walker"] if s is not None]
    neck = 90.0
    scene = []
    for index in range(int(6.4 * FPS)):
        t = index / FPS
        people = {}
        if t < 3.0:
            pose = operator_raised if t < 1.2 else operator_standing
            people["operator"] = _person_at(pose, (0.3 * W, 0.6 * H), neck)
        x = 0.62 * W + 0.02 * W * min(t, raise_at)
        if t < raise_at:
            pose = walker[index % len(walker)]
        else:
            pose = walker_raised if t < raise_at + raise_for else walker_standing
        people["walker"] = _person_at(pose, (x, 0.6 * H), 1.3 * neck)
        scene.append(SceneFrame(t, people))
    return scene


def _first(answers: list[tuple[SceneFrame, str | None, list[str]]], event: str) -> float:
    return next(frame.t for frame, _, happened in answers if event in happened)


def test_a_hand_over_happens_after_the_held_raised_hand_and_not_before(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]]
) -> None:
    scene = _handover_scene(pose_streams, body_poses)
    answers = [(f, _who(got, f), happened) for f, got, happened in _track(scene, handover="raised_hand")]
    assert [e for _, _, happened in answers for e in happened] == [
        "handover 0", "hidden 0", "lost 0", "handover 1",
    ]  # fmt: skip
    assert _first(answers, "handover 0") == pytest.approx(1.0)  # held from t=0 for 1.0 s
    assert _first(answers, "lost 0") == pytest.approx(3.48)  # last seen at 2.96, lost_after 0.5
    assert _first(answers, "handover 1") == pytest.approx(5.0)  # raised at 4.0, held 1.0 s
    for frame, who, _ in answers:
        expected = (
            None if frame.t < 1.0 or 3.0 <= frame.t < 5.0 else "operator" if frame.t < 3.0 else "walker"
        )
        assert who == expected, frame.t  # the walker, larger, never takes the free robot unasked


def test_without_a_hand_over_gesture_the_walker_takes_the_free_robot_at_once(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]]
) -> None:
    # The same scene with today's policy: the walker, who never raised a hand before 4 s,
    # is chosen as soon as the operator is lost.
    answers = [
        (f, _who(got, f), happened) for f, got, happened in _track(_handover_scene(pose_streams, body_poses))
    ]
    events = [e for _, _, happened in answers for e in happened]
    assert events == ["chosen 0", "hidden 0", "lost 0", "chosen 1"]
    taken = _first(answers, "chosen 1")
    assert taken == pytest.approx(3.48) and all(who == "walker" for f, who, _ in answers if f.t >= taken)


def test_a_raised_hand_held_for_less_than_the_hold_claims_nothing(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]]
) -> None:
    scene = _handover_scene(pose_streams, body_poses, raise_for=0.8)
    answers = [(f, _who(got, f), happened) for f, got, happened in _track(scene, handover="raised_hand")]
    assert "handover 1" not in {e for _, _, happened in answers for e in happened}
    assert all(who is None for frame, who, _ in answers if frame.t >= 3.0)


def test_a_bystanders_raised_hand_does_not_take_the_robot_from_a_present_operator(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]]
) -> None:
    # The walker raises a hand at 1.4 s for 1.2 s, while the operator still stands there.
    scene = _handover_scene(pose_streams, body_poses, raise_at=1.4)
    assert sum(raised_hand(f.people["walker"]) for f in scene if 1.4 <= f.t < 2.6) >= 25
    answers = [(f, _who(got, f), happened) for f, got, happened in _track(scene, handover="raised_hand")]
    assert all(who == "operator" for frame, who, _ in answers if 1.0 <= frame.t < 3.0)
    assert [e for _, _, happened in answers for e in happened] == ["handover 0", "hidden 0", "lost 0"]


def test_the_run_log_has_the_operator_events_only_with_a_hand_over_gesture(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]], tmp_path: Path
) -> None:
    import json

    scene = _handover_scene(pose_streams, body_poses)
    logs = {}
    for name, fields in {"default": {}, "handover": {"tracker_handover": "raised_hand"}}.items():
        log = tmp_path / f"{name}.jsonl"
        build_pipeline(Scene(scene), gestures="marshalling", robot=LogRobot(), log=log, **fields).run()
        logs[name] = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    assert not any("operator_events" in line for line in logs["default"])
    events = [(line["t"], e) for line in logs["handover"] for e in line.get("operator_events", ())]
    assert events == [
        (1.0, {"event": "handover", "track": 0}),
        (3.0, {"event": "hidden", "track": 0}),
        (3.48, {"event": "lost", "track": 0}),
        (5.0, {"event": "handover", "track": 1}),
    ]
    operator_frames = [line["t"] for line in logs["handover"] if line.get("operator")]
    assert operator_frames[0] == 1.0 and not any(3.0 <= t < 5.0 for t in operator_frames)


def test_the_robot_stops_while_the_walker_hides_a_driving_operator_and_drives_on_after(
    pose_streams: dict[str, list[Skeleton | None]], body_poses: dict[str, list[Skeleton]]
) -> None:
    # The operator holds marshalling's forward (one real Traffic_AllStop row, 8 s); a real
    # walker 1.6x their size crosses in front from 3.2 s.
    forward = body_poses["Traffic_AllStop"][0]
    operators: list[Skeleton | None] = [_person_at(forward, (0.5 * W, 0.6 * H), 90.0)] * int(8 * FPS)
    walker = [s for s in pose_streams["walker"] if s is not None]
    scene = _crossing(operators, walker, size=1.6, start=80)
    hidden = [f.t for f in scene if f.hidden]
    assert hidden and hidden[-1] - hidden[0] < 0.5
    robot = LogRobot()
    build_pipeline(Scene(scene), gestures="marshalling", robot=robot).run()
    moving = [(t, isinstance(c, Velocity) and c.linear > 0) for t, c in robot.commands]
    assert any(m for t, m in moving if t < hidden[0])  # driving before the crossing
    # The first hidden frame stops the robot; nothing moves it while the operator is hidden.
    assert [isinstance(c, Velocity) for t, c in robot.commands if t == hidden[0]] == [False]
    assert not any(m for t, m in moving if hidden[0] <= t <= hidden[-1])
    assert any(m for t, m in moving if t > hidden[-1] + 0.5)  # the same operator drives on
