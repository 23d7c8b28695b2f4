from __future__ import annotations

import itertools
import json
import logging
import re
from pathlib import Path

import cv2
import imageio.v3 as iio
import numpy as np
import pytest

from tests.conftest import png_declaring
from wigwag.errors import SourceError
from wigwag.image_files import MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE
from wigwag.skeletons import BODY25, COCO18
from wigwag.sources import GifSource, ImageFolderSource, OpenPoseSource, Source, VideoFileSource, open_source
from wigwag.types import Frame


def _write_video(path: Path, frames: int = 12, fps: float = 10.0, fourcc: str = "mp4v") -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*fourcc), fps, (64, 48))
    rng = np.random.default_rng(0)
    for _ in range(frames):
        writer.write(rng.integers(0, 255, (48, 64, 3), dtype=np.uint8))
    writer.release()
    return path


def _read_all(
    spec: str | Path, *, fps: float | None = None, image_size: tuple[int, int] | None = None
) -> list[Frame]:
    with open_source(str(spec), fps=fps, image_size=image_size) as source:
        assert isinstance(source, Source)
        return list(source)


def _assert_increasing(frames: list[Frame]) -> None:
    times = [f.t for f in frames]
    assert times[0] == 0.0
    assert all(b > a for a, b in itertools.pairwise(times))
    assert [f.index for f in frames] == list(range(len(frames)))


def test_video_file_yields_bgr_frames_timed_by_index_over_fps(tmp_path: Path) -> None:
    frames = _read_all(_write_video(tmp_path / "clip.mp4", frames=12, fps=10.0))
    assert len(frames) == 12
    _assert_increasing(frames)
    assert frames[-1].t == pytest.approx(1.1)
    image = frames[0].image
    assert image is not None and image.dtype == np.uint8 and image.shape == (48, 64, 3)


def test_video_fps_option_overrides_the_container_rate(tmp_path: Path) -> None:
    frames = _read_all(_write_video(tmp_path / "clip.avi", fourcc="MJPG"), fps=20.0)
    assert frames[-1].t == pytest.approx(11 / 20)


def test_image_size_option_resizes_frames(tmp_path: Path) -> None:
    frames = _read_all(_write_video(tmp_path / "clip.mp4"), image_size=(32, 24))
    assert frames[0].size == (32, 24)


def test_gif_frames_are_timed_by_their_own_durations(tmp_path: Path) -> None:
    rgb = [np.full((16, 20, 3), (40 * i, 0, 0), dtype=np.uint8) for i in range(4)]
    iio.imwrite(tmp_path / "wave.gif", rgb, duration=[100, 250, 50, 100], loop=0)
    with open_source(str(tmp_path / "wave.gif")) as source:
        assert isinstance(source, GifSource)
        frames = list(source)
    _assert_increasing(frames)
    assert [f.t for f in frames] == pytest.approx([0.0, 0.1, 0.35, 0.4])
    image = frames[3].image
    assert image is not None and image.shape == (16, 20, 3)
    assert image[0, 0, 2] > 100 and image[0, 0, 0] < 20  # red in RGB is the last channel in BGR


def test_image_folder_is_read_in_name_order_at_the_given_fps(tmp_path: Path) -> None:
    for i, name in enumerate(["b.png", "a.jpg", "c.bmp"]):
        cv2.imwrite(str(tmp_path / name), np.full((10, 12, 3), 50 * i, dtype=np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    with open_source(str(tmp_path), fps=4.0) as source:
        assert isinstance(source, ImageFolderSource)
        frames = list(source)
    _assert_increasing(frames)
    assert [f.t for f in frames] == [0.0, 0.25, 0.5]
    assert [int(f.image[0, 0, 0]) for f in frames if f.image is not None] == [50, 0, 100]


def test_image_folder_skips_an_undecodable_image_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((4, 4, 3), dtype=np.uint8))
    (tmp_path / "b.png").write_bytes(b"garbage")
    cv2.imwrite(str(tmp_path / "c.png"), np.zeros((4, 4, 3), dtype=np.uint8))
    with caplog.at_level(logging.WARNING):
        frames = _read_all(tmp_path)
    assert [f.index for f in frames] == [0, 2]
    assert "b.png" in caplog.text


@pytest.mark.parametrize("name", ["noise.mp4", "noise.avi", "noise.webm", "noise.gif"])
def test_a_file_of_random_bytes_raises_source_error_naming_it(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    path.write_bytes(np.random.default_rng(1).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    with pytest.raises(SourceError, match=re.escape(str(path))):
        open_source(str(path))


def test_a_truncated_mp4_raises_source_error_naming_it(tmp_path: Path) -> None:
    data = _write_video(tmp_path / "full.mp4").read_bytes()
    (tmp_path / "cut.mp4").write_bytes(data[: len(data) // 2])
    with pytest.raises(SourceError, match=re.escape(str(tmp_path / "cut.mp4"))):
        open_source(str(tmp_path / "cut.mp4"))


def test_a_frame_failing_mid_video_ends_the_stream_with_a_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    data = _write_video(tmp_path / "full.avi", frames=20, fourcc="MJPG").read_bytes()
    (tmp_path / "cut.avi").write_bytes(data[: len(data) // 2])
    with caplog.at_level(logging.WARNING):
        frames = _read_all(tmp_path / "cut.avi")
    assert 0 < len(frames) < 20
    assert "failed to decode" in caplog.text


def test_a_missing_path_raises_source_error_naming_it(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match=re.escape(str(tmp_path / "nowhere.mp4"))):
        open_source(str(tmp_path / "nowhere.mp4"))


def test_an_empty_folder_raises_source_error_naming_it(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SourceError, match=re.escape(str(empty)) + ".*no images"):
        open_source(str(empty))


def test_a_camera_that_does_not_exist_raises_source_error() -> None:
    with pytest.raises(SourceError, match="camera 97"):
        open_source("97")


def test_a_closed_source_reads_none(tmp_path: Path) -> None:
    source = open_source(str(_write_video(tmp_path / "clip.mp4")))
    assert isinstance(source, VideoFileSource)
    assert source.read() is not None
    source.close()
    assert source.read() is None


@pytest.mark.realdata
def test_real_thumbs_up_video_reads_195_frames_at_25_fps(shared_data: Path) -> None:
    with open_source(str(shared_data / "media" / "videos" / "thumbs_up.mp4")) as source:
        assert source.fps == pytest.approx(25.0)
        frames = list(source)
    assert len(frames) == 195
    _assert_increasing(frames)
    assert frames[-1].t == pytest.approx(194 / 25)
    assert frames[0].size == (1280, 720)


# OpenPose --write_json folders ---------------------------------------------------------


def _person(keypoints: list[tuple[float, float, float]]) -> dict[str, object]:
    return {
        "person_id": [-1],
        "pose_keypoints_2d": [v for point in keypoints for v in point],
        "face_keypoints_2d": [],
        "hand_left_keypoints_2d": [],
        "hand_right_keypoints_2d": [],
        "pose_keypoints_3d": [],
        "face_keypoints_3d": [],
        "hand_left_keypoints_3d": [],
        "hand_right_keypoints_3d": [],
    }


def _write_openpose(folder: Path, frames: list[list[list[tuple[float, float, float]]]]) -> Path:
    folder.mkdir(exist_ok=True)
    for i, people in enumerate(frames):
        data = {"version": 1.3, "people": [_person(p) for p in people]}
        (folder / f"clip_{i:012d}_keypoints.json").write_text(json.dumps(data))
    return folder


def _body25(x0: float, y0: float, missing: tuple[int, ...] = ()) -> list[tuple[float, float, float]]:
    return [(0.0, 0.0, 0.0) if j in missing else (x0 + 4 * j, y0 + 10 * j, 0.8) for j in range(25)]


def test_openpose_folder_yields_every_person_normalised_by_image_size(tmp_path: Path) -> None:
    folder = _write_openpose(
        tmp_path / "json", [[_body25(100, 50), _body25(400, 60, missing=(4,))], [], [_body25(110, 52)]]
    )
    with open_source(str(folder), image_size=(640, 480)) as source:
        assert isinstance(source, OpenPoseSource)
        frames = list(source)
    _assert_increasing(frames)
    assert frames[1].t == pytest.approx(1 / 30)
    assert all(f.image is None for f in frames)
    assert [len(f.skeletons or ()) for f in frames] == [2, 0, 1]
    first, second = frames[0].skeletons or ()
    assert first.layout is BODY25 and first.image_size == (640, 480)
    assert first.points[1, :2] == pytest.approx([104 / 640, 60 / 480])
    assert first.scores[1] == pytest.approx(0.8)
    assert np.isnan(second.points[4]).all() and second.scores[4] == 0.0
    assert not np.isnan(second.points[3]).any()


def test_openpose_coco18_people_get_the_coco_layout(tmp_path: Path) -> None:
    coco = [(10.0 + j, 20.0 + j, 0.5) for j in range(18)]
    frames = _read_all(_write_openpose(tmp_path / "json", [[coco]]), image_size=(100, 100))
    assert (frames[0].skeletons or ())[0].layout is COCO18


def test_openpose_image_size_is_guessed_as_the_smallest_common_resolution(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    # The first file has nobody; the second has a keypoint at x = 100 + 4 * 24 = 196, y = 700.
    folder = _write_openpose(tmp_path / "json", [[], [_body25(100, 460)]])
    with caplog.at_level(logging.INFO):
        frames = _read_all(folder)
    assert (frames[1].skeletons or ())[0].image_size == (1280, 720)
    assert "1280x720" in caplog.text


def test_openpose_person_with_a_keypoint_count_other_than_25_or_18_is_skipped_with_a_warning_naming_the_file(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    folder = _write_openpose(tmp_path / "json", [[[(1.0, 1.0, 1.0)] * 15, _body25(100, 50)]])
    with caplog.at_level(logging.WARNING):
        frames = _read_all(folder, image_size=(640, 480))
    assert [s.layout for s in frames[0].skeletons or ()] == [BODY25]  # the other person is kept
    assert "clip_000000000000_keypoints.json: person 0" in caplog.text
    assert "45 values" in caplog.text


def test_openpose_malformed_json_raises_naming_the_file(tmp_path: Path) -> None:
    folder = _write_openpose(tmp_path / "json", [[_body25(1, 1)]])
    (folder / "clip_000000000001_keypoints.json").write_text('{"version": 1.3, "people": [')
    with open_source(str(folder), image_size=(640, 480)) as source:
        assert source.read() is not None
        with pytest.raises(SourceError, match=re.escape("clip_000000000001_keypoints.json")):
            source.read()


def test_image_folder_skips_an_image_too_large_by_its_header_without_decoding_it(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch
) -> None:
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((4, 4, 3), dtype=np.uint8))
    (tmp_path / "b.png").write_bytes(png_declaring(8000, 6000))
    decode = cv2.imread

    def only_small(name: str, *flags: int) -> object:
        assert not name.endswith("b.png"), "the oversized image was decoded"
        return decode(name, *flags)

    monkeypatch.setattr(cv2, "imread", only_small)
    with caplog.at_level(logging.WARNING):
        frames = _read_all(tmp_path)
    assert [f.index for f in frames] == [0]
    assert (
        f"b.png: image of 8000 x 6000 = 48000000 pixels is larger than the limit of {MAX_IMAGE_PIXELS}"
        in (caplog.text)
    )


def test_image_folder_skips_an_image_with_a_side_longer_than_mediapipe_takes(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    # Few pixels, but 32768 wide: MediaPipe's OpenCV aborts the process on a side of 32767.
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((4, 4, 3), dtype=np.uint8))
    cv2.imwrite(str(tmp_path / "b.png"), np.zeros((2, 32768, 3), dtype=np.uint8))
    with caplog.at_level(logging.WARNING):
        frames = _read_all(tmp_path)
    assert [f.index for f in frames] == [0]
    said = f"b.png: image of 32768 x 2 pixels has a side longer than the limit of {MAX_IMAGE_SIDE}"
    assert said in caplog.text


def test_a_gif_declaring_frames_beyond_the_limit_is_refused_before_decoding(tmp_path: Path) -> None:
    path = tmp_path / "wave.gif"
    iio.imwrite(path, [np.zeros((16, 20, 3), dtype=np.uint8)] * 2, duration=100, loop=0)
    data = bytearray(path.read_bytes())
    data[6:10] = (8000).to_bytes(2, "little") * 2  # the logical screen: 8000 x 8000
    path.write_bytes(bytes(data))
    with pytest.raises(SourceError, match=rf"wave\.gif: .*8000 x 8000 .*limit of {MAX_IMAGE_PIXELS}"):
        open_source(str(path))
