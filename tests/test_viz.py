from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from wigwag import viz
from wigwag.errors import WigwagError
from wigwag.skeletons import MP_POSE33
from wigwag.types import Command, Event, Gesture, NavigateTo, Publish, Skeleton, Stop, Velocity
from wigwag.viz import OverlayInfo, WindowSink, blank_canvas, describe_command, draw_overlay

# A person facing the camera with the right arm raised sideways and the left arm down.
_POSE = {
    "nose": (0.50, 0.22),
    "left_eye": (0.52, 0.20),
    "right_eye": (0.48, 0.20),
    "left_ear": (0.54, 0.21),
    "right_ear": (0.46, 0.21),
    "left_shoulder": (0.58, 0.33),
    "right_shoulder": (0.42, 0.33),
    "left_elbow": (0.62, 0.47),
    "right_elbow": (0.30, 0.30),
    "left_wrist": (0.63, 0.60),
    "right_wrist": (0.20, 0.18),
    "left_index": (0.63, 0.64),
    "right_index": (0.18, 0.14),
    "left_hip": (0.56, 0.60),
    "right_hip": (0.44, 0.60),
    "left_knee": (0.57, 0.75),
    "right_knee": (0.43, 0.75),
    "left_ankle": (0.58, 0.90),
    "right_ankle": (0.42, 0.90),
    "left_heel": (0.57, 0.92),
    "right_heel": (0.43, 0.92),
    "left_foot_index": (0.61, 0.93),
    "right_foot_index": (0.39, 0.93),
}


def _skeleton(missing: tuple[str, ...] = (), shift: float = 0.0) -> Skeleton:
    points = np.full((len(MP_POSE33), 3), np.nan)
    for name, (x, y) in _POSE.items():
        if name not in missing:
            points[MP_POSE33.index(name)] = (x + shift, y, 0.0)
    return Skeleton(layout=MP_POSE33, points=points, scores=np.ones(len(MP_POSE33)))


def _pixel(name: str, width: int = 640, height: int = 480) -> tuple[int, int]:
    x, y = _POSE[name]
    return round(x * width), round(y * height)


def _patch(image: np.ndarray, centre: tuple[int, int], half: int = 4) -> np.ndarray:
    x, y = centre
    return image[y - half : y + half + 1, x - half : x + half + 1]


def _full_info() -> OverlayInfo:
    return OverlayInfo(
        skeleton=_skeleton(),
        others=(_skeleton(shift=0.3),),
        angles={
            "right_shoulder": 92.3,
            "right_elbow": 171.0,
            "left_shoulder": 12.0,
            "left_elbow": float("nan"),
        },
        gestures=(
            Gesture("turn_left", 0.12, 1.0, "templates"),
            Gesture("forward", 0.91, 1.0, "templates"),
            Gesture("stop", 0.35, 1.0, "fingers"),
        ),
        event=Event("forward", t=1.0, since=0.4, score=0.91),
        commands=(Velocity(0.3, 0.0),),
        fps=29.7,
        minimap=np.full((90, 120, 3), (60, 120, 60), dtype=np.uint8),
        banner="SYNTHETIC OPERATOR",
        status="operator tracked (id 1)",
    )


def test_overlay_returns_a_new_image_of_the_same_shape_and_leaves_the_input_untouched() -> None:
    image = blank_canvas(640, 480)
    before = image.copy()
    out = draw_overlay(image, _full_info())
    assert out.shape == image.shape and out.dtype == np.uint8
    assert out is not image and not np.shares_memory(out, image)
    np.testing.assert_array_equal(image, before)
    assert not np.array_equal(out, before)


def test_overlay_reads_at_small_and_large_sizes() -> None:
    for width, height in ((320, 240), (1280, 720)):
        out = draw_overlay(blank_canvas(width, height), _full_info())
        assert out.shape == (height, width, 3)


def test_drawing_a_skeleton_changes_pixels_near_its_joints() -> None:
    canvas = blank_canvas(640, 480)
    without = draw_overlay(canvas, OverlayInfo(skeleton=None))
    with_skeleton = draw_overlay(canvas, OverlayInfo(skeleton=_skeleton()))
    for joint in ("left_wrist", "right_elbow", "left_knee", "right_ankle"):
        assert not np.array_equal(_patch(with_skeleton, _pixel(joint)), _patch(without, _pixel(joint))), joint


def test_left_and_right_limbs_are_drawn_in_different_colours() -> None:
    out = draw_overlay(blank_canvas(640, 480), OverlayInfo(skeleton=_skeleton()))
    left = out[_pixel("left_knee")[1], _pixel("left_knee")[0]]
    right = out[_pixel("right_knee")[1], _pixel("right_knee")[0]]
    assert not np.array_equal(left, right)


def test_nan_joints_do_not_crash_and_draw_nothing_there() -> None:
    canvas = blank_canvas(640, 480)
    out = draw_overlay(canvas, OverlayInfo(skeleton=_skeleton(missing=("right_wrist", "right_index"))))
    wrist = _pixel("right_wrist")
    np.testing.assert_array_equal(_patch(out, wrist, 6), _patch(canvas, wrist, 6))

    all_missing = _skeleton(missing=tuple(_POSE))
    angles = {"left_knee": 90.0}
    nobody = OverlayInfo(skeleton=all_missing, others=(all_missing,), angles=angles)
    np.testing.assert_array_equal(
        draw_overlay(canvas, nobody), draw_overlay(canvas, OverlayInfo(skeleton=None, angles=angles))
    )


def test_angles_are_drawn_next_to_their_joints_even_when_nan() -> None:
    canvas = blank_canvas(640, 480)
    plain = draw_overlay(canvas, OverlayInfo(skeleton=_skeleton()))
    labelled = draw_overlay(
        canvas, OverlayInfo(skeleton=_skeleton(), angles={"left_knee": 170.0, "right_knee": float("nan")})
    )
    for joint in ("left_knee", "right_knee"):
        x, y = _pixel(joint)
        near = (slice(y - 20, y + 20), slice(x - 80, x + 80))
        assert not np.array_equal(labelled[near], plain[near]), joint


def test_minimap_is_pasted_in_a_corner() -> None:
    rng = np.random.default_rng(0)
    minimap = rng.integers(0, 256, size=(60, 80, 3), dtype=np.uint8)
    out = draw_overlay(blank_canvas(640, 480), OverlayInfo(skeleton=None, minimap=minimap))
    scores = cv2.matchTemplate(out, minimap, cv2.TM_SQDIFF)
    best, _, (x, y), _ = cv2.minMaxLoc(scores)
    assert best == 0
    assert x > 640 / 2 and y > 480 / 2
    pasted = out[y : y + 60, x : x + 80]
    for corner in ((0, 0), (0, -1), (-1, 0), (-1, -1)):
        np.testing.assert_array_equal(pasted[corner], minimap[corner])


def test_large_minimap_is_shrunk_to_fit() -> None:
    minimap = np.full((480, 640, 3), 200, dtype=np.uint8)
    out = draw_overlay(blank_canvas(320, 240), OverlayInfo(skeleton=None, minimap=minimap))
    assert out.shape == (240, 320, 3)
    np.testing.assert_array_equal(out[-10, -10], (200, 200, 200))
    np.testing.assert_array_equal(out[120, 160], blank_canvas(1, 1)[0, 0])


def test_banner_text_region_differs_from_background() -> None:
    canvas = blank_canvas(320, 240)
    info = OverlayInfo(
        skeleton=None, banner="SYNTHETIC OPERATOR", minimap=np.zeros((240, 320, 3), dtype=np.uint8)
    )
    out = draw_overlay(canvas, info)
    strip = out[:15]
    assert not np.array_equal(strip, canvas[:15])
    # The banner is text, not a flat band: its middle holds several colours.
    assert len(np.unique(strip[:, 100:220].reshape(-1, 3), axis=0)) > 2


@pytest.mark.parametrize(
    ("command", "text"),
    [
        (Velocity(0.3, 0.0), "v=0.30 m/s  w=0.00 rad/s"),
        (Velocity(-0.1, 0.5), "v=-0.10 m/s  w=0.50 rad/s"),
        (Stop(), "STOP"),
        (NavigateTo(waypoint="A"), "go to A"),
        (NavigateTo(x=1.0, y=2.5), "go to x=1.00 y=2.50"),
        (Publish("/beep", "std_msgs/String", "hi"), "publish /beep (std_msgs/String)"),
    ],
)
def test_commands_are_described_in_words(command: Command, text: str) -> None:
    assert describe_command(command) == text


def test_window_sink_returns_false_when_the_user_presses_q_or_esc(monkeypatch: pytest.MonkeyPatch) -> None:
    keys = iter([ord("a"), ord("q"), 27])
    shown: list[str] = []
    monkeypatch.setattr(viz, "display_problem", lambda: None)  # as on a desktop
    monkeypatch.setattr(viz.cv2, "imshow", lambda name, image: shown.append(name))
    monkeypatch.setattr(viz.cv2, "waitKey", lambda delay: next(keys, -1))
    monkeypatch.setattr(viz.cv2, "getWindowProperty", lambda name, prop: 1.0)
    monkeypatch.setattr(viz.cv2, "destroyWindow", lambda name: None)
    with WindowSink("test") as window:
        assert [window.write(blank_canvas(32, 24)) for _ in range(3)] == [True, False, False]
    assert shown == ["test"] * 3


def test_window_sink_without_a_display_raises_before_opencv_can_abort(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(viz, "display_problem", lambda: "there is no display")
    monkeypatch.setattr(viz.cv2, "imshow", lambda name, image: pytest.fail("imshow was called"))
    with WindowSink("test") as window, pytest.raises(WigwagError, match="no display"):
        window.write(blank_canvas(32, 24))


def test_sample_overlay_png_round_trips(tmp_path: Path) -> None:
    out = draw_overlay(blank_canvas(640, 480), _full_info())
    path = tmp_path / "overlay.png"
    assert cv2.imwrite(str(path), out)
    np.testing.assert_array_equal(cv2.imread(str(path)), out)
