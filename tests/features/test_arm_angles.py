"""Seed 000's arm angles on hand-made geometry (pixels, y down, person facing the camera)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.ulp import assert_equal_to_rounding
from wigwag import jit
from wigwag.features.arm_angles import (
    ARM_JOINT_NAMES,
    _scalar_arm_angles,
    arm_angles,
    arm_angles_from_joints,
    arm_joints_for_angles,
    arm_points,
    joint_angle,
    skeleton_arm_angles,
)
from wigwag.skeletons import BODY25, MP_POSE33
from wigwag.types import Layout, Skeleton

NECK = (0.0, 0.0)
RIGHT_SHOULDER = (-10.0, 0.0)  # the person's right is on the image's left
LEFT_SHOULDER = (10.0, 0.0)


@pytest.mark.parametrize(
    ("elbow", "expected"),
    [
        ((-10.0, 10.0), 180.0),  # arm hanging down
        ((-20.0, 0.0), 90.0),  # straight out sideways
        ((-10.0, -10.0), 0.0),  # straight up
        ((0.0, 0.0001), 270.0),  # folded back towards the neck
    ],
)
def test_right_shoulder_angle_follows_the_seed_code_convention(
    elbow: tuple[float, float], expected: float
) -> None:
    angle = joint_angle(np.array(RIGHT_SHOULDER), np.array(NECK), np.array(elbow))
    assert float(angle) == pytest.approx(expected, abs=0.01)


def test_a_straight_elbow_is_ninety_degrees() -> None:
    elbow, shoulder, wrist = np.array([-20.0, 0.0]), np.array(RIGHT_SHOULDER), np.array([-30.0, 0.0])
    assert float(joint_angle(elbow, shoulder, wrist)) == pytest.approx(90.0)


def test_a_forearm_raised_from_an_arm_held_out_is_zero_on_the_right_and_180_on_the_left() -> None:
    right = joint_angle(np.array([-20.0, 0.0]), np.array(RIGHT_SHOULDER), np.array([-20.0, -10.0]))
    left = joint_angle(np.array([20.0, 0.0]), np.array(LEFT_SHOULDER), np.array([20.0, -10.0]))
    assert float(right) % 360 == pytest.approx(0.0, abs=1e-9)
    assert float(left) == pytest.approx(180.0)


def test_left_arm_angles_mirror_the_right_ones() -> None:
    right = arm_joints_for_angles(np.array([135.0, 60.0, 0.0, 0.0]))
    mirrored = right.copy()
    mirrored[:, 0] *= -1
    # Swap sides so the mirrored right arm becomes the left arm.
    mirrored = mirrored[[0, 4, 5, 6, 1, 2, 3]]
    angles = arm_angles_from_joints(mirrored)
    assert angles[2] == pytest.approx((180 - 135) % 360)
    assert angles[3] == pytest.approx((180 - 60) % 360)


def test_joint_angle_of_a_zero_length_ray_or_nan_point_is_nan() -> None:
    assert np.isnan(joint_angle(np.zeros(2), np.zeros(2), np.ones(2)))
    assert np.isnan(joint_angle(np.zeros(2), np.array([np.nan, 1.0]), np.ones(2)))


@pytest.mark.parametrize(
    "angles", [(90, 0, 90, 180), (170, 210, 10, 330), (30, 355, 150, 185), (135, 90, 45, 90)]
)
def test_joints_for_angles_inverts_the_angles(angles: tuple[float, ...]) -> None:
    joints = arm_joints_for_angles(np.array(angles, dtype=float))
    assert arm_angles_from_joints(joints) == pytest.approx(np.array(angles, dtype=float) % 360, abs=1e-6)


def _skeleton(pixels: dict[str, tuple[float, float]], layout: Layout, size: tuple[int, int]) -> Skeleton:
    points = np.full((len(layout), 3), np.nan)
    for name, (x, y) in pixels.items():
        points[layout.index(name)] = (x / size[0], y / size[1], 0.0)
    return Skeleton(layout, points, np.ones(len(layout)), image_size=size)


def test_angles_are_computed_in_pixels_not_in_normalised_coordinates() -> None:
    # A wide image: a 45-degree arm in pixels is far from 45 degrees in normalised units.
    size = (1280, 720)
    joints = arm_joints_for_angles(
        np.array([135.0, 90.0, 45.0, 90.0]), neck=(640, 200), half_shoulder_width=60
    )
    pixels = {name: (float(x), float(y)) for name, (x, y) in zip(ARM_JOINT_NAMES, joints, strict=True)}
    skeleton = _skeleton(pixels, BODY25, size)
    assert arm_angles(skeleton) == pytest.approx([135.0, 90.0, 45.0, 90.0], abs=1e-6)


def test_a_layout_without_a_neck_gets_the_midpoint_of_the_shoulders() -> None:
    size = (640, 480)
    body = {
        "right_shoulder": (300.0, 200.0),
        "left_shoulder": (340.0, 200.0),
        "right_elbow": (270.0, 200.0),
        "right_wrist": (240.0, 200.0),
        "left_elbow": (340.0, 230.0),
        "left_wrist": (340.0, 260.0),
    }
    angles = arm_angles(_skeleton(body, MP_POSE33, size))
    assert angles == pytest.approx([90.0, 90.0, 0.0, 90.0], abs=1e-6)


def test_a_missing_wrist_makes_only_its_elbow_angle_nan() -> None:
    size = (640, 480)
    body = {
        "neck": (320.0, 200.0),
        "right_shoulder": (300.0, 200.0),
        "right_elbow": (270.0, 200.0),
        "left_shoulder": (340.0, 200.0),
        "left_elbow": (340.0, 230.0),
        "left_wrist": (340.0, 260.0),
    }
    angles = arm_angles(_skeleton(body, BODY25, size))
    assert np.isnan(angles[1])
    assert not np.isnan(angles[[0, 2, 3]]).any()


@pytest.mark.jit
def test_the_compiled_and_scalar_arm_angles_are_the_numpy_ones_to_rounding() -> None:
    rng = np.random.default_rng(11)
    points = rng.normal(0.0, 100.0, (5000, 7, 2))
    points[::7, 3] = points[::7, 2]  # a zero-length forearm: NaN
    points[::11] = np.round(points[::11] / 10)  # exact right angles and straight arms
    points[rng.random(points.shape) < 0.02] = np.nan
    compiled = arm_angles_from_joints(points)
    with jit.disabled():
        reference = arm_angles_from_joints(points)
    assert_equal_to_rounding(compiled, reference)
    assert_equal_to_rounding(np.array(_scalar_arm_angles(points.tolist())), reference)
    assert np.isnan(compiled).any() and compiled.shape == (5000, 4)
    assert_equal_to_rounding(arm_angles_from_joints(points[0]), reference[0])  # one frame (7, 2)


@pytest.mark.parametrize("layout", [MP_POSE33, BODY25, Layout("no_arms", ("nose", "left_shoulder"))])
def test_one_skeletons_image_angles_are_those_of_its_arm_points_bit_for_bit(layout: Layout) -> None:
    # MP_POSE33 has no neck (the shoulders' midpoint stands in), BODY25 has one, and a
    # layout without arms gives NaN: the per-frame Python path must agree on all three.
    rng = np.random.default_rng(5)
    for size in ((1280, 720), None):
        for _ in range(200):
            points = rng.random((len(layout), 3))
            points[rng.random(len(layout)) < 0.1] = np.nan
            skeleton = Skeleton(layout=layout, points=points, scores=np.ones(len(layout)), image_size=size)
            expected = arm_angles_from_joints(arm_points(skeleton))
            np.testing.assert_array_equal(skeleton_arm_angles(skeleton), expected)
