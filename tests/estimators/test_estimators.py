from __future__ import annotations

import json
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from wigwag.errors import ConfigError
from wigwag.estimators import Estimator, MediaPipeHands, MediaPipePose, PassThrough, create_estimator
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.sources import open_source
from wigwag.types import Frame, Skeleton


@pytest.fixture(scope="module")
def static_pose() -> Iterator[MediaPipePose]:
    pose = MediaPipePose(static_image_mode=True)
    yield pose
    pose.close()


def test_factory_builds_each_estimator_by_name() -> None:
    for name, kind in [("pose", MediaPipePose), ("hands", MediaPipeHands), ("passthrough", PassThrough)]:
        estimator = create_estimator(name)
        assert isinstance(estimator, kind) and isinstance(estimator, Estimator)
        estimator.close()


def test_closing_an_estimator_twice_is_harmless_and_estimating_after_is_an_error() -> None:
    # The pipeline closes its estimator when a run ends; a caller may close it again.
    frame = Frame(t=0.0, index=0, image=np.zeros((64, 64, 3), np.uint8), source="blank")
    for name in ("pose", "hands"):
        estimator = create_estimator(name)
        estimator.close()
        estimator.close()
        with pytest.raises(ValueError, match="after close"):
            estimator.estimate(frame)


def test_factory_rejects_an_unknown_name_with_a_hint() -> None:
    with pytest.raises(ConfigError, match="did you mean 'hands'"):
        create_estimator("hand")


def test_factory_rejects_an_unknown_option() -> None:
    with pytest.raises(ConfigError, match="pose"):
        create_estimator("pose", smoothing=True)


def test_pose_models_missing_from_the_wheel_are_refused_not_downloaded() -> None:
    with pytest.raises(ConfigError, match="never downloads"):
        MediaPipePose(model_complexity=2)


@pytest.mark.subprocess
def test_importing_wigwag_estimators_does_not_import_mediapipe() -> None:
    code = "import sys, wigwag.estimators, wigwag.sources; print('mediapipe' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


_WHOLE_AFTERWARDS = """
import json, sys
from wigwag.estimators import MediaPipeHands, MediaPipePose
hands, pose = MediaPipeHands(max_num_hands=1), MediaPipePose()
before = sorted(m for m in ("matplotlib", "mediapipe.tasks", "mediapipe.python.solutions.face_mesh")
                if m in sys.modules)
import mediapipe as mp
figures = {
    "before": before,
    "version": mp.__version__,
    "tasks": mp.tasks.__name__,
    "drawing": mp.solutions.drawing_utils.DrawingSpec.__name__,
    "same_hands": mp.solutions.hands is sys.modules["mediapipe.python.solutions.hands"],
    "matplotlib_after": "matplotlib" in sys.modules,
}
hands.close()
pose.close()
print(json.dumps(figures))
"""


@pytest.mark.subprocess
def test_the_estimators_import_one_solution_and_mediapipe_stays_whole_for_others() -> None:
    """Building MediaPipe Hands and Pose imports neither matplotlib nor the Tasks API nor
    the other solutions; ``import mediapipe`` afterwards gets all of mediapipe, with the
    same solution modules."""
    done = subprocess.run([sys.executable, "-c", _WHOLE_AFTERWARDS], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    figures = json.loads(done.stdout.splitlines()[-1])
    assert figures == {
        "before": [],
        "version": "0.10.21",
        "tasks": "mediapipe.tasks.python",
        "drawing": "DrawingSpec",
        "same_hands": True,
        "matplotlib_after": True,
    }


@pytest.mark.subprocess
def test_the_estimators_work_when_mediapipe_was_imported_whole_first() -> None:
    code = (
        "import mediapipe as mp, numpy as np\n"
        "from wigwag.estimators import MediaPipeHands\n"
        "from wigwag.types import Frame\n"
        "hands = MediaPipeHands(static_image_mode=True)\n"
        "assert hands.estimate(Frame(t=0.0, index=0, image=np.zeros((48, 64, 3), np.uint8))) == []\n"
        "assert type(hands._hands) is mp.solutions.hands.Hands\n"
        "hands.close()\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_a_frame_without_image_gives_no_skeletons(static_pose: MediaPipePose) -> None:
    assert static_pose.estimate(Frame(t=0.0, index=0)) == []


def test_passthrough_returns_the_frame_skeletons() -> None:
    skeleton = Skeleton(layout=MP_HAND21, points=np.zeros((21, 3)), scores=np.ones(21))
    assert PassThrough().estimate(Frame(t=0.0, index=0, skeletons=(skeleton,))) == [skeleton]
    assert PassThrough().estimate(Frame(t=0.0, index=0)) == []


def test_pose_finds_nobody_in_a_blank_image(static_pose: MediaPipePose) -> None:
    assert static_pose.estimate(Frame(t=0.0, index=0, image=np.zeros((240, 320, 3), np.uint8))) == []


def _check_pose(skeleton: Skeleton, size: tuple[int, int] | None) -> None:
    assert skeleton.layout is MP_POSE33 and skeleton.image_size == size
    assert skeleton.world is not None and skeleton.world.shape == (33, 3)
    visible = skeleton.scores > 0.5
    assert visible.sum() >= 5
    xy = skeleton.points[visible, :2]
    assert not np.isnan(xy).any()
    assert xy.min() > -0.25 and xy.max() < 1.25  # landmarks may overshoot the frame a little
    # The world frame is metric: a person is less than 3 m across.
    assert np.ptp(skeleton.world[visible], axis=0).max() < 3.0


@pytest.mark.realdata
def test_pose_finds_a_person_in_most_coco_photos(shared_data: Path, static_pose: MediaPipePose) -> None:
    found = 0
    with open_source(str(shared_data / "media" / "coco_people")) as source:
        frames = list(source)
    for frame in frames:
        skeletons = static_pose.estimate(frame)
        assert len(skeletons) <= 1
        if skeletons:
            found += 1
            _check_pose(skeletons[0], frame.size)
    # Measured 15 of 20 with model_complexity=1 (mediapipe 0.10.21); some photos show
    # people from behind, cropped or tiny.
    assert len(frames) == 20
    assert found >= 13


@pytest.mark.realdata
def test_pose_tracks_someone_in_most_frames_of_the_street_video(shared_data: Path) -> None:
    pose = MediaPipePose()
    found = total = 0
    started = time.perf_counter()
    with open_source(str(shared_data / "media" / "videos" / "street_multi_person.avi")) as source:
        for frame in source:
            if frame.index % 2:
                continue
            total += 1
            skeletons = pose.estimate(frame)
            if skeletons:
                found += 1
                _check_pose(skeletons[0], (1280, 720))
    pose.close()
    # Measured 103 of 103 (every 2nd frame), ~17 ms per frame on a 2-core CPU.
    assert total == 103
    assert found >= 0.8 * total
    assert time.perf_counter() - started < 60


@pytest.mark.realdata
def test_hands_finds_a_21_point_hand_in_the_open_hand_photo(shared_data: Path) -> None:
    image = cv2.imread(str(shared_data / "media" / "open_hand.jpg"))
    assert image is not None
    hands = MediaPipeHands(static_image_mode=True)
    skeletons = hands.estimate(Frame(t=0.0, index=0, image=image))
    hands.close()
    assert 1 <= len(skeletons) <= 2
    hand = skeletons[0]
    assert hand.layout is MP_HAND21 and hand.points.shape == (21, 3) and hand.image_size == (640, 427)
    assert hand.world is not None and hand.world.shape == (21, 3)
    assert hand.handedness in ("left", "right")
    assert 0.5 < hand.scores[0] <= 1.0
    assert not np.isnan(hand.points).any()
    assert hand.points[:, :2].min() >= 0.0 and hand.points[:, :2].max() <= 1.0


@pytest.mark.realdata
def test_hands_mirrored_option_flips_the_handedness_label(shared_data: Path) -> None:
    frame = Frame(t=0.0, index=0, image=cv2.imread(str(shared_data / "media" / "open_hand.jpg")))
    labels = []
    for mirrored in (False, True):
        hands = MediaPipeHands(static_image_mode=True, max_num_hands=1, mirrored=mirrored)
        labels.append(hands.estimate(frame)[0].handedness)
        hands.close()
    assert set(labels) == {"left", "right"}


def _solution_process_points(solution: object, frames: list[Frame], field: str) -> list[np.ndarray | None]:
    """The landmarks MediaPipe's own ``SolutionBase.process`` gives for each frame, as arrays."""
    found: list[np.ndarray | None] = []
    for frame in frames:
        rgb = cv2.cvtColor(frame.image, cv2.COLOR_BGR2RGB)
        rgb.flags.writeable = False
        result = getattr(solution.process(rgb), field)  # type: ignore[attr-defined]
        if result is None:
            found.append(None)
            continue
        first = result[0] if isinstance(result, list) else result
        found.append(np.array([(p.x, p.y, p.z) for p in first.landmark]))
    return found


@pytest.mark.realdata
@pytest.mark.parametrize(
    ("kind", "video", "field"),
    [("pose", "thumbs_up.mp4", "pose_landmarks"), ("hands", "open_hand.mp4", "multi_hand_landmarks")],
)
def test_the_estimators_own_process_gives_what_mediapipes_process_gives(
    shared_data: Path, kind: str, video: str, field: str
) -> None:
    """wigwag skips SolutionBase.process's per-call namedtuple class; the landmarks must be
    MediaPipe's to the bit, frame after frame of a tracked video."""
    with open_source(str(shared_data / "media" / "videos" / video)) as source:
        frames = [frame for frame, _ in zip(source, range(40), strict=False)]
    build = MediaPipePose if kind == "pose" else lambda: MediaPipeHands(max_num_hands=1)
    estimator, reference = build(), build()
    ours = [estimator.estimate(frame) for frame in frames]
    theirs = _solution_process_points(reference._graph.solution, frames, field)
    estimator.close()
    reference.close()
    assert sum(p is not None for p in theirs) >= 30
    for skeletons, points in zip(ours, theirs, strict=True):
        if points is None:
            assert skeletons == []
        else:
            assert np.array_equal(skeletons[0].points, points)
            assert skeletons[0].world is not None
