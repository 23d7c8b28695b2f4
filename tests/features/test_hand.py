"""Hand features on real landmarks: Takahashi's vector, the shape vector, finger states, and
the reader of MediaPipe's protobuf text files they come from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.ulp import assert_equal_to_rounding
from wigwag import jit
from wigwag.errors import SourceError
from wigwag.features.hand import (
    FEATURE_SETS,
    SHAPE_FEATURE_NAMES,
    _scalar_shape,
    angles_3d_margins_of_one,
    feature_vector,
    finger_code,
    finger_margins,
    finger_states,
    finger_states_from_angles,
    hand_points,
    hand_shape_features,
    palm_facing,
    palm_size,
    pointing_side,
    states_from_margins,
    takahashi_features,
)
from wigwag.skeletons import MP_HAND21, MP_POSE33
from wigwag.sources.mediapipe_text import read_landmarks_text
from wigwag.types import Skeleton

EXPECTED = "hand_landmarks/mediapipe_expected"

#: MediaPipe's expected landmarks → (seed 002 rule, angle rule) codes, thumb first.
#: The seed rule calls the fist 01100: its curled index and middle tips lie a little more
#: than the PIP-to-PIP hand width from the wrist. The angle rule sees the folded PIPs.
CODES = {
    "thumb_up_landmarks.pbtxt": ("10000", "10000"),
    "thumb_up_rotated_landmarks.pbtxt": ("10000", "10000"),
    "fist_landmarks.pbtxt": ("01100", "00000"),
    "victory_landmarks.pbtxt": ("01100", "01100"),
    "pointing_up_landmarks.pbtxt": ("01000", "01000"),
    "pointing_up_rotated_landmarks.pbtxt": ("01000", "01000"),
    # Open hands, palm to the camera, fingers up or down, upright or turned 90 degrees.
    **{
        f"expected_{side}_{way}_hand{rot}_landmarks.prototxt": ("11111", "11111")
        for side in ("left", "right")
        for way in ("up", "down")
        for rot in ("", "_rotated")
        if not (side == "left" and rot)
    },
}

#: File → (layout name, handedness) of every skeleton it holds, in order.
CONTENTS: dict[str, list[tuple[str, str | None]]] = {
    **{name: [("MP_HAND21", "left")] for name in CODES if name.endswith(".pbtxt")},
    **{name: [("MP_HAND21", None)] for name in CODES if name.endswith(".prototxt")},
    "pose_landmarks.pbtxt": [("MP_POSE33", None)],
    "expected_pose_landmarks.prototxt": [("MP_POSE33", None)],
    "male_full_height_hands_result_cpu.pbtxt": [
        ("MP_POSE33", None),
        ("MP_HAND21", "left"),
        ("MP_HAND21", "right"),
    ],
    "hand_detector_result_one_hand.pbtxt": [],
    "hand_detector_result_one_hand_rotated.pbtxt": [],
    "hand_detector_result_two_hands.pbtxt": [],
}


def _hand(shared_data: Path, name: str) -> Skeleton:
    (hand,) = read_landmarks_text(shared_data / EXPECTED / name)
    return hand


def _kazuhito_rows(shared_data: Path, count: int = 40) -> np.ndarray:
    table = np.loadtxt(shared_data / "hand_landmarks/kazuhito/keypoint.csv", delimiter=",")
    return table[np.linspace(0, len(table) - 1, count).astype(int), 1:]


def _similarity(points: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(-np.pi, np.pi)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return rng.uniform(0.2, 5.0) * points @ rotation.T + rng.uniform(-3.0, 3.0, size=2)


# -- Takahashi -------------------------------------------------------------------------------


def test_takahashi_features_return_kazuhito_rows_unchanged(shared_data: Path) -> None:
    rows = _kazuhito_rows(shared_data)
    np.testing.assert_allclose(takahashi_features(rows.reshape(-1, 21, 2)), rows, atol=1e-12)


def test_takahashi_features_ignore_scale_and_translation(shared_data: Path) -> None:
    points = _kazuhito_rows(shared_data).reshape(-1, 21, 2)
    moved = 37.5 * points + np.array([120.0, -40.0])
    np.testing.assert_allclose(takahashi_features(moved), takahashi_features(points), atol=1e-12)


def test_takahashi_features_of_a_hand_with_a_missing_landmark_are_nan(shared_data: Path) -> None:
    points = _kazuhito_rows(shared_data, 2).reshape(-1, 21, 2)
    points[0, MP_HAND21.index("ring_finger_tip")] = np.nan
    features = takahashi_features(points)
    assert np.isnan(features[0]).all()
    assert np.isfinite(features[1]).all()


# -- shape features --------------------------------------------------------------------------


def test_shape_features_are_free_of_scale_translation_and_rotation(shared_data: Path) -> None:
    rng = np.random.default_rng(7)
    hands = [hand_points(_hand(shared_data, name))[:, :2] for name in CODES]
    hands += list(_kazuhito_rows(shared_data).reshape(-1, 21, 2))
    for points in hands:
        expected = hand_shape_features(points)
        for _ in range(3):
            np.testing.assert_allclose(hand_shape_features(_similarity(points, rng)), expected, atol=1e-9)


def test_a_mirrored_left_hand_has_the_features_of_the_right_hand(shared_data: Path) -> None:
    right = hand_points(_hand(shared_data, "victory_landmarks.pbtxt"))
    left = right * np.array([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(
        hand_shape_features(left, handedness="left"), hand_shape_features(right, handedness="right")
    )
    np.testing.assert_allclose(palm_facing(left, handedness="left"), palm_facing(right, handedness="right"))
    unmirrored = palm_facing(left, handedness="left", mirror_left=False)
    assert unmirrored[0] == pytest.approx(-palm_facing(right)[0])


def test_the_palm_term_says_which_side_of_the_hand_faces_the_camera(shared_data: Path) -> None:
    # MediaPipe's right_hands.jpg shows palms; its left_hands.jpg is the same photo flipped.
    for name in CODES:
        if name.startswith("expected_"):
            side = "left" if "_left_" in name else "right"
            assert palm_facing(hand_points(_hand(shared_data, name)), handedness=side)[0] > 0.2, name


def test_shape_features_work_batched_on_2d_and_3d_input(shared_data: Path) -> None:
    hands = np.stack([hand_points(_hand(shared_data, name)) for name in CODES])
    batched = hand_shape_features(hands[None])
    assert batched.shape == (1, len(CODES), len(SHAPE_FEATURE_NAMES))
    np.testing.assert_allclose(batched[0], hand_shape_features(hands[..., :2]))
    assert palm_size(hands).shape == (len(CODES),)


def test_a_missing_tip_makes_only_the_features_that_use_it_nan(shared_data: Path) -> None:
    points = hand_points(_hand(shared_data, "victory_landmarks.pbtxt"))
    points[MP_HAND21.index("pinky_tip")] = np.nan
    features = dict(zip(SHAPE_FEATURE_NAMES, hand_shape_features(points), strict=True))
    assert np.isnan(features["bend_pinky_dip"]) and np.isnan(features["pinky_tip_to_wrist"])
    assert np.isfinite(features["bend_pinky_pip"]) and np.isfinite(palm_facing(points)[0])


def test_feature_vector_concatenates_the_named_sets_in_order(shared_data: Path) -> None:
    points = hand_points(_hand(shared_data, "fist_landmarks.pbtxt"))
    both = feature_vector(points, ["shape", "takahashi"], handedness="left")
    assert both.shape == (len(SHAPE_FEATURE_NAMES) + 42,)
    np.testing.assert_allclose(
        both[: len(SHAPE_FEATURE_NAMES)], hand_shape_features(points, handedness="left")
    )
    assert set(FEATURE_SETS) == {"takahashi", "shape", "palm"}


def test_feature_vector_lists_the_known_sets_for_an_unknown_name() -> None:
    with pytest.raises(KeyError, match="known: takahashi, shape"):
        feature_vector(np.zeros((21, 2)), ["takahashi", "fingers"])


# -- finger states ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(CODES))
def test_both_finger_state_rules_give_the_expected_code(shared_data: Path, name: str) -> None:
    points = hand_points(_hand(shared_data, name))
    seed, angles = CODES[name]
    assert finger_code(finger_states(points)) == seed
    assert finger_code(finger_states_from_angles(points)) == angles


def test_the_holistic_hands_are_open_by_both_rules(shared_data: Path) -> None:
    skeletons = read_landmarks_text(shared_data / EXPECTED / "male_full_height_hands_result_cpu.pbtxt")
    for hand in skeletons[1:]:
        assert finger_code(finger_states(hand_points(hand))) == "11111"
        assert finger_code(finger_states_from_angles(hand_points(hand))) == "11111"


@pytest.mark.parametrize("name", sorted(CODES))
def test_the_3d_angle_rule_gives_the_angle_rules_code_on_mediapipes_expected_hands(
    shared_data: Path, name: str
) -> None:
    points = hand_points(_hand(shared_data, name))
    margins = finger_margins(points, rule="angles_3d")
    assert finger_code(states_from_margins(margins)) == CODES[name][1]
    # One hand in Python floats: the same margins, but for the order of the sums.
    np.testing.assert_allclose(angles_3d_margins_of_one(points.tolist()), margins, rtol=1e-12, atol=1e-12)


def test_the_3d_angle_rule_without_depth_is_the_angle_rule(shared_data: Path) -> None:
    hands = _kazuhito_rows(shared_data, 200).reshape(-1, 21, 2)
    np.testing.assert_allclose(
        finger_margins(hands, rule="angles_3d"), finger_margins(hands, rule="angles"), rtol=1e-12, atol=1e-12
    )
    flat = np.concatenate([hands, np.zeros((*hands.shape[:2], 1))], axis=-1)
    np.testing.assert_allclose(
        finger_margins(flat, rule="angles_3d"), finger_margins(hands, rule="angles"), rtol=1e-12, atol=1e-12
    )


def test_finger_states_of_a_missing_finger_are_nan_and_give_no_code(shared_data: Path) -> None:
    points = hand_points(_hand(shared_data, "victory_landmarks.pbtxt"))
    points[MP_HAND21.index("middle_finger_tip")] = np.nan
    by_3d_angles = states_from_margins(finger_margins(points, rule="angles_3d"))
    for states in (finger_states(points), finger_states_from_angles(points), by_3d_angles):
        assert np.isnan(states[2]) and not np.isnan(states[[0, 1, 3, 4]]).any()
        assert finger_code(states) is None
    one = angles_3d_margins_of_one(points.tolist())
    assert np.isnan(one[2]) and not np.isnan(np.array(one)[[0, 1, 3, 4]]).any()


def test_the_rotated_pointing_hand_points_sideways_and_the_upright_one_does_not(shared_data: Path) -> None:
    # Rotated, the index tip has the largest x: the image's right, the person's left.
    rotated = hand_points(_hand(shared_data, "pointing_up_rotated_landmarks.pbtxt"))
    assert pointing_side(rotated) == "left"
    assert pointing_side(rotated, mirrored=True) == "right"
    assert pointing_side(hand_points(_hand(shared_data, "pointing_up_landmarks.pbtxt"))) is None


# -- MediaPipe text files --------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(CONTENTS))
def test_each_mediapipe_text_file_reads_into_its_hands_and_poses(shared_data: Path, name: str) -> None:
    skeletons = read_landmarks_text(shared_data / EXPECTED / name)
    assert [(s.layout.name, s.handedness) for s in skeletons] == CONTENTS[name]
    for skeleton in skeletons:
        assert skeleton.points.shape == (len(skeleton.layout), 3)
        assert np.isfinite(skeleton.points).all() and skeleton.image_size is None
        assert ((skeleton.scores > 0) & (skeleton.scores <= 1)).all()


def test_every_landmark_file_in_the_folder_is_covered(shared_data: Path) -> None:
    files = {p.name for p in (shared_data / EXPECTED).iterdir() if p.suffix in (".pbtxt", ".prototxt")}
    assert files == set(CONTENTS)


def test_detection_results_carry_world_landmarks_and_a_flipped_label_gives_the_right_hand(
    shared_data: Path,
) -> None:
    path = shared_data / EXPECTED / "thumb_up_landmarks.pbtxt"
    (hand,) = read_landmarks_text(path)
    assert hand.world is not None and hand.world.shape == (21, 3)
    assert hand.points[0, 0] == pytest.approx(0.6387502)  # the first landmark's x, as written
    (as_labelled,) = read_landmarks_text(path, mirrored=True)
    assert as_labelled.handedness == "right"  # MediaPipe's own label


def test_a_pose_file_reads_visibility_as_scores(shared_data: Path) -> None:
    (pose,) = read_landmarks_text(shared_data / EXPECTED / "pose_landmarks.pbtxt")
    assert pose.layout == MP_POSE33
    assert pose.scores[0] == pytest.approx(0.99998844)


@pytest.mark.parametrize(
    "text",
    [
        "landmark {\n  x: 0.1\n  y:\n}\n",
        "landmarks { landmark { x: 0.1 }",
        "landmark { x: 0.1 } }",
        "landmark { x: 0.1 y: 0.2 }",
        "landmark { x: left }",
    ],
)
def test_malformed_text_raises_a_source_error_naming_the_file(tmp_path: Path, text: str) -> None:
    path = tmp_path / "broken.pbtxt"
    path.write_text(text)
    with pytest.raises(SourceError, match=r"broken\.pbtxt"):
        read_landmarks_text(path)


def test_a_missing_file_raises_a_source_error(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match=r"absent\.pbtxt"):
        read_landmarks_text(tmp_path / "absent.pbtxt")


@pytest.mark.jit
def test_the_compiled_and_scalar_shape_features_are_the_numpy_ones_to_rounding() -> None:
    rng = np.random.default_rng(4)
    hands = rng.normal(0.5, 0.2, (5000, 21, 3))
    hands[::9, 6] = hands[::9, 5]  # a zero-length segment: a straight joint, both forms
    hands[::13] = np.round(hands[::13] * 10) / 10  # -0.0 products and exact collinear fingers
    hands[::17, 9] = hands[::17, 0]  # palm size 0: the lengths are NaN
    hands[rng.random(hands.shape) < 0.01] = np.nan
    compiled = hand_shape_features(hands)
    with jit.disabled():
        reference = hand_shape_features(hands)
    assert_equal_to_rounding(compiled, reference)
    assert_equal_to_rounding(np.array(_scalar_shape(hands[..., :2].tolist())), reference)
    assert_equal_to_rounding(hand_shape_features(hands[1, :, :2]), reference[1])  # one hand (21, 2)
