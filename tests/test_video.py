"""Video files that play anywhere: H.264 (yuv420p) MP4, readable by PyAV and OpenCV; --save
makes its folders and refuses an unwritable path before the run."""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

import av
import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from wigwag.cli import app
from wigwag.cli.run import demo, explore, run
from wigwag.errors import WigwagError
from wigwag.output_paths import prepare_output
from wigwag.video import VideoSink

runner = CliRunner()


def _frames(n: int, width: int, height: int) -> list[np.ndarray]:
    """Frames whose brightness says their index (0, 20, 40, ...), with a white square."""
    frames = []
    for i in range(n):
        frame = np.full((height, width, 3), 20 * i, dtype=np.uint8)
        frame[4:20, 4:20] = 255
        frames.append(frame)
    return frames


def _probe(path: Path) -> dict[str, object]:
    """What PyAV reads back: codec, pixel format, size, rate and the decoded frames."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        decoded = [frame.to_ndarray(format="bgr24") for frame in container.decode(stream)]
        return {
            "codec": stream.codec_context.name,
            "pix_fmt": stream.codec_context.pix_fmt,
            "size": (stream.codec_context.width, stream.codec_context.height),
            "rate": stream.average_rate,
            "frames": decoded,
        }


def _cv2_frames(path: Path) -> list[np.ndarray]:
    capture = cv2.VideoCapture(str(path))
    assert capture.isOpened()
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    return frames


def test_a_video_is_h264_yuv420p_at_the_given_rate_and_size_with_every_frame(tmp_path: Path) -> None:
    path = tmp_path / "out.mp4"
    with VideoSink(path, fps=12.5) as sink:
        for frame in _frames(8, 320, 240):
            sink.write(frame)
    assert sink.codec == "h264" and sink.frames_written == 8

    probe = _probe(path)
    assert (probe["codec"], probe["pix_fmt"], probe["size"], probe["rate"]) == (
        "h264",
        "yuv420p",
        (320, 240),
        12.5,
    )
    decoded = probe["frames"]
    assert isinstance(decoded, list) and len(decoded) == 8
    assert [round(float(f[100:, 100:].mean()) / 20) for f in decoded] == list(range(8))
    read_by_opencv = _cv2_frames(path)
    assert len(read_by_opencv) == 8 and read_by_opencv[0].shape == (240, 320, 3)


def test_the_index_comes_before_the_frames_so_browsers_can_stream_it(tmp_path: Path) -> None:
    path = tmp_path / "out.mp4"
    with VideoSink(path, fps=10) as sink:
        for frame in _frames(3, 64, 48):
            sink.write(frame)
    data = path.read_bytes()
    assert 0 < data.find(b"moov") < data.find(b"mdat")


def test_frames_of_another_size_are_resized_to_the_first(tmp_path: Path) -> None:
    path = tmp_path / "overlay.mp4"
    with VideoSink(path, fps=10) as sink:
        for i, frame in enumerate(_frames(6, 320, 240)):
            sink.write(frame if i != 3 else cv2.resize(frame, (640, 480)))
    frames = _cv2_frames(path)
    assert len(frames) == 6 and all(frame.shape == (240, 320, 3) for frame in frames)
    assert abs(int(frames[5][100:, 100:].mean()) - 100) < 10


def test_an_odd_frame_size_is_padded_to_even_by_one_row_and_column(tmp_path: Path) -> None:
    path = tmp_path / "odd.mp4"
    with VideoSink(path, fps=10) as sink:
        for frame in _frames(4, 321, 241):
            sink.write(frame)
    probe = _probe(path)
    assert probe["size"] == (322, 242)
    decoded = probe["frames"]
    assert isinstance(decoded, list) and len(decoded) == 4
    assert abs(int(decoded[3][-1, -1].mean()) - 60) < 10  # the padding repeats the edge


def test_grey_frames_are_written_as_colour(tmp_path: Path) -> None:
    path = tmp_path / "grey.mp4"
    with VideoSink(path, fps=10) as sink:
        sink.write(np.full((48, 64), 128, dtype=np.uint8))
    assert _probe(path)["size"] == (64, 48)


def test_missing_folders_are_created_when_the_sink_is_made(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "out.mp4"
    VideoSink(path).close()
    assert path.parent.is_dir()
    assert not path.exists()  # no frame, no file: nothing was written to the path itself


def test_making_a_sink_leaves_an_existing_file_alone_until_the_first_frame(tmp_path: Path) -> None:
    path = tmp_path / "previous.mp4"
    path.write_bytes(b"yesterday's video")
    VideoSink(path).close()
    assert path.read_bytes() == b"yesterday's video"
    assert [p.name for p in tmp_path.iterdir()] == ["previous.mp4"]  # no probe file left behind


def test_a_file_where_a_folder_should_be_is_refused_when_the_sink_is_made(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("a file", encoding="utf-8")
    with pytest.raises(WigwagError, match=r"notes\.txt is a file, not a folder"):
        VideoSink(tmp_path / "notes.txt" / "sub" / "out.mp4")


def test_a_folder_at_the_path_is_refused_when_the_sink_is_made(tmp_path: Path) -> None:
    folder = tmp_path / "a_folder.mp4"
    folder.mkdir()
    with pytest.raises(WigwagError, match=r"a_folder\.mp4: it is a folder"):
        VideoSink(folder)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root may write anywhere")
def test_a_folder_without_write_permission_is_refused(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        with pytest.raises(WigwagError, match="ermission"):
            prepare_output(locked / "out.mp4")
    finally:
        locked.chmod(0o700)


def test_without_pyav_the_video_is_mp4v_with_a_warning_naming_the_fix(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    monkeypatch.setitem(sys.modules, "av", None)  # import av now raises ImportError
    path = tmp_path / "old.mp4"
    with caplog.at_level(logging.WARNING, logger="wigwag.video"), VideoSink(path, fps=10) as sink:
        for frame in _frames(3, 64, 48):
            sink.write(frame)
    assert sink.codec == "mp4v"
    assert "pip install av" in caplog.text
    assert len(_cv2_frames(path)) == 3


def test_a_closed_sink_refuses_more_frames(tmp_path: Path) -> None:
    sink = VideoSink(tmp_path / "out.mp4")
    sink.close()
    with pytest.raises(WigwagError, match="already closed"):
        sink.write(np.zeros((8, 8, 3), dtype=np.uint8))


# ----------------------------------------------------------------------- the commands


def _openpose_folder(tmp_path: Path, frames: int = 5) -> Path:
    """A short source with no MediaPipe to run: OpenPose JSON of nobody."""
    folder = tmp_path / "frames"
    folder.mkdir()
    for index in range(frames):
        (folder / f"{index:06d}_keypoints.json").write_text('{"people": []}', encoding="utf-8")
    return folder


def test_run_save_into_missing_nested_folders_writes_h264_at_the_source_rate(tmp_path: Path) -> None:
    out = tmp_path / "a" / "b" / "out.mp4"
    assert run(source=str(_openpose_folder(tmp_path)), fps=8.0, save=out, robot="log") == 0
    probe = _probe(out)
    assert (probe["codec"], probe["pix_fmt"], probe["rate"]) == ("h264", "yuv420p", 8)
    assert isinstance(probe["frames"], list) and len(probe["frames"]) == 5


def test_run_save_to_an_unwritable_path_exits_2_naming_save_before_any_frame(tmp_path: Path) -> None:
    (tmp_path / "taken").write_text("a file", encoding="utf-8")
    log = tmp_path / "run.jsonl"
    source = _openpose_folder(tmp_path)
    result = runner.invoke(
        app,
        ["run", "--source", str(source), "--save", str(tmp_path / "taken" / "out.mp4"), "--log", str(log)],
    )
    said = " ".join(result.stderr.split())
    assert result.exit_code == 2, result.output
    assert "--save:" in said and "is a file, not a folder" in said
    assert "Traceback" not in result.output
    assert not log.exists()  # refused before the first frame


@pytest.mark.parametrize("flag", ["--log", "--trajectory"])
def test_run_log_or_trajectory_to_an_unwritable_path_exits_2_naming_the_flag(
    tmp_path: Path, flag: str
) -> None:
    (tmp_path / "taken").write_text("a file", encoding="utf-8")
    source = _openpose_folder(tmp_path)
    result = runner.invoke(app, ["run", "--source", str(source), flag, str(tmp_path / "taken" / "out")])
    said = " ".join(result.stderr.split())
    assert result.exit_code == 2, result.output
    assert f"{flag}:" in said and "is a file, not a folder" in said
    assert "Traceback" not in result.output


def test_demo_out_that_is_a_file_exits_2_naming_out(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "taken").write_text("a file", encoding="utf-8")
    assert demo(out=tmp_path / "taken", robot="log") == 2
    assert "--out:" in capsys.readouterr().err


def test_explore_gif_to_an_unwritable_path_exits_2_before_exploring(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "taken").write_text("a file", encoding="utf-8")
    assert explore(gif=tmp_path / "taken" / "run.gif", max_time=3600.0) == 2
    assert "--gif:" in capsys.readouterr().err
