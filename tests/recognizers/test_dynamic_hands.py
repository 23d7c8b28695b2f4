"""Seed 001's dynamic hand gestures in the live pipeline, prioritised over the static ones."""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import replayable_log
from wigwag.app import recognizer_stage, recognizer_vocabulary
from wigwag.cli.run import run
from wigwag.config import resolve_config
from wigwag.control.teleop import TeleopController, TeleopProfile
from wigwag.errors import ConfigError
from wigwag.estimators import create_estimator
from wigwag.features.sequence import history_features
from wigwag.filter import FilterConfig, StabilityFilter
from wigwag.learn.datasets import LandmarkDataset, read_takahashi_csv
from wigwag.learn.sequences import SequenceDataset, read_point_history_csv
from wigwag.learn.spotting.detector import spotting_dataset
from wigwag.learn.training import TrainResult, split_labels
from wigwag.pipeline import Pipeline, RunOutputs
from wigwag.recognizers.base import Recognizer
from wigwag.recognizers.dynamic_hands import DynamicHandRecognizer, SpottingClasses, dynamic_vocabulary
from wigwag.recognizers.hands import HandGestureRecognizer, canonical_hand_points
from wigwag.recognizers.sequence import create_sequence_recognizer, load_sequence_model
from wigwag.recognizers.spotting.detector import Detection, match_detections
from wigwag.recognizers.spotting.frames import FrameSpotter
from wigwag.robots import create_robot
from wigwag.skeletons import MP_HAND21
from wigwag.sources.openpose import OpenPoseSource
from wigwag.spec import PipelineSpec, RecognizerSpec
from wigwag.stages import Actuation, Perception
from wigwag.tracking import OperatorTracker
from wigwag.types import NOTHING, Gesture, Skeleton

FPS = 30.0
SIZE = (640, 480)

# ------------------------------------------------------------------ stub models, no data


class _Travel:
    """A stand-in detector: a window whose fingertip strays more than 0.05 from its first
    frame is a "swipe", else "static". It keeps every input it was given."""

    def __init__(self, *, features: int = 2) -> None:
        self.classes_ = np.array(["static", "swipe"], dtype=object)
        self.n_features_in_ = features
        self.inputs: list[np.ndarray] = []

    def predict_proba(self, X: np.ndarray, lengths: Sequence[int]) -> np.ndarray:
        self.inputs.append(np.array(X))
        rows, at = [], 0
        for n in lengths:
            window = X[at : at + n]
            at += n
            swipe = float(np.abs(window - window[0]).max() > 0.05)
            rows.append([1.0 - swipe, swipe])
        return np.array(rows)


class _Fist:
    """A stand-in static recognizer: every hand makes a fist."""

    name = "stub"

    @property
    def classes_(self) -> list[str]:
        return ["fist"]

    def recognize(self, skeletons: Sequence[Skeleton], operator: Skeleton | None, t: float) -> list[Gesture]:
        return [Gesture("fist", 0.9, t, self.name) for s in skeletons if s.layout == MP_HAND21]


def _hand(tip: Sequence[float], *, side: str = "right", track_id: int | None = None) -> Skeleton:
    """A hand whose index fingertip is at ``tip`` (image-normalised), the rest below it."""
    points = np.zeros((21, 3))
    points[:, 0] = tip[0]
    points[:, 1] = tip[1] + np.linspace(0.2, 0.0, 21)
    points[MP_HAND21.index("index_finger_tip"), :2] = tip
    return Skeleton(MP_HAND21, points, np.ones(21), handedness=side, track_id=track_id, image_size=SIZE)


def _swipe_path(rng: np.random.Generator, *, before: int = 40, after: int = 60) -> np.ndarray:
    """A still fingertip, a 16-frame swipe of 0.24 to the right, and a still fingertip."""
    still = np.full((before, 2), 0.4)
    swipe = 0.4 + np.column_stack([np.linspace(0.0, 0.24, 16), np.zeros(16)])
    rest = np.tile(swipe[-1], (after, 1))
    path: np.ndarray = np.concatenate([still, swipe, rest])
    path += rng.normal(0.0, 0.0005, path.shape)
    return path


def _answers(recognizer: DynamicHandRecognizer, hands: Sequence[Sequence[Skeleton]]) -> list[list[Gesture]]:
    return [
        recognizer.recognize(frame, frame[0] if frame else None, i / FPS) for i, frame in enumerate(hands)
    ]


def _runs(answers: Sequence[Sequence[Gesture]]) -> list[tuple[str, int]]:
    """Consecutive frames' top answers as (name, frames), "-" for no answer."""
    runs: list[tuple[str, int]] = []
    for frame in answers:
        name = max(frame, key=lambda g: g.score).name if frame else "-"
        if runs and runs[-1][0] == name:
            runs[-1] = (name, runs[-1][1] + 1)
        else:
            runs.append((name, 1))
    return runs


def _stub(**options: object) -> tuple[DynamicHandRecognizer, _Travel]:
    detector = _Travel()
    return DynamicHandRecognizer(_Fist(), detector, **options), detector  # type: ignore[arg-type]


def test_a_swipe_holds_for_hold_s_in_place_of_the_pose_and_moving_is_nothing() -> None:
    recognizer, _ = _stub(hold_s=0.5)
    answers = _answers(recognizer, [[_hand(p)] for p in _swipe_path(np.random.default_rng(0))])
    names = [name for name, _ in _runs(answers)]
    assert names == ["fist", NOTHING, "swipe", "fist"]
    assert dict(_runs(answers))["swipe"] == 15  # 0.5 s at 30 fps
    swipe = next(g for frame in answers for g in frame if g.name == "swipe")
    assert swipe.payload["dynamic"] is True and swipe.recognizer == "dynamic_hand"
    # The reported performance is the swipe (frames 40-55), trimmed of the still lead-in.
    assert 38 <= swipe.payload["start"] <= 42 and 53 <= swipe.payload["end"] <= 57
    assert swipe.payload["start_t"] == pytest.approx(swipe.payload["start"] / FPS)
    moving = next(g for frame in answers for g in frame if g.name == NOTHING)
    assert moving.payload["moving"] is True and moving.score == 0.0


def test_no_hand_gives_no_answer_and_feeds_the_models_nothing() -> None:
    recognizer, detector = _stub()
    assert all(frame == [] for frame in _answers(recognizer, [[]] * 50))
    assert detector.inputs == [] and not recognizer.performing


def test_nan_fingertips_never_reach_the_models_and_count_as_gaps() -> None:
    recognizer, detector = _stub()
    path = _swipe_path(np.random.default_rng(1))
    path[::7] = np.nan  # a fingertip the tracker dropped now and then
    answers = _answers(recognizer, [[_hand(p)] for p in path])
    assert detector.inputs and all(np.isfinite(x).all() for x in detector.inputs)
    # Single missing frames are short gaps: the swipe is still found.
    assert "swipe" in [name for name, _ in _runs(answers)]


@pytest.mark.parametrize(("gap", "found"), [(3, True), (10, False)])
def test_a_gap_longer_than_max_gap_drops_the_open_performance(gap: int, found: bool) -> None:
    recognizer, _ = _stub(max_gap=3)
    path = _swipe_path(np.random.default_rng(2))
    frames: list[list[Skeleton]] = [[_hand(p)] for p in path]
    frames[57 : 57 + gap] = [[] for _ in range(gap)]  # the hand leaves just after the swipe
    names = [name for name, _ in _runs(_answers(recognizer, frames))]
    assert ("swipe" in names) is found


def test_the_operator_hand_is_followed_and_a_switch_of_hands_is_not_motion() -> None:
    recognizer, _ = _stub()
    left, right = _hand((0.2, 0.5), side="left"), _hand((0.8, 0.5), side="right")
    assert recognizer.follow([left, right], right) is right
    assert recognizer.follow([left, right], None) is left
    assert _stub(side="right")[0].follow([left, right], left) is right
    # The first hand listed alternates between two still hands far apart: no swipe.
    frames = [[left, right] if (i // 20) % 2 else [right, left] for i in range(200)]
    answers = [recognizer.recognize(f, None, i / FPS) for i, f in enumerate(frames)]
    assert {g.name for frame in answers for g in frame} == {"fist"}


def test_a_recording_replays_to_the_same_answers_after_reset() -> None:
    recognizer, _ = _stub()
    frames = [[_hand(p)] for p in _swipe_path(np.random.default_rng(3))]
    first = _answers(recognizer, frames)
    recognizer.reset()
    assert _answers(recognizer, frames) == first


def test_classes_are_the_static_ones_then_the_dynamic_ones_but_the_still_class() -> None:
    assert _stub()[0].classes_ == ["fist", "swipe"]


def test_bad_options_are_config_errors_that_say_what_is_wrong() -> None:
    with pytest.raises(ConfigError, match="unknown fingertip 'index_tip'"):
        _stub(fingertips=("index_tip",))
    with pytest.raises(ConfigError, match="2 features per frame, but 5 fingertips give 10"):
        _stub(fingertips=(4, 8, 12, 16, 20))
    with pytest.raises(ConfigError, match="side"):
        _stub(side="both")
    with pytest.raises(ConfigError, match="hold_s"):
        _stub(hold_s=-1.0)


def test_flip_x_mirrors_the_fingertip_for_models_recorded_on_a_flipped_preview() -> None:
    recognizer, _ = _stub(flip_x=True)
    features = recognizer.features(_hand((0.25, 0.5)))
    assert features is not None and features.tolist() == [0.75, 0.5]


# ------------------------------------------------------------------ real hands, real paths

KAZUHITO = SHARED_DATA / "hand_landmarks" / "kazuhito"
ORDER = ("Clockwise", "Move", "Clockwise", "Move")
PAUSE = 75  # frames of a still fingertip before, between and after the gestures (2.5 s)
SCALE = 100.0  # pixels per unit of a Takahashi row (its largest |coordinate| from the wrist)


def _moves(path: np.ndarray) -> bool:
    """Whether a 16-frame fingertip path travels at least a tenth of the image, with no
    jump of a tenth in one frame: a few of kazuhito's Move rows hold a still fingertip, and
    a few jump across the image (tracking glitches)."""
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    return bool(steps.sum() >= 0.1 and steps.max() < 0.1)


@dataclass(frozen=True)
class _Models:
    static: Path
    detector: Path
    history: SequenceDataset
    history_test: np.ndarray
    poses: LandmarkDataset
    pose_row: int


@pytest.fixture(scope="module")
def models(tmp_path_factory: pytest.TempPathFactory, kazuhito_blocked: TrainResult) -> _Models:
    """A static model of kazuhito's keypoint.csv and a spotting detector of his
    point_history.csv, each trained on its blocked split's train rows."""
    if not (KAZUHITO / "point_history.csv").exists():
        pytest.skip(f"real data not found at {KAZUHITO}")
    folder = tmp_path_factory.mktemp("kazuhito")
    poses = read_takahashi_csv(KAZUHITO / "keypoint.csv")
    trained = kazuhito_blocked  # train_model(poses, split="blocked"), trained once: tests/conftest.py
    static = trained.model.save(folder / "static.npz")
    history = read_point_history_csv(KAZUHITO / "point_history.csv")
    train, test = split_labels(history.labels, "blocked")
    # Rows are 16-frame windows sliding one frame at a time: every 4th row keeps the paths
    # and quarters the training time. Sizes kept (no rescale): a still fingertip's jitter,
    # blown up to the size of a circle, would look like one.
    windows = spotting_dataset(history.subset(train[::4]), window=16)
    # Two nets averaged: one alone put a Move at 0.497 on one machine's float kernels.
    detector = create_sequence_recognizer("mlp", rescale=False, n_models=2)
    detector.fit(windows.X, windows.labels.tolist(), windows.lengths.tolist())
    # The hand shape: the first held-out Pointer row (the pose Kazuhito draws paths with).
    pose_row = int(next(i for i in trained.test_rows if poses.labels[i] == "Pointer"))
    return _Models(static, detector.save(folder / "detector.npz"), history, test, poses, pose_row)


def _still_path(history: SequenceDataset, first: int, frames: int) -> np.ndarray:
    """A real still fingertip: ``frames`` frames of the Stop rows from ``first`` on, each
    row adding its last frame-to-frame step (the rows slide one frame at a time)."""
    rows = history.sequences()
    path = list(rows[first])
    row = first
    while len(path) < frames:
        row += 1
        if history.labels[row] != "Stop":
            raise AssertionError(f"row {row} is not a Stop row")
        path.append(path[-1] + rows[row][-1] - rows[row][-2])
    return np.array(path[:frames])


@dataclass(frozen=True)
class _Recording:
    frames: Path
    tips: np.ndarray  # (T, 2) image-normalised index fingertip per frame
    truth: list[tuple[str, int, int, int]]  # (gesture, first frame, last frame, CSV row)
    pauses: list[tuple[int, int]]  # (first frame, last frame) of each still stretch


def _gesture_rows(models: _Models, order: Sequence[str]) -> list[int]:
    """Held-out rows for ``order``: the k-th use of a class takes the first moving row
    after (k + 1) / 4 of its held-out rows, so the paths are far apart in the file."""
    rows = models.history.sequences()
    chosen = []
    for k, name in enumerate(order):
        held_out = [i for i in models.history_test if models.history.labels[i] == name]
        start = (order[:k].count(name) + 1) * len(held_out) // (order.count(name) + 1)
        chosen.append(int(next(i for i in held_out[start:] if _moves(rows[i]))))
    return chosen


def _write_recording(models: _Models, folder: Path, order: Sequence[str]) -> _Recording:
    rows = models.history.sequences()
    stops = [i for i in models.history_test if models.history.labels[i] == "Stop"]
    parts, truth, pauses = [], [], []
    tip = np.array([0.45, 0.4])
    at = 0
    for k, row in enumerate([*_gesture_rows(models, order), None]):
        still = _still_path(models.history, stops[(k * (PAUSE - 15)) % (len(stops) - PAUSE)], PAUSE)
        parts.append(tip + still - still[0])
        pauses.append((at, at + PAUSE - 1))
        tip, at = parts[-1][-1], at + PAUSE
        if row is None:
            break
        parts.append(tip + rows[row])  # the row is relative to its first frame
        truth.append((str(models.history.labels[row]), at, at + 15, row))
        tip, at = parts[-1][-1], at + 16
    tips = np.concatenate(parts)
    write_hand_on_path(folder, models.poses.points[models.pose_row], tips)
    return _Recording(folder, tips, truth, pauses)


def write_hand_on_path(folder: Path, pose: np.ndarray, tips: np.ndarray) -> None:
    """OpenPose JSON frames (``SIZE``) of one real hand pose (a Takahashi row, scaled by
    ``SCALE`` pixels) translated so that its index fingertip is at each point of ``tips``
    (T, 2), image-normalised."""
    shape = SCALE * pose
    tip_joint = MP_HAND21.index("index_finger_tip")
    folder.mkdir()
    for i, point in enumerate(tips * SIZE):
        pixels = np.column_stack([shape + (point - shape[tip_joint]), np.ones(21)])
        person = {"pose_keypoints_2d": [], "hand_left_keypoints_2d": [],
                  "hand_right_keypoints_2d": pixels.ravel().tolist()}  # fmt: skip
        data = {"version": 1.3, "people": [person]}
        (folder / f"{i:06d}_keypoints.json").write_text(json.dumps(data), encoding="utf-8")


@pytest.fixture(scope="module")
def recording(models: _Models, tmp_path_factory: pytest.TempPathFactory) -> _Recording:
    """An OpenPose JSON recording (640 x 480, 30 fps) of a real hand moving on real paths.

    The hand shape is one real row of kazuhito's keypoint.csv (a held-out Pointer pose,
    Takahashi format: wrist-relative, scaled), and it does not change; the motion is real
    recorded index-fingertip paths from point_history.csv: held-out Clockwise and Move rows
    (16 frames each) with pauses of held-out Stop rows (a real still fingertip) between
    them. Each frame places the pose so that its index fingertip is at the path's point.
    The two are combined: nobody made this pose while tracing these paths, but the
    recognizer sees only the tip's path for dynamic gestures and only the shape for static
    ones. The rows' coordinates are image-normalised (Kazuhito's camera was 960 x 540), so
    the path is replayed in normalised units and the features are the CSV's own values.
    """
    return _write_recording(models, tmp_path_factory.mktemp("recording") / "frames", ORDER)


def _recognizer(models: _Models) -> DynamicHandRecognizer:
    return DynamicHandRecognizer.from_specs(
        models.static, models.detector, static_labels=("Stop",), describe=False
    )


def _replay(recognizer: Recognizer, frames: Path) -> tuple[list[list[Gesture]], list[float]]:
    """The recognizer's answers per frame, as the pipeline asks (tracker's operator), and
    the seconds each answer took."""
    source, tracker = OpenPoseSource(frames, fps=FPS, image_size=SIZE), OperatorTracker()
    answers, seconds = [], []
    while (frame := source.read()) is not None:
        skeletons = frame.skeletons or ()
        operator = tracker.update(skeletons, frame.t)
        started = time.perf_counter()
        answers.append(recognizer.recognize(skeletons, operator, frame.t))
        seconds.append(time.perf_counter() - started)
    return answers, seconds


@pytest.mark.realdata
def test_the_recording_is_the_real_pose_on_the_real_paths_as_the_csv_holds_them(
    models: _Models, recording: _Recording
) -> None:
    recognizer = _recognizer(models)
    source = OpenPoseSource(recording.frames, fps=FPS, image_size=SIZE)
    hands: list[Skeleton] = []
    while (frame := source.read()) is not None:
        hands.extend(frame.skeletons or ())
    features = np.array([recognizer.features(hand) for hand in hands])
    np.testing.assert_allclose(features, recording.tips, atol=1e-12)
    # What the models see of a gesture's 16 frames is the point_history.csv row itself.
    rows = models.history.sequences()
    for _, first, last, row in recording.truth:
        np.testing.assert_allclose(history_features(features[first : last + 1]), rows[row], atol=1e-12)
    # And the hand is the keypoint.csv row (wrist-relative, scaled to 1).
    shape = canonical_hand_points(hands[0]) - canonical_hand_points(hands[0])[0]
    np.testing.assert_allclose(shape / np.abs(shape).max(), models.poses.points[models.pose_row], atol=1e-9)


@pytest.mark.realdata
def test_each_dynamic_gesture_is_reported_once_in_order_and_the_pose_in_the_pauses(
    models: _Models, recording: _Recording
) -> None:
    answers, seconds = _replay(_recognizer(models), recording.frames)
    static_only = HandGestureRecognizer.from_spec(models.static, describe=False)
    _, static_seconds = _replay(static_only, recording.frames)
    dynamic = [(i, g) for i, frame in enumerate(answers) for g in frame if g.payload.get("dynamic")]
    onsets = [g for k, (i, g) in enumerate(dynamic) if k == 0 or dynamic[k - 1][0] != i - 1]
    print(
        {
            "detections": [(g.name, g.payload["start"], g.payload["end"], round(g.score, 3)) for g in onsets],
            "truth": [t[:3] for t in recording.truth],
            "median_us_per_frame": round(1e6 * float(np.median(seconds)), 1),
            "p95_us_per_frame": round(1e6 * float(np.percentile(seconds, 95)), 1),
            "median_us_static_only": round(1e6 * float(np.median(static_seconds)), 1),
            "frames": len(answers),
        }
    )
    assert [g.name for g in onsets] == list(ORDER)
    for gesture, (_, first, last, _) in zip(onsets, recording.truth, strict=True):
        # Within a few frames: the spotter checks every second frame and its motion test
        # smooths speeds over neighbouring frames.
        assert first - 4 <= gesture.payload["start"] <= first + 4
        assert last - 4 <= gesture.payload["end"] <= last + 8
        held = [i for i, g in dynamic if g is gesture or g.payload is gesture.payload]
        assert len(held) == round(0.6 * FPS)
    # The pose, then nothing while a gesture is performed (it is not static), then the
    # gesture for its hold, then the pose again.
    names = [name for name, _ in _runs(answers)]
    assert names == ["Pointer", *(n for gesture in ORDER for n in (NOTHING, gesture, "Pointer"))]
    # Past the spotter's close and the hold, every frame of a pause is the pose's own class.
    for first, last in recording.pauses:
        for frame in answers[first + 40 : last + 1]:
            assert [g.name for g in frame] == ["Pointer"]


def _pipeline(recognizer: DynamicHandRecognizer, frames: Path, log: Path) -> Pipeline:
    """What app.build_pipeline builds for a hand recording, with the dynamic recognizer."""
    perception = Perception(
        estimator=create_estimator("passthrough"),
        tracker=OperatorTracker(),
        recognizer=recognizer,
        stability=StabilityFilter(FilterConfig()),
    )
    controller = TeleopController(TeleopProfile.load(resolve_config("teleop", "default")))
    return Pipeline(
        OpenPoseSource(frames, fps=FPS, image_size=SIZE),
        perception,
        Actuation(controller=controller, robot=create_robot("log")),
        RunOutputs(log_path=log),
    )


@pytest.mark.realdata
def test_through_the_pipeline_each_dynamic_gesture_is_one_event_and_a_replay_is_identical(
    models: _Models, recording: _Recording, tmp_path: Path
) -> None:
    first, second = tmp_path / "first.jsonl", tmp_path / "second.jsonl"
    summary = _pipeline(_recognizer(models), recording.frames, first).run()
    _pipeline(_recognizer(models), recording.frames, second).run()
    names = [name for _, name in summary.events]
    assert [n for n in names if n != "Pointer"] == list(ORDER)
    # The pose is an event before, between and after the gestures.
    assert names == ["Pointer", *(n for gesture in ORDER for n in (gesture, "Pointer"))]
    assert replayable_log(first) == replayable_log(second)  # but the wall time measured


@pytest.mark.realdata
def test_a_hand_with_nan_landmarks_gives_nothing(models: _Models) -> None:
    recognizer = _recognizer(models)
    hand = Skeleton(MP_HAND21, np.full((21, 3), np.nan), np.zeros(21), handedness="right", image_size=SIZE)
    for i in range(60):
        answers = recognizer.recognize([hand], hand, i / FPS)
        assert all(g.name == NOTHING for g in answers)
    assert not recognizer.performing


@pytest.mark.realdata
def test_classes_are_the_poses_then_the_dynamic_gestures_but_stop(models: _Models) -> None:
    poses = HandGestureRecognizer.from_spec(models.static).classes_
    assert sorted(poses) == ["Close", "Open", "Pointer"]
    assert _recognizer(models).classes_ == [*poses, "Clockwise", "Counter Clockwise", "Move"]
    # A finger-code table serves as the static side as well.
    with_codes = DynamicHandRecognizer.from_specs("seed002", models.detector, static_labels=("Stop",))
    assert with_codes.classes_[-3:] == ["Clockwise", "Counter Clockwise", "Move"]


@pytest.mark.realdata
def test_a_long_stream_of_held_out_gestures_is_spotted_gesture_for_gesture(
    models: _Models, tmp_path: Path
) -> None:
    order = [name for _ in range(4) for name in ("Clockwise", "Counter Clockwise", "Move")]
    long = _write_recording(models, tmp_path / "frames", order)
    answers, _ = _replay(_recognizer(models), long.frames)
    dynamic = [(i, g) for i, frame in enumerate(answers) for g in frame if g.payload.get("dynamic")]
    onsets = [g for k, (i, g) in enumerate(dynamic) if k == 0 or dynamic[k - 1][0] != i - 1]
    found = [Detection(g.name, g.payload["start"], g.payload["end"], g.score) for g in onsets]
    scores = match_detections(found, [t[:3] for t in long.truth])
    print({"found": [d.as_dict() for d in found], **{k: v for k, v in scores.items() if k != "pairs"}})
    assert scores["correct"] >= len(order) - 1 and scores["detections"] <= len(order) + 1


@pytest.mark.realdata
def test_a_long_still_fingertip_fires_nothing(models: _Models) -> None:
    stops = [i for i in models.history_test if models.history.labels[i] == "Stop"]
    still = 0.45 + _still_path(models.history, stops[0], len(stops) + 14)  # every held-out Stop frame
    recognizer = DynamicHandRecognizer(_Fist(), load_sequence_model(models.detector),
                                       static_labels=("Stop",))  # fmt: skip
    answers = [recognizer.recognize([_hand(p)], None, i / FPS) for i, p in enumerate(still)]
    assert {g.name for frame in answers for g in frame} == {"fist"}


@pytest.mark.realdata
def test_wigwag_run_with_dynamic_gestures_gives_the_same_events(
    models: _Models, recording: _Recording, tmp_path: Path
) -> None:
    log = tmp_path / "run.jsonl"
    # No gesture of these models is one the default profile stops with.
    code = run(source=str(recording.frames), hands=str(models.static), dynamic=str(models.detector),
               still_label="Stop", fps=FPS, image_size="640x480", log=log, robot="log",
               stop_gesture=False)  # fmt: skip
    assert code == 0
    onsets = [line["event"]["name"] for line in map(json.loads, log.read_text().splitlines())
              if line.get("event") and line["event"]["since"] == line["t"]]  # fmt: skip
    assert [n for n in onsets if n != "Pointer"] == list(ORDER)


def _path_spotter(tmp_path: Path, trained_on: dict[str, object]) -> FrameSpotter:
    """A tiny path spotter (circle, still, none) saved with ``trained_on`` and loaded."""
    rng = np.random.default_rng(0)
    angle = np.linspace(0.0, 2 * np.pi, 30)
    circle = 0.05 * np.column_stack([np.cos(angle), np.sin(angle)])
    still = rng.normal(0.0, 0.0005, (30, 2))
    wander = np.cumsum(rng.normal(0.0, 0.01, (30, 2)), axis=0)
    stream = np.concatenate([wander, wander[-1] + circle - circle[0], still + circle[-1] + wander[-1]])
    labels = np.array(["none"] * 30 + ["circle"] * 30 + ["still"] * 30, dtype=object)
    spotter = FrameSpotter(features="path", half_width=4, smooth=3, min_frames=4, hidden=(8,), max_iter=20)
    spotter.fit([stream] * 3, [labels] * 3)
    return FrameSpotter.load(spotter.save(tmp_path / "spotter.npz", trained_on=trained_on))


def test_a_path_spotter_s_recorded_still_labels_are_still_without_being_given(tmp_path: Path) -> None:
    recognizer = DynamicHandRecognizer(_Fist(), _path_spotter(tmp_path, {"still_labels": ["still"]}))
    assert "still" in recognizer.static_labels
    assert recognizer.classes_ == ["fist", "circle"]
    # A file that records none keeps the old behaviour: the still class is a gesture.
    assert DynamicHandRecognizer(_Fist(), _path_spotter(tmp_path, {})).classes_ == ["fist", "circle", "still"]
    with pytest.raises(ConfigError, match="not a list of names"):
        DynamicHandRecognizer(_Fist(), _path_spotter(tmp_path, {"still_labels": "still"}))


def test_the_vocabulary_read_from_the_shipped_files_is_the_recognizer_s_classes() -> None:
    recognizer = DynamicHandRecognizer.from_specs("open_close_pointer", "fingertip_paths")
    static = HandGestureRecognizer.from_spec("open_close_pointer", describe=False).classes_
    assert dynamic_vocabulary(static, "fingertip_paths") == recognizer.classes_
    spec = PipelineSpec(recognizer=RecognizerSpec(hands="open_close_pointer", dynamic="fingertip_paths"))
    assert recognizer_vocabulary(spec) == recognizer_stage(spec).classes_ == recognizer.classes_


@pytest.mark.parametrize(
    ("trained_on", "given"), [({"still_labels": ["still"]}, ()), ({}, ()), ({}, ("still",))]
)
def test_the_vocabulary_of_a_spotter_trained_here_is_the_recognizer_s_classes(
    tmp_path: Path, trained_on: dict[str, object], given: tuple[str, ...]
) -> None:
    spotter = _path_spotter(tmp_path, trained_on)
    recognizer = DynamicHandRecognizer(_Fist(), spotter, static_labels=given)
    assert dynamic_vocabulary(["fist"], tmp_path / "spotter.npz", given) == recognizer.classes_
    assert SpottingClasses.read(tmp_path / "spotter.npz") == SpottingClasses.of_model(spotter)


def test_a_vocabulary_with_no_dynamic_gesture_is_a_config_error_as_the_recognizer_s() -> None:
    all_still = SpottingClasses(("static", "none"), ())
    with pytest.raises(ConfigError, match="no dynamic gesture to name"):
        dynamic_vocabulary(["fist"], all_still)
