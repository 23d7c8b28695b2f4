"""Seed 002's finger-code recognizer: its shipped table, file errors, and golden hands."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
import pytest

from benchmarks.eval_finger_codes import EXPECTED_CODES
from wigwag.config import resolve_config
from wigwag.errors import ConfigError
from wigwag.features.hand import finger_code, finger_states, finger_states_from_angles
from wigwag.recognizers import FingerCodeRecognizer
from wigwag.skeletons import MP_HAND21
from wigwag.sources.mediapipe_text import read_landmarks_text
from wigwag.types import NOTHING, Skeleton

EXPECTED = "hand_landmarks/mediapipe_expected"

# Where each finger leaves the palm (x), in palm units, y up the hand is negative (image).
_BASES = {"index_finger": -0.45, "middle_finger": -0.15, "ring_finger": 0.15, "pinky": 0.4}


def synthetic_hand(code: str) -> np.ndarray:
    """A flat right hand (21, 2), wrist at the origin, fingers up, open where ``code`` says 1."""
    points = np.zeros((len(MP_HAND21), 2))

    def put(joint: str, x: float, y: float) -> None:
        points[MP_HAND21.index(joint)] = (x, y)

    put("thumb_cmc", -0.3, -0.2)
    put("thumb_mcp", -0.55, -0.45)
    if code[0] == "1":
        put("thumb_ip", -0.75, -0.65)
        put("thumb_tip", -0.9, -0.85)
    else:  # folded across the palm, towards the middle finger
        put("thumb_ip", -0.4, -0.7)
        put("thumb_tip", -0.1, -1.0)
    for bit, (finger, x) in zip(code[1:], _BASES.items(), strict=True):
        put(f"{finger}_mcp", x, -1.0)
        ys = (-1.4, -1.65, -1.85) if bit == "1" else (-1.3, -0.9, -0.45)  # curled back over the palm
        for joint, y in zip(("pip", "dip", "tip"), ys, strict=True):
            put(f"{finger}_{joint}", x, y)
    return points


def _rotated(points: np.ndarray, degrees: float) -> np.ndarray:
    """Turned about the wrist; positive turns the fingers from up towards the image's right."""
    a = np.radians(degrees)
    rotation = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    return points @ rotation.T


@pytest.fixture
def seed002() -> FingerCodeRecognizer:
    return FingerCodeRecognizer.load(resolve_config("finger_codes", "seed002"))


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "codes.yaml"
    path.write_text(text)
    return path


def test_the_synthetic_hands_have_the_codes_they_were_built_with() -> None:
    for code in ("11111", "00000", "01000", "10001", "01100"):
        assert finger_code(finger_states(synthetic_hand(code))) == code
        assert finger_code(finger_states_from_angles(synthetic_hand(code))) == code


def test_the_seed002_table_loads_by_name_with_its_gestures(seed002: FingerCodeRecognizer) -> None:
    assert seed002.rule == "angles_3d"
    assert seed002.table == {
        "11111": "stop",
        "10000": "ok_go",
        "11000": "scroll",
        "10001": "phone",
        "01000": "attention",
        "01100": "peace",
        "01001": "rock",
    }
    assert {"attention_left", "attention_right"} <= set(seed002.classes_)


@pytest.mark.parametrize(
    ("code", "gesture"),
    [
        ("11111", "stop"),
        ("10000", "ok_go"),
        ("11000", "scroll"),
        ("10001", "phone"),
        ("01000", "attention"),
        ("01100", "peace"),
        ("01001", "rock"),
        ("00000", NOTHING),
        ("00111", NOTHING),
    ],
)
def test_each_code_names_its_gesture_and_codes_not_in_the_table_answer_nothing(
    seed002: FingerCodeRecognizer, code: str, gesture: str
) -> None:
    name, score = seed002.classify_points(synthetic_hand(code))
    assert name == gesture
    assert score == (0.0 if gesture == NOTHING else 1.0)


def test_pointing_sideways_gives_the_persons_left_and_right(seed002: FingerCodeRecognizer) -> None:
    # In a plain camera image the person's left is the image's right (larger x).
    hand = synthetic_hand("01000")
    assert seed002.classify_points(_rotated(hand, 90.0))[0] == "attention_left"
    assert seed002.classify_points(_rotated(hand, -90.0))[0] == "attention_right"
    selfie = FingerCodeRecognizer.load(resolve_config("finger_codes", "seed002"), mirrored=True)
    assert selfie.classify_points(_rotated(hand, 90.0))[0] == "attention_right"


def test_predict_answers_a_batch_and_nan_landmarks_answer_nothing(seed002: FingerCodeRecognizer) -> None:
    broken = synthetic_hand("11111")
    broken[MP_HAND21.index("ring_finger_tip")] = np.nan
    hands = np.stack([synthetic_hand("11111"), broken, np.full((21, 2), np.nan), synthetic_hand("01100")])
    assert seed002.predict(hands).tolist() == ["stop", NOTHING, NOTHING, "peace"]


def test_a_borderline_finger_lowers_the_score(shared_data: Path) -> None:
    # The seed rule finds the thumb-up's curled index tip only 5 % inside the hand width.
    literal = FingerCodeRecognizer.load(resolve_config("finger_codes", "seed002_literal"))
    (hand,) = read_landmarks_text(shared_data / EXPECTED / "thumb_up_landmarks.pbtxt")
    name, score = literal.classify_points(hand.points)
    assert name == "ok_go"
    assert 0.0 < score < 0.5


@pytest.mark.parametrize("rule", ["seed002", "angles", "angles_3d"])
def test_mediapipe_expected_hands_give_the_seed_gestures(
    shared_data: Path, seed002: FingerCodeRecognizer, rule: Literal["seed002", "angles", "angles_3d"]
) -> None:
    recognizer = FingerCodeRecognizer(seed002.table, rule=rule, sided=seed002.sided)
    golden = {
        "thumb_up_landmarks.pbtxt": "ok_go",
        "thumb_up_rotated_landmarks.pbtxt": "ok_go",
        "victory_landmarks.pbtxt": "peace",
        "pointing_up_landmarks.pbtxt": "attention",
        "pointing_up_rotated_landmarks.pbtxt": "attention_left",
        "expected_right_up_hand_rotated_landmarks.prototxt": "stop",
        # 00000 by the angle rules is not in the table; the seed rule misreads it as 01100.
        "fist_landmarks.pbtxt": "peace" if rule == "seed002" else NOTHING,
    }
    for name, gesture in golden.items():
        (hand,) = read_landmarks_text(shared_data / EXPECTED / name)
        assert recognizer.classify_points(hand.points, handedness=hand.handedness)[0] == gesture, name


@pytest.mark.parametrize("name", EXPECTED_CODES)
def test_the_shipped_default_table_reads_mediapipes_expected_hands_right(
    shared_data: Path, seed002: FingerCodeRecognizer, name: str
) -> None:
    (hand,) = read_landmarks_text(shared_data / EXPECTED / name)
    (gesture,) = seed002.recognize(hand, 0.0)
    assert gesture.payload["code"] == EXPECTED_CODES[name]


def test_the_seeds_literal_rule_is_one_table_name_away_with_the_same_codes_and_teleop(
    shared_data: Path, seed002: FingerCodeRecognizer
) -> None:
    from wigwag.control import TeleopProfile

    literal = FingerCodeRecognizer.load(resolve_config("finger_codes", "seed002_literal"))
    assert literal.rule == "seed002"
    assert (literal.table, literal.sided) == (seed002.table, seed002.sided)
    profiles = [TeleopProfile.load(resolve_config("teleop", n)) for n in ("seed002", "seed002_literal")]
    assert profiles[0] == profiles[1]
    # The seed's own answer on MediaPipe's fist: its curled index and middle tips lie past
    # the hand width, so 01100, peace.
    (fist,) = read_landmarks_text(shared_data / EXPECTED / "fist_landmarks.pbtxt")
    (gesture,) = literal.recognize(fist, 0.0)
    assert (gesture.name, gesture.payload["code"]) == ("peace", "01100")


def test_recognize_gives_one_gesture_with_code_states_and_side(seed002: FingerCodeRecognizer) -> None:
    points = np.column_stack([_rotated(synthetic_hand("01000"), -90.0) * 0.1 + 0.5, np.zeros(21)])
    skeleton = Skeleton(layout=MP_HAND21, points=points, scores=np.ones(21), handedness="right")
    (gesture,) = seed002.recognize(skeleton, 2.5)
    assert (gesture.name, gesture.t, gesture.recognizer) == ("attention_right", 2.5, "finger_code")
    assert gesture.payload == {
        "code": "01000",
        "states": [False, True, False, False, False],
        "side": "right",
    }


def test_recognize_reports_unknown_fingers_as_none(seed002: FingerCodeRecognizer) -> None:
    points = np.column_stack([synthetic_hand("11111"), np.zeros(21)])
    points[MP_HAND21.index("thumb_tip")] = np.nan
    skeleton = Skeleton(layout=MP_HAND21, points=points, scores=np.ones(21))
    (gesture,) = seed002.recognize(skeleton, 0.0)
    assert (gesture.name, gesture.score, gesture.payload["code"]) == (NOTHING, 0.0, None)
    assert gesture.payload["states"] == [None, True, True, True, True]


def test_a_bad_code_is_reported_with_file_and_line(tmp_path: Path) -> None:
    path = _write(
        tmp_path, 'codes:\n  - code: "11111"\n    gesture: stop\n  - code: "1100"\n    gesture: two\n'
    )
    with pytest.raises(ConfigError, match=r"codes\.yaml:4: codes\[1\]\.code: String should match pattern"):
        FingerCodeRecognizer.load(path)


def test_an_unquoted_code_is_rejected_with_a_hint(tmp_path: Path) -> None:
    path = _write(tmp_path, "codes:\n  - code: 01000\n    gesture: attention\n")
    with pytest.raises(ConfigError, match=r"codes\.yaml:2: .*quote the code"):
        FingerCodeRecognizer.load(path)


def test_a_duplicate_code_is_rejected(tmp_path: Path) -> None:
    text = 'codes:\n  - code: "10000"\n    gesture: ok_go\n  - code: "10000"\n    gesture: thumb\n'
    with pytest.raises(ConfigError, match=r"codes\.yaml:1: codes: .*'10000' appears twice"):
        FingerCodeRecognizer.load(_write(tmp_path, text))


def test_an_unknown_key_and_an_unknown_rule_are_rejected(tmp_path: Path) -> None:
    text = 'rule: bends\ncodes:\n  - code: "10000"\n    gesture: ok_go\n    side: true\n'
    with pytest.raises(ConfigError) as err:
        FingerCodeRecognizer.load(_write(tmp_path, text))
    assert "codes.yaml:1: rule:" in str(err.value)
    assert "codes.yaml:5: codes[0].side: unknown key 'side' (did you mean 'sides'?)" in str(err.value)


def _assert_same_answer(recognizer: FingerCodeRecognizer, got: tuple, expected: tuple) -> None:
    """The seed rule's Python path gives numpy's bits; angles_3d's sums its three
    coordinates in another order, so its margins may differ in the last bits."""
    assert (got[0], got[3]) == (expected[0], expected[3])
    if recognizer.rule == "seed002":
        assert got[1] == expected[1]
        np.testing.assert_array_equal(got[2], expected[2])
    else:
        assert got[1] == pytest.approx(expected[1], rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(got[2], expected[2], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("table", ["seed002", "seed002_literal"])
@pytest.mark.parametrize("mirrored", [False, True])
def test_one_hand_in_python_floats_answers_as_the_numpy_rule(
    shared_data: Path, mirrored: bool, table: str
) -> None:
    # A live frame's hand (21, 3) takes the Python path; the numpy rule is its reference.
    recognizer = FingerCodeRecognizer.load(resolve_config("finger_codes", table), mirrored=mirrored)
    rows = np.loadtxt(shared_data / "hand_landmarks/kazuhito/keypoint.csv", delimiter=",")[::5, 1:]
    rng = np.random.default_rng(3)
    hands = np.concatenate([rows.reshape(-1, 21, 2), rng.normal(0, 0.05, (len(rows), 21, 1))], axis=-1)
    odd = hands[:300].copy()
    odd[::3, rng.integers(0, 21)] = np.nan  # a missing landmark: nothing
    odd[1::7, 6] = odd[1::7, 10]  # index and pinky PIP together: zero width
    odd[2::7, 0] = odd[2::7, 9]  # the wrist on the middle MCP: no palm size
    hands = np.concatenate([hands, odd, rng.random((300, 21, 3))])
    answers = set()
    for hand in hands:
        got = recognizer._one(hand)
        _assert_same_answer(recognizer, got, recognizer._answer_numpy(hand))
        answers.add(got[0])
    assert NOTHING in answers and len(answers) >= 4  # the comparison covered real gestures


@pytest.mark.parametrize("table", ["seed002", "seed002_literal"])
def test_a_skeletons_finger_code_in_python_floats_is_that_of_its_hand_points(
    shared_data: Path, table: str
) -> None:
    from wigwag.features.hand import hand_points, hand_rows

    recognizer = FingerCodeRecognizer.load(resolve_config("finger_codes", table))
    table = np.loadtxt(shared_data / "hand_landmarks/kazuhito/keypoint.csv", delimiter=",")[::7, 1:]
    rng = np.random.default_rng(4)
    answers = set()
    for row, size in zip(table, [(1280, 720), (640, 480), None] * len(table), strict=False):
        points = np.concatenate([row.reshape(21, 2) * 0.4 + 0.3, rng.normal(0, 0.05, (21, 1))], axis=1)
        points[rng.random(21) < 0.02] = np.nan
        hand = Skeleton(layout=MP_HAND21, points=points, scores=np.ones(21), image_size=size)
        np.testing.assert_array_equal(np.array(hand_rows(hand)), hand_points(hand))
        name, score = recognizer.classify_skeleton(hand)
        expected = recognizer._answer_numpy(hand_points(hand))
        assert name == expected[0]
        assert score == pytest.approx(expected[1], rel=1e-12, abs=1e-12)
        answers.add(name)
    assert NOTHING in answers and len(answers) >= 4
