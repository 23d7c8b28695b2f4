"""Per-hand and two-hand gestures: the finger-code format, the pair of the operator's hands,
the two-hand rule on made-up hands, and MediaPipe on the shared photos and videos."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from tests.logcheck import read_log
from tests.recognizers.test_finger_code import synthetic_hand
from wigwag.config import resolve_config
from wigwag.control.teleop import TeleopController, TeleopProfile
from wigwag.errors import ConfigError
from wigwag.features.hand import hand_points, hands_apart, palm_centre
from wigwag.recognizers.finger_code import FingerCodeRecognizer
from wigwag.recognizers.hands import HandGestureRecognizer
from wigwag.recognizers.two_hands import (
    Apart,
    HandReading,
    TwoHandPair,
    operator_hands,
    two_hand_answer,
)
from wigwag.skeletons import MP_HAND21
from wigwag.tracking import OperatorTracker
from wigwag.types import NOTHING, Event, Skeleton, Velocity

#: The shipped table's one-hand answers before per-hand and two-hand gestures existed.
FINGER_BITS_CLASSES = [
    "stop", "ok_go", "scroll", "phone", "attention", "attention_left", "attention_right", "peace", "rock",
]  # fmt: skip
PHOTO = SHARED_DATA / "media" / "open_hand.jpg"
VIDEOS = SHARED_DATA / "media" / "videos"


def hand(
    code: str, side: str | None, *, at: tuple[float, float] = (0.5, 0.5), size: float = 0.05
) -> Skeleton:
    """A made-up hand showing ``code``, its wrist at ``at``, one hand size (palm) ``size``
    wide, in a square image (x and y share one scale). A left hand is the right one mirrored."""
    flat = synthetic_hand(code) * size
    if side == "left":
        flat[:, 0] *= -1.0
    points = np.column_stack([flat + np.array(at), np.zeros(len(MP_HAND21))])
    return Skeleton(MP_HAND21, points, np.full(len(MP_HAND21), 0.9), handedness=side)


def finger_bits(max_hands: int = 2) -> FingerCodeRecognizer:
    return FingerCodeRecognizer.load(resolve_config("finger_codes", "finger_bits"), max_hands=max_hands)


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "codes.yaml"
    path.write_text(text)
    return path


CODES = """rule: angles
codes:
  - code: "11111"
    gesture: open
  - code: "10000"
    gesture: thumb
  - code: "00000"
    gesture: fist
    hand: left
  - code: "00000"
    gesture: grab
    hand: right
"""


# --- the format ---------------------------------------------------------------------------


def test_an_unknown_side_is_refused_at_its_line(tmp_path: Path) -> None:
    path = _write(tmp_path, CODES.replace("hand: right", "hand: rihgt"))
    with pytest.raises(
        ConfigError, match=r"codes\.yaml:12: codes\[3\]\.hand: unknown side 'rihgt'; known: left"
    ):
        FingerCodeRecognizer.load(path)


def test_a_pair_naming_an_unknown_shape_is_refused_at_its_line_even_with_one_hand(tmp_path: Path) -> None:
    text = CODES + "two_hands:\n  gestures:\n    - gesture: both\n      left: open\n      right: thumbs\n"
    with pytest.raises(
        ConfigError,
        match=r"codes\.yaml:17: two_hands\.gestures\[0\]\.right: unknown shape 'thumbs'; known: open",
    ):
        FingerCodeRecognizer.load(_write(tmp_path, text), max_hands=1)


def test_a_pair_cannot_hide_a_stop_nor_reuse_a_one_hand_name(tmp_path: Path) -> None:
    stop = CODES.replace("gesture: open", "gesture: stop")
    text = stop + "two_hands:\n  gestures:\n    - gesture: thumb\n      left: stop\n      right: thumb\n"
    with pytest.raises(ConfigError) as caught:
        FingerCodeRecognizer.load(_write(tmp_path, text))
    lines = str(caught.value).splitlines()
    assert lines[0].endswith(
        "codes.yaml:16: two_hands.gestures[0].left: a two-hand gesture cannot use 'stop': "
        "it takes the place of its hands' answers, so it would hide a stop"
    )
    assert lines[1].endswith("codes.yaml:15: two_hands.gestures[0].gesture: 'thumb' is a one-hand answer too")


def test_placement_bounds_and_codes_repeated_for_one_hand_are_refused(tmp_path: Path) -> None:
    apart = (
        CODES
        + "two_hands:\n  gestures:\n    - {gesture: w, left: open, right: open, apart: {min: 5, max: 3}}\n"
    )
    bounds = r"codes\.yaml:15: two_hands\.gestures\[0\]\.apart: min \(5\.0\) must be less than max \(3\.0\)"
    with pytest.raises(ConfigError, match=bounds):
        FingerCodeRecognizer.load(_write(tmp_path, apart))
    twice = CODES.replace("gesture: grab\n    hand: right", "gesture: grab\n    hand: left")
    with pytest.raises(ConfigError, match=r"code '00000' appears twice for the left hand \(items 2 and 3\)"):
        FingerCodeRecognizer.load(_write(tmp_path, twice))


def test_one_hand_looked_for_keeps_todays_answers_and_two_turn_the_new_ones_on() -> None:
    default = finger_bits(max_hands=1)
    assert default.classes_ == FINGER_BITS_CLASSES
    assert (default.per_hand, default.two_hands) == ({}, None)
    fist = hand("00000", "left")
    assert default.classify_skeleton(fist) == (NOTHING, 0.0)
    both = finger_bits(max_hands=2)
    assert both.classes_ == [*FINGER_BITS_CLASSES, "left:fist", "both_thumbs_up", "wider"]
    assert both.classify_skeleton(fist) == ("left:fist", 1.0)
    assert both.classify_skeleton(hand("00000", "right"))[0] == NOTHING
    # A definition without a side answers for either hand as before, with its plain name.
    assert [both.classify_skeleton(hand("10000", side))[0] for side in ("left", "right", None)] == [
        "ok_go"
    ] * 3


def test_the_run_and_the_controller_node_see_the_same_vocabulary_as_max_hands_says() -> None:
    from wigwag.app import recognizer_stage, recognizer_vocabulary
    from wigwag.spec import PipelineSpec

    for max_hands, classes in [(None, FINGER_BITS_CLASSES), (2, finger_bits().classes_)]:
        spec = PipelineSpec.of(hands="finger_bits", max_hands=max_hands)
        assert recognizer_vocabulary(spec) == recognizer_stage(spec).classes_ == classes


def test_a_sided_entry_wins_over_the_either_hand_one_of_its_code(tmp_path: Path) -> None:
    either = CODES.replace(
        '  - code: "00000"\n    gesture: grab\n    hand: right\n', '  - code: "00000"\n    gesture: grab\n'
    )
    table = FingerCodeRecognizer.load(_write(tmp_path, either), max_hands=2)
    assert table.classify_skeleton(hand("00000", "left"))[0] == "left:fist"
    assert table.classify_skeleton(hand("00000", "right"))[0] == "grab"
    assert table.predict(np.stack([synthetic_hand("00000")] * 2), ["left", None]).tolist() == [
        "left:fist",
        "grab",
    ]


def test_the_shipped_teleop_profile_maps_the_new_answers_to_their_commands() -> None:
    controller = TeleopController(TeleopProfile.load(resolve_config("teleop", "finger_bits")))
    t = 0.0
    for name, linear in [("both_thumbs_up", 0.4), ("left:fist", -0.15)]:
        speed = 0.0
        for _ in range(40):  # the ramp reaches the target within a second and a half
            t += 1 / 25
            (command,) = controller.step(Event(name, t, since=t), t)
            assert isinstance(command, Velocity)
            speed = command.linear
        assert speed == pytest.approx(linear)


# --- the pure functions ---------------------------------------------------------------------


def test_hands_apart_is_in_hand_sizes_at_any_scale_and_nan_when_a_palm_is_missing() -> None:
    for size in (0.02, 0.08):
        left = hand_points(hand("11111", "left", at=(0.2, 0.5), size=size))
        right = hand_points(hand("11111", "right", at=(0.2 + 6 * size, 0.5), size=size))
        assert float(hands_apart(left, right)) == pytest.approx(6.0, rel=0.02)
    broken = hand_points(hand("11111", "left"))
    broken[MP_HAND21.index("wrist")] = np.nan
    assert np.isnan(hands_apart(broken, right))
    assert np.isnan(palm_centre(broken)).all()


def _reading(code: str, x: float, score: float = 1.0) -> HandReading:
    return HandReading(code, score, hand_points(hand(code, "right", at=(x, 0.5), size=0.05)))


PAIRS = (
    TwoHandPair("wider", frozenset({"11111"}), frozenset({"11111"}), Apart(min=5)),
    TwoHandPair("both_thumbs", frozenset({"10000"}), frozenset({"10000"})),
    TwoHandPair("close_open", frozenset({"11111"}), frozenset({"11111"}), Apart(max=3)),
)


@pytest.mark.parametrize(
    ("left", "right", "apart", "answer"),
    [
        ("11111", "11111", 7, "wider"),
        ("11111", "11111", 2, "close_open"),
        ("11111", "11111", 4, NOTHING),  # between the two placements
        ("10000", "10000", 1, "both_thumbs"),
        ("10000", "10000", 15, "both_thumbs"),  # no placement asked
        ("10000", "11111", 7, NOTHING),  # one shape each is not a pair
    ],
)
def test_a_two_hand_answer_needs_both_shapes_and_the_placement(
    left: str, right: str, apart: float, answer: str
) -> None:
    name, score, measured = two_hand_answer(
        PAIRS, _reading(left, 0.2, 0.8), _reading(right, 0.2 + apart * 0.05, 0.6)
    )
    assert measured == pytest.approx(apart, rel=0.02)
    assert (name, score) == (answer, 0.6 if answer != NOTHING else 0.0)


def test_a_hand_with_an_unknown_finger_makes_no_pair() -> None:
    unknown = HandReading(None, 0.0, np.full((21, 3), np.nan))
    assert two_hand_answer(PAIRS, unknown, _reading("10000", 0.5))[0] == NOTHING


def test_the_operators_other_hand_is_the_nearest_of_the_other_side_within_reach() -> None:
    operator = hand("10000", "right", at=(0.3, 0.5))
    near_left = hand("10000", "left", at=(0.55, 0.5))  # 5 hand sizes
    far_left = hand("10000", "left", at=(0.9, 0.5))  # 12: a bystander's
    same_side = hand("10000", "right", at=(0.4, 0.5))
    hands = [far_left, same_side, operator, near_left]
    tracked = OperatorTracker().update([operator], 0.0)  # the tracker's copy, as the pipeline has it
    assert operator_hands(hands, tracked) == (3, 2)
    assert operator_hands([far_left, same_side, operator], tracked) == (0, 2)
    assert operator_hands([far_left, same_side, operator], tracked, reach=8) is None
    assert operator_hands(hands, None) is None
    unsided = Skeleton(MP_HAND21, operator.points, operator.scores)
    assert operator_hands([unsided, near_left], unsided) is None


def test_the_hand_stage_answers_the_pair_in_place_of_its_hands_and_not_the_bystander() -> None:
    recognizer = HandGestureRecognizer(finger_bits(), describe=False)
    left, right = hand("10000", "left", at=(0.6, 0.5)), hand("10000", "right", at=(0.3, 0.5), size=0.06)
    bystander = hand("11111", "left", at=(0.95, 0.1), size=0.02)
    hands = [bystander, left, right]
    operator = OperatorTracker().update(hands, 0.0)  # the largest hand: the right one
    gestures = recognizer.recognize(hands, operator, 0.0)
    # The bystander's open hand is not answered: only the operator's hands are.
    assert [(g.name, g.recognizer) for g in gestures] == [("both_thumbs_up", "two_hands")]
    assert gestures[0].payload == {
        "left": "10000",
        "right": "10000",
        "apart": pytest.approx(5.45, abs=0.05),
        "side": "both",
        "note": "both hands 10000 10000, 5.4 hand sizes apart: both_thumbs_up",
    }
    # One hand in view, or the estimator looking for one: no pair.
    assert [g.name for g in recognizer.recognize([right], operator, 0.0)] == ["ok_go"]
    one = HandGestureRecognizer(finger_bits(max_hands=1), describe=False)
    # A table without pairs still answers both of the operator's hands, and not the bystander's.
    assert [g.name for g in one.recognize(hands, operator, 0.0)] == ["ok_go", "ok_go"]
    # Without an operator every hand is answered, as before (no operator: the robot does not move).
    assert [g.name for g in one.recognize(hands, None, 0.0)] == ["stop", "ok_go", "ok_go"]


def test_a_bystanders_thumbs_up_beside_the_operator_is_never_answered() -> None:
    recognizer = HandGestureRecognizer(finger_bits(), describe=False)
    operator_hand = hand("00000", "right", at=(0.3, 0.5), size=0.06)  # a right fist: nothing
    bystander = hand("10000", "right", at=(0.8, 0.5), size=0.05)  # a thumbs-up: ok_go drives
    operator = OperatorTracker().update([operator_hand, bystander], 0.0)
    assert operator is not None and operator.handedness == "right"
    gestures = recognizer.recognize([bystander, operator_hand], operator, 0.0)
    assert "ok_go" not in [g.name for g in gestures]
    assert len(gestures) == 1  # the operator's fist


def test_nan_landmarks_in_one_of_the_pair_give_no_pair_and_no_crash() -> None:
    recognizer = HandGestureRecognizer(finger_bits(), describe=True)
    right = hand("10000", "right", at=(0.3, 0.5), size=0.06)
    broken = hand("10000", "left", at=(0.6, 0.5))
    broken.points[MP_HAND21.index("index_finger_tip")] = np.nan
    operator = OperatorTracker().update([right], 0.0)
    gestures = recognizer.recognize([broken, right], operator, 0.0)
    assert [g.name for g in gestures] == [NOTHING, "ok_go"]


def _openpose_hands(folder: Path, frames: list[dict[str, str]]) -> Path:
    """One OpenPose JSON file a frame, holding the made-up hands ``{side: code}`` (pixels of
    a 640x480 image, palms 40 px, the right hand on the image's left as a person facing
    the camera holds it, the left 5 hand sizes to its right)."""
    import json

    folder.mkdir()
    wrists = {"right": (250.0, 300.0), "left": (450.0, 300.0)}
    for index, hands in enumerate(frames):
        person: dict[str, list[float]] = {"pose_keypoints_2d": []}
        for side, code in hands.items():
            flat = synthetic_hand(code) * 40.0 * np.array([-1.0 if side == "left" else 1.0, 1.0])
            rows = np.column_stack([flat + wrists[side], np.full(len(MP_HAND21), 0.9)])
            person[f"hand_{side}_keypoints_2d"] = [round(float(v), 3) for v in rows.ravel()]
        (folder / f"frame_{index:06d}_keypoints.json").write_text(json.dumps({"people": [person]}))
    return folder


def test_wigwag_run_with_two_hands_sends_the_pairs_and_the_left_hands_commands(tmp_path: Path) -> None:
    from wigwag.cli.run import run

    script = [{"right": "10000", "left": "10000"}] * 40 + [{"left": "00000"}] * 40 + [{"right": "10000"}] * 40
    folder = _openpose_hands(tmp_path / "hands", script)
    log = tmp_path / "run.jsonl"
    common = {
        "source": str(folder),
        "hands": "finger_bits",
        "robot": "log",
        "image_size": "640x480",
        "fps": 25.0,
    }
    assert run(**common, max_hands=2, log=log) == 0
    lines = read_log(log)[:-1]
    events = [line["event"]["name"] for line in lines if line["event"]]  # type: ignore[index]
    assert list(dict.fromkeys(events)) == ["both_thumbs_up", "left:fist", "ok_go"]
    # The log names each hand answer's side: both for the pair, the hand's own otherwise.
    shown = {(g["name"], g.get("hand")) for line in lines for g in line["gestures"]}  # type: ignore[attr-defined]
    assert shown == {("both_thumbs_up", "both"), ("left:fist", "left"), ("ok_go", "right")}
    linear = [c["linear"] for line in lines for c in line["commands"] if c["type"] == "velocity"]  # type: ignore[attr-defined]
    assert max(linear) == pytest.approx(0.4) and min(linear) == pytest.approx(-0.15)
    # Looking for one hand (the default), the same frames answer as before: ok_go, nothing, ok_go.
    assert run(**common, log=tmp_path / "one.jsonl") == 0
    events = [line["event"]["name"] for line in read_log(tmp_path / "one.jsonl")[:-1] if line["event"]]  # type: ignore[index]
    assert set(events) == {"ok_go"}


# --- MediaPipe on the shared photos and videos ----------------------------------------------


def _needs(path: Path) -> None:
    if not path.exists():
        pytest.skip(f"shared data not found at {path} (see ../shared/data/SOURCES.md)")


def _photo_hands(image: np.ndarray) -> list[Skeleton]:
    from wigwag.estimators.mediapipe_solutions import MediaPipeHands
    from wigwag.types import Frame

    estimator = MediaPipeHands(max_num_hands=2, static_image_mode=True)
    try:
        return estimator.estimate(Frame(t=0.0, index=0, image=np.ascontiguousarray(image)))
    finally:
        estimator.close()


@pytest.mark.realdata
def test_the_two_thumbs_photo_gives_the_front_hand_with_its_side_and_the_pair_rule_both_thumbs() -> None:
    import cv2

    _needs(PHOTO)
    image = cv2.imread(str(PHOTO))
    table = finger_bits()
    (front,) = _photo_hands(image)  # MediaPipe misses the hand behind it, at any threshold
    # MediaPipe's own label is "Left" (it assumes a mirrored selfie); in this plain photo the
    # hand shows its palm, thumb up, forearm to the image's right: a right hand.
    assert front.handedness == "right"
    assert table.classify_skeleton(front)[0] == "ok_go"
    recognizer = HandGestureRecognizer(table, describe=False)
    operator = OperatorTracker().update([front], 0.0)
    assert [g.name for g in recognizer.recognize([front], operator, 0.0)] == ["ok_go"]
    # The hand behind, alone in the photo's left 200 pixels, is found (and labelled right too).
    (back,) = _photo_hands(image[:, :200])
    assert back.handedness == "right"
    shrink = 200 / image.shape[1]  # MediaPipe's x and depth are in the crop's widths
    scale = np.array([shrink, 1.0, shrink])
    back = Skeleton(
        MP_HAND21, back.points * scale, back.scores, handedness="left", image_size=front.image_size
    )
    assert table.two_hands is not None
    name, _, apart = two_hand_answer(table.two_hands.pairs, table.reading(back), table.reading(front))
    assert name == "both_thumbs_up"
    assert 0.3 < apart < 1.5  # the front hand half covers the one behind (0.70 measured)


def _run(video: Path, tmp_path: Path) -> list[dict[str, object]]:
    from wigwag.app import build_pipeline
    from wigwag.robots import LogRobot
    from wigwag.sources import open_source

    _needs(video)
    log = tmp_path / f"{video.stem}.jsonl"
    with open_source(str(video)) as frames:
        build_pipeline(frames, hands="finger_bits", max_hands=2, robot=LogRobot(), log=log).run()
    return read_log(log)


@pytest.mark.realdata
@pytest.mark.slow
@pytest.mark.parametrize(("name", "answer"), [("open_hand.mp4", "stop"), ("thumbs_up.mp4", "ok_go")])
def test_one_hand_in_view_gives_its_answers_and_never_a_two_hand_one(
    tmp_path: Path, name: str, answer: str
) -> None:
    lines = _run(VIDEOS / name, tmp_path)[:-1]
    answers = [g["name"] for line in lines for g in line["gestures"]]  # type: ignore[attr-defined]
    assert not [g for line in lines for g in line["gestures"] if g["recognizer"] == "two_hands"]  # type: ignore[attr-defined]
    assert answers.count(answer) > len(lines) / 3


@pytest.mark.realdata
@pytest.mark.slow
def test_the_street_sends_no_motion_with_two_hands_looked_for(tmp_path: Path) -> None:
    lines = _run(VIDEOS / "street_multi_person.avi", tmp_path)
    assert len(lines) == 205 + 1
    assert not [c for line in lines for c in line["commands"] if c["type"] == "velocity"]  # type: ignore[attr-defined]
