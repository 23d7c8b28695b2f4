from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wigwag.features.sequence import (
    ARM_SEQUENCE_FEATURE_NAMES,
    NATOPS_FEATURE_NAMES,
    VectorQuantizer,
    arm_sequence_features,
    discretise,
    drop_near_duplicates,
    history_features,
    natops_features,
    resample,
    rotation_between,
)
from wigwag.learn.sequences import read_point_history_csv, read_ts
from wigwag.skeletons import MP_HAND21, MP_POSE33

_S45 = np.sqrt(0.5)


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """v rotated by unit quaternion q = (w, x, y, z)."""
    w, u = q[..., :1], q[..., 1:]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def _pose(**points: tuple[float, float, float]) -> np.ndarray:
    world = np.full((len(MP_POSE33), 3), np.nan)
    for name, xyz in points.items():
        world[MP_POSE33.index(name)] = xyz
    return world


# MediaPipe world axes (x right in the image, y down, z away from the camera), person facing
# the camera: their left is +x. Left arm held out sideways with the forearm raised at a right
# angle; right arm hanging straight down.
_BODY = _pose(
    left_shoulder=(0.2, -0.5, 0.0),
    right_shoulder=(-0.2, -0.5, 0.0),
    left_hip=(0.2, 0.0, 0.0),
    right_hip=(-0.2, 0.0, 0.0),
    left_elbow=(0.5, -0.5, 0.0),
    left_wrist=(0.5, -0.8, 0.0),
    right_elbow=(-0.2, -0.2, 0.0),
    right_wrist=(-0.2, 0.1, 0.0),
)


def _named(features: np.ndarray) -> dict[str, float]:
    return dict(zip(ARM_SEQUENCE_FEATURE_NAMES, features.tolist(), strict=True))


def test_arm_angles_of_a_right_angled_elbow_and_a_hanging_arm() -> None:
    f = _named(arm_sequence_features(_BODY, MP_POSE33))
    assert f["left_elbow_angle"] == pytest.approx(90.0)
    assert f["left_shoulder_angle"] == pytest.approx(180.0)
    assert f["left_shoulder_hip_angle"] == pytest.approx(90.0)
    assert f["right_elbow_angle"] == pytest.approx(180.0)
    assert f["right_shoulder_angle"] == pytest.approx(90.0)
    assert f["right_shoulder_hip_angle"] == pytest.approx(0.0, abs=1e-6)


def test_arm_quaternions_are_the_documented_rotations_in_torso_coordinates() -> None:
    f = _named(arm_sequence_features(_BODY, MP_POSE33))

    def q(prefix: str) -> list[float]:
        return [f[f"{prefix}_{c}"] for c in ("qw", "qx", "qy", "qz")]

    # Torso axes: x left, y up, z forward. Hanging down = 90° about the left axis.
    np.testing.assert_allclose(q("right_shoulder"), [_S45, _S45, 0, 0], atol=1e-12)
    np.testing.assert_allclose(q("right_elbow"), [1, 0, 0, 0], atol=1e-12)
    # Held out to the left = 90° about up; forearm raised = 90° about forward from the upper arm.
    np.testing.assert_allclose(q("left_shoulder"), [_S45, 0, _S45, 0], atol=1e-12)
    np.testing.assert_allclose(q("left_elbow"), [_S45, 0, 0, _S45], atol=1e-12)


def test_arm_features_do_not_depend_on_where_the_person_stands_or_faces() -> None:
    angle = np.radians(70.0)
    turn = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    moved = _BODY @ turn.T + np.array([1.0, -2.0, 3.0])
    frames = np.stack([_BODY, moved])
    features = arm_sequence_features(frames, MP_POSE33)
    assert features.shape == (2, len(ARM_SEQUENCE_FEATURE_NAMES))
    np.testing.assert_allclose(features[1], features[0], atol=1e-9)


def test_arm_features_are_nan_for_a_missing_joint_and_refuse_a_layout_without_arms() -> None:
    body = _BODY.copy()
    body[MP_POSE33.index("left_wrist")] = np.nan
    f = _named(arm_sequence_features(body, MP_POSE33))
    assert np.isnan(f["left_elbow_angle"]) and np.isnan(f["left_elbow_qw"])
    assert not np.isnan(f["left_shoulder_qw"]) and not np.isnan(f["right_elbow_angle"])
    with pytest.raises(KeyError, match="lacks"):
        arm_sequence_features(np.zeros((21, 3)), MP_HAND21)


def test_rotation_between_gives_unit_quaternions_that_turn_start_into_end() -> None:
    rng = np.random.default_rng(1)
    start, end = rng.normal(size=(200, 3)), rng.normal(size=(200, 3))
    q = rotation_between(start, end)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0)
    assert (q[:, 0] >= 0).all()
    unit = end / np.linalg.norm(end, axis=-1, keepdims=True)
    np.testing.assert_allclose(
        _rotate(q, start / np.linalg.norm(start, axis=-1, keepdims=True)), unit, atol=1e-12
    )


def test_rotation_between_opposite_directions_is_a_half_turn() -> None:
    q = rotation_between(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -2.0]))
    assert q[0] == 0.0 and np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(_rotate(q, np.array([0.0, 0.0, 1.0])), [0, 0, -1], atol=1e-12)
    assert np.isnan(rotation_between(np.zeros(3), np.ones(3))).all()


def test_natops_features_from_hand_made_points() -> None:
    # Points in NATOPS' order: hand tips, elbows, wrists, thumbs (left, right).
    points = np.zeros((8, 3))
    points[2], points[4], points[0] = (0, 0, 0), (0, 0, -1), (0, 1, -1)  # left: wrist bent 90°
    points[3], points[5], points[1] = (1, 0, 0), (1, -1, 0), (1, -2, 0)  # right: straight, down
    f = dict(zip(NATOPS_FEATURE_NAMES, natops_features(points.reshape(24)).tolist(), strict=True))
    assert f["left_wrist_angle"] == pytest.approx(90.0)
    assert f["right_wrist_angle"] == pytest.approx(180.0)
    # The left forearm points forward (-z): no rotation from the reference.
    assert [f[f"left_forearm_{c}"] for c in ("qw", "qx", "qy", "qz")] == pytest.approx([1, 0, 0, 0])


def test_natops_features_on_the_real_training_set_are_finite_unit_quaternions(shared_data: Path) -> None:
    data = read_ts(shared_data / "sequences/natops/NATOPS_TRAIN.ts")
    features = natops_features(data.X)
    assert features.shape == (len(data.X), 18)
    assert np.isfinite(features).all()
    for side in range(2):
        for start in (1, 5):
            quats = features[:, side * 9 + start : side * 9 + start + 4]
            np.testing.assert_allclose(np.linalg.norm(quats, axis=-1), 1.0)
            assert (quats[:, 0] >= 0).all()


def test_history_features_reproduce_a_kazuhito_row_from_pixel_points(shared_data: Path) -> None:
    data = read_point_history_csv(shared_data / "hand_landmarks/kazuhito/point_history.csv")
    row = data.sequences()[1000]
    # Kazuhito's camera was 960 x 540: every value is a whole number of pixels over that.
    size = np.array([960.0, 540.0])
    pixels = np.array([412.0, 233.0]) + np.round(row * size)
    # The file keeps 9 decimals.
    np.testing.assert_allclose(history_features(pixels[:, None, :], image_size=(960, 540)), row, atol=1e-9)
    np.testing.assert_allclose(history_features(pixels / size), row, atol=1e-9)


def test_history_features_reproduce_a_five_finger_row(shared_data: Path) -> None:
    data = read_point_history_csv(shared_data / "hand_landmarks/asl_jjocram/dynamic/point_history.csv")
    row = data.sequences()[7]
    tips = 0.4 + row.reshape(16, 5, 2)  # image-normalised points, thumb tip of frame 0 at (0.4, 0.4)
    np.testing.assert_allclose(history_features(tips), row, atol=1e-12)


def test_drop_near_duplicates_compares_with_the_last_kept_frame() -> None:
    seq = np.array([[0.0], [0.06], [0.12], [0.2], [0.5], [0.55]])
    np.testing.assert_array_equal(drop_near_duplicates(seq, 0.1), [[0.0], [0.12], [0.5]])
    # A distance equal to epsilon is dropped, as in the seed; NaN frames go.
    np.testing.assert_array_equal(
        drop_near_duplicates(np.array([0.0, 0.5, np.nan, 1.5]), 0.5), [[0.0], [1.5]]
    )


def test_resample_gives_exactly_t_frames_and_keeps_the_endpoints() -> None:
    seq = np.column_stack([np.arange(7.0), np.arange(7.0) ** 2])
    for T in (1, 4, 7, 60):
        out = resample(seq, T)
        assert out.shape == (T, 2)
        np.testing.assert_array_equal(out[0], seq[0])
        if T > 1:
            np.testing.assert_array_equal(out[-1], seq[-1])
    np.testing.assert_allclose(resample(seq, 13)[:, 0], np.linspace(0, 6, 13))
    np.testing.assert_array_equal(resample(np.array([[2.0, 3.0]]), 3), [[2, 3]] * 3)
    with pytest.raises(ValueError, match="cannot resample"):
        resample(np.empty((0, 2)), 5)


def test_discretise_removes_a_still_start_then_resamples() -> None:
    seq = np.concatenate([np.zeros((20, 2)), np.linspace([0, 0], [1, 2], 11)[1:]])
    out = discretise(seq, epsilon=0.01, T=21)
    assert out.shape == (21, 2)
    np.testing.assert_allclose(out, np.linspace([0, 0], [1, 2], 21), atol=1e-12)


def _blobs() -> np.ndarray:
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 5.0]])
    return np.concatenate([c + 0.1 * rng.normal(size=(30, 2)) for c in centres])


def test_vector_quantizer_gives_one_symbol_per_cluster_deterministically() -> None:
    X = _blobs()
    symbols = VectorQuantizer(n_symbols=3).fit(X).transform(X)
    assert symbols.shape == (90,) and symbols.dtype.kind == "i"
    assert [len(set(symbols[i : i + 30].tolist())) for i in (0, 30, 60)] == [1, 1, 1]
    assert len(set(symbols.tolist())) == 3
    np.testing.assert_array_equal(VectorQuantizer(n_symbols=3).fit_transform(X), symbols)


def test_vector_quantizer_round_trips_through_an_npz_without_pickle(tmp_path: Path) -> None:
    X = _blobs()
    quantizer = VectorQuantizer(n_symbols=3, random_state=4).fit(X)
    np.savez(tmp_path / "vq.npz", **quantizer.to_arrays())
    with np.load(tmp_path / "vq.npz", allow_pickle=False) as saved:
        restored = VectorQuantizer.from_arrays(dict(saved))
    assert (restored.n_symbols, restored.random_state) == (3, 4)
    np.testing.assert_array_equal(restored.transform(X), quantizer.transform(X))


def test_vector_quantizer_refuses_nan_and_too_few_frames() -> None:
    with pytest.raises(ValueError, match="finite"):
        VectorQuantizer(n_symbols=2).fit(np.array([[0.0], [np.nan], [1.0]]))
    with pytest.raises(ValueError, match="cannot make"):
        VectorQuantizer(n_symbols=5).fit(np.zeros((3, 2)))
