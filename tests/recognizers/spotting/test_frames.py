"""The frame spotter: context features, runs to performances, streaming = batch, files, bad input."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from wigwag.cli.train import train
from wigwag.errors import ConfigError, SourceError
from wigwag.learn.sequences import read_sfinge3d_recordings
from wigwag.learn.spotting.frames import held_apart_recordings, score_recordings
from wigwag.modelfile import write_model_file
from wigwag.recognizers.spotting.context import context_width, leap_context_features, path_context_features
from wigwag.recognizers.spotting.detector import Detection
from wigwag.recognizers.spotting.frames import FrameSpotter, _Performances, is_frame_spotter

RNG = np.random.default_rng(7)


def _quaternion(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([np.sin(angle / 2) * axis, [np.cos(angle / 2)]])


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    u, w = q[:3], q[3]
    return v + 2.0 * (w * np.cross(u, v) + np.cross(u, np.cross(u, v)))


def _leap_frames(length: int) -> np.ndarray:
    """Leap rows of a hand whose palm drifts and whose joints sit at fixed palm-frame offsets."""
    offsets = RNG.normal(0.0, 0.05, (19, 3))
    rows = []
    for t in range(length):
        q = _quaternion(np.array([0.2, 1.0, 0.3]), 0.05 * t)
        palm = np.array([0.3, 2.4, 0.3]) + 0.01 * t
        joints = [np.concatenate([palm, q])]
        joints += [np.concatenate([palm + _rotate(q, o), q]) for o in offsets]
        rows.append(np.concatenate(joints))
    return np.array(rows)


def test_leap_context_features_have_the_declared_width_and_a_shape_free_of_the_turn() -> None:
    frames = _leap_frames(40)
    features = leap_context_features(frames, half_width=6, step=3)
    assert features.shape == (40, context_width("leap", 140, half_width=6, step=3))
    # The joints are fixed in the palm's frame while the palm turns: the shape part is constant.
    np.testing.assert_allclose(features[:, :57], np.broadcast_to(features[:1, :57], (40, 57)), atol=1e-12)
    with pytest.raises(ValueError, match="140"):
        leap_context_features(np.zeros((5, 139)))


def test_path_context_features_do_not_depend_on_where_the_path_is() -> None:
    path = np.cumsum(RNG.normal(0.0, 0.01, (50, 2)), axis=0)
    features = path_context_features(path, half_width=8, step=2)
    assert features.shape == (50, context_width("path", 2, half_width=8, step=2))
    np.testing.assert_allclose(
        path_context_features(path + np.array([0.3, -0.2]), half_width=8, step=2), features, atol=1e-12
    )
    # The window's frames before the start are the first frame: no motion there.
    assert np.all(features[0, :8] == 0.0)


def test_runs_become_one_performance_each_across_short_gaps_only() -> None:
    runs = _Performances(["none", "a", "b"], min_frames=4, merge_gap=2)
    labels = [1, 1, None, None, 1, 1, None, None, None, 2, 2, 2, 2, 2, 1, 1]
    found = [r.detection for t, label in enumerate(labels) for r in runs.push(t, label, 0.9)]
    last = runs.close(len(labels) - 1)
    assert found == [Detection("a", 0, 5, pytest.approx(0.9)), Detection("b", 9, 13, pytest.approx(0.9))]
    assert last == []  # two frames of "a": too short


def test_with_confirm_a_run_is_reported_once_while_under_way_and_listed_whole_when_it_ends() -> None:
    runs = _Performances(["none", "a", "b"], min_frames=4, merge_gap=2, confirm=5, confirm_score=0.8)
    labels = [1, 1, None, None, 1, 1, 1, None, None, None, 2, 2, 2, 2, 2, 2, None, None, None]
    scores = [0.9] * 10 + [0.6, 0.6, 0.8, 0.95, 0.95, 0.95] + [0.9] * 3
    reports = [
        (t, r)
        for t, (label, p) in enumerate(zip(labels, scores, strict=True))
        for r in runs.push(t, label, p)
    ]
    early = [(t, r.detection.name, r.detection.end) for t, r in reports if r.live]
    # "a": its 5th frame is frame 6 (the gap is bridged); "b"'s first 5 frames average 0.78 <
    # 0.8, so it waits for its 6th (mean 0.81); neither is reported again when it ends.
    assert early == [(6, "a", 6), (15, "b", 15)]
    whole = [r.detection for _, r in reports if r.ended]
    assert [(d.name, d.start, d.end) for d in whole] == [("a", 0, 6), ("b", 10, 15)]
    assert not any(r.ended and r.live for _, r in reports)


def test_extend_end_adds_frames_to_an_ended_run_but_not_past_the_newest_frame_or_into_the_next() -> None:
    runs = _Performances(["none", "a", "b"], min_frames=3, merge_gap=1, extend_end=4)
    labels = [1, 1, 1, None, None, None, None, None, None, 1, 1, 1, 2, 2, 2]
    found = [r.detection for t, label in enumerate(labels) for r in runs.push(t, label, 0.9)]
    found += [r.detection for r in runs.close(len(labels) - 1)]
    # "a" 0-2 ends at frame 4 (the gap of 1 is over): 2 + 4 = 6 is not seen yet, so 4;
    # "a" 9-11 is followed by "b" at 12: 11; "b" 12-14 ends with the stream: 14.
    assert [(d.name, d.start, d.end) for d in found] == [("a", 0, 4), ("a", 9, 11), ("b", 12, 14)]


def _circle(length: int) -> np.ndarray:
    angle = np.linspace(0.0, 2 * np.pi, length)
    return 0.08 * np.column_stack([np.cos(angle) - 1.0, np.sin(angle)])


def _wander(length: int) -> np.ndarray:
    return np.cumsum(RNG.normal(0.0, 0.002, (length, 2)), axis=0)


def _stream(parts: list[tuple[str, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    at = np.array([0.5, 0.5])
    points, labels = [], []
    for name, part in parts:
        points.append(at + part - part[0])
        labels += [name] * len(part)
        at = points[-1][-1]
    return np.concatenate(points), np.array(labels, dtype=object)


@pytest.fixture(scope="module")
def spotter() -> FrameSpotter:
    streams, labels = [], []
    for _ in range(6):
        stream, names = _stream([("none", _wander(60)), ("circle", _circle(40)), ("none", _wander(60))])
        streams.append(stream)
        labels.append(names)
    options = {"features": "path", "half_width": 8, "smooth": 5, "min_frames": 8, "hidden": (32,)}
    return FrameSpotter(**options).fit(streams, labels)


def test_a_circle_between_wandering_is_found_once_and_streaming_gives_the_same(spotter: FrameSpotter) -> None:
    stream, _ = _stream([("none", _wander(80)), ("circle", _circle(40)), ("none", _wander(80))])
    found = spotter.spot(stream)
    assert [d.name for d in found] == ["circle"]
    assert 80 - 20 <= found[0].start <= 80 + 39
    streamed = [d for row in stream if (d := spotter.update(row)) is not None]
    streamed += spotter.finish()
    assert [(d.name, d.start, d.end) for d in streamed] == [(d.name, d.start, d.end) for d in found]
    assert [d.score for d in streamed] == pytest.approx([d.score for d in found])
    assert score_recordings([found], [_Recording(stream, [("circle", 80, 119)])])["detection_rate"] == 1.0


def test_online_the_circle_is_reported_before_its_end_with_the_name_and_start_spot_gives(
    spotter: FrameSpotter,
) -> None:
    """With confirm, ``update`` reports the run the frame it is long enough to keep; ``spot``
    still lists the whole performance. What differs is the end (the frame so far) and the
    score (the mean so far)."""
    online = copy.copy(spotter)
    online.confirm = online.min_frames
    online.reset()
    stream, _ = _stream([("none", _wander(80)), ("circle", _circle(40)), ("none", _wander(80))])
    whole = online.spot(stream)
    assert [(d.name, d.start, d.end) for d in whole] == [
        (d.name, d.start, d.end) for d in spotter.spot(stream)
    ]
    reported = [(i, d) for i, row in enumerate(stream) if (d := online.update(row)) is not None]
    assert online.finish() == []  # the circle is not reported again when it ends
    assert [(d.name, d.start) for _, d in reported] == [(d.name, d.start) for d in whole]
    at, early = reported[0]
    assert early.end == early.start + online.min_frames - 1 < whole[0].end
    # Reported when the early end's window and smoothing are complete: before the circle ends.
    assert at == early.end + online.confirm_latency == early.end + online.half_width + online.smooth // 2
    assert at < 80 + 39


def test_a_model_file_without_the_online_options_loads_as_it_did(
    spotter: FrameSpotter, tmp_path: Path
) -> None:
    """Files written before ``confirm`` and ``extend_end`` existed report a performance when
    it ends, with the ends it had."""
    path = spotter.save(tmp_path / "spotter.npz")
    arrays = dict(np.load(path, allow_pickle=False))
    meta = json.loads(arrays.pop("meta").tobytes())
    for name in ("confirm", "confirm_score", "extend_end"):
        del meta["options"][name]
    old = write_model_file(tmp_path / "old.npz", meta, arrays)
    loaded = FrameSpotter.load(old)
    assert (loaded.confirm, loaded.extend_end) == (0, 0)
    stream, _ = _stream([("none", _wander(80)), ("circle", _circle(40)), ("none", _wander(80))])
    reported = [d for row in stream if (d := loaded.update(row)) is not None] + loaded.finish()
    assert [(d.name, d.start, d.end) for d in reported] == [
        (d.name, d.start, d.end) for d in spotter.spot(stream)
    ]


def test_confirm_round_trips_through_the_model_file(spotter: FrameSpotter, tmp_path: Path) -> None:
    online = copy.copy(spotter)
    online.confirm, online.confirm_score = 10, 0.7
    loaded = FrameSpotter.load(online.save(tmp_path / "online.npz"))
    assert (loaded.confirm, loaded.confirm_score) == (10, 0.7)


class _Recording:
    def __init__(self, frames: np.ndarray, truth: list[tuple[str, int, int]]) -> None:
        self.frames, self.truth, self.name = frames, truth, "r"


def test_nan_frames_are_none_and_a_lost_hand_fires_nothing(spotter: FrameSpotter) -> None:
    frames = np.full((100, 2), np.nan)
    assert spotter.spot(frames) == []
    assert (spotter.frame_proba(frames).argmax(axis=1) == list(spotter.classes_).index("none")).all()


def test_a_saved_spotter_loads_without_pickle_and_predicts_the_same(
    spotter: FrameSpotter, tmp_path: Path
) -> None:
    path = spotter.save(tmp_path / "spotter.npz")
    assert is_frame_spotter(path)
    loaded = FrameSpotter.load(path)
    stream, _ = _stream([("none", _wander(50)), ("circle", _circle(40))])
    np.testing.assert_allclose(loaded.frame_proba(stream), spotter.frame_proba(stream))
    with pytest.raises(ValueError, match="frames of 2 values"):
        loaded.spot(np.zeros((30, 3)))


def test_damaged_spotter_files_are_config_errors(spotter: FrameSpotter, tmp_path: Path) -> None:
    path = spotter.save(tmp_path / "spotter.npz")
    arrays = dict(np.load(path, allow_pickle=False))
    wrong = tmp_path / "wrong.npz"
    np.savez(wrong, **{**arrays, "mean": arrays["mean"][:-1]})
    with pytest.raises(ConfigError, match="mean"):
        FrameSpotter.load(wrong)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip")
    assert not is_frame_spotter(garbage)
    with pytest.raises(ConfigError):
        FrameSpotter.load(garbage)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"features": "leaps"}, "unknown features"),
        ({"threshold": 1.5}, "threshold"),
        ({"min_frames": 0}, "min_frames"),
        ({"none_label": ""}, "none_label"),
        ({"confirm": -1}, "confirm"),
        ({"confirm_score": 1.5}, "confirm_score"),
        ({"extend_end": -2}, "extend_end"),
    ],
)
def test_bad_options_say_which(options: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        FrameSpotter(**options).validate()  # type: ignore[arg-type]


def _recordings_folder(tmp_path: Path, truth: str, frames: int = 30) -> Path:
    folder = tmp_path / "Sequences_dev"
    folder.mkdir()
    (folder / "1.txt").write_text("\n".join(",".join(["0.1"] * 140) for _ in range(frames)) + "\n")
    (folder / "sequencesGT.csv").write_text(truth)
    return folder


def test_recordings_and_their_truth_are_read_as_frames_and_spans(tmp_path: Path) -> None:
    folder = _recordings_folder(tmp_path, "1,2,3,2,10,10,15,29\n")
    (recording,) = read_sfinge3d_recordings(tmp_path)
    assert recording.frames.shape == (30, 140)
    assert recording.truth == [("three", 2, 10), ("swipe_left", 15, 29)]
    labels = recording.frame_labels()
    assert labels[2] == "three" and labels[11] == "none" and labels[29] == "swipe_left"
    assert read_sfinge3d_recordings(folder)[0].truth == recording.truth


@pytest.mark.parametrize(
    ("truth", "message"),
    [
        ("1,2,3,2,10\n", "2 gestures need 6 values"),
        ("1,1,14,2,10\n", "label 14"),
        ("1,1,3,2,30\n", "do not fit recording 1"),
        ("2,1,3,2,10\n", "no recording 2.txt"),
        ("1,1,three,2,10\n", "whole numbers"),
    ],
)
def test_bad_ground_truth_names_file_and_line(tmp_path: Path, truth: str, message: str) -> None:
    _recordings_folder(tmp_path, truth)
    with pytest.raises(SourceError, match=rf"sequencesGT.csv, line 1: .*{message}"):
        read_sfinge3d_recordings(tmp_path)


def test_a_folder_without_truth_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match=r"no sequencesGT\.csv"):
        read_sfinge3d_recordings(tmp_path)


def test_the_blocked_split_of_recordings_holds_the_last_quarter_apart(tmp_path: Path) -> None:
    recordings = list(range(10))
    train, test = held_apart_recordings(recordings, "blocked")  # type: ignore[arg-type]
    assert train == list(range(8)) and test == [8, 9]
    assert held_apart_recordings(recordings, "all") == (recordings, [])  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="random"):
        held_apart_recordings(recordings, "random")  # type: ignore[arg-type]


def test_train_refuses_bad_spotter_options_naming_the_file_before_reading_data(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    options = tmp_path / "spotter.yaml"
    missing = tmp_path / "no such folder"
    for text, said in (
        ("threshold: 2\n", "threshold must be"),
        ("thresold: 0.5\n", "did you mean 'threshold'"),
    ):
        options.write_text(text, encoding="utf-8")
        assert train(missing, out=tmp_path / "s.npz", recordings=missing, options=options) == 2
        error = " ".join(capsys.readouterr().err.split())
        assert "spotter.yaml" in error and said in error and "sequencesGT" not in error
    assert not (tmp_path / "s.npz").exists()


class _Scripted(FrameSpotter):
    """A spotter whose frame probabilities are written in the frames: frame value k is
    class k for sure (context is the frame itself), so runs can be placed exactly."""

    def __init__(self) -> None:
        super().__init__(features="path", half_width=15, smooth=5, min_frames=8, merge_gap=2)
        self.classes_ = np.array(["a", "b", "none"], dtype=object)
        self.n_features_in_ = 1

    def context(self, frames: np.ndarray) -> np.ndarray:
        return np.asarray(frames, dtype=float)

    def proba_from_context(self, context: np.ndarray) -> np.ndarray:
        return np.eye(3)[context[:, 0].astype(int)]


def test_every_performance_that_ends_with_the_stream_is_reported_by_finish() -> None:
    # none, then "a" and "b" back to back in the last frames: both end only when the
    # stream does, inside the window the spotter still waits on.
    frames = np.array([2] * 10 + [0] * 15 + [1] * 15, dtype=float)[:, None]
    spotter = _Scripted()
    batch = spotter.spot(frames)
    assert [(d.name, d.start, d.end) for d in batch] == [("a", 10, 24), ("b", 25, 39)]
    streamed = [d for row in frames if (d := spotter.update(row)) is not None]
    assert streamed == []
    assert spotter.finish() == batch


def test_score_recordings_takes_the_shrec2022_rule_and_refuses_an_unknown_one() -> None:
    recording = _Recording(np.zeros((200, 2)), [("circle", 80, 119)])
    short = [[Detection("circle", 80, 95, 0.9)]]  # 16 of 40 frames: the start fits, the length does not
    assert score_recordings(short, [recording])["detection_rate"] == 1.0
    strict = score_recordings(short, [recording], rule="shrec2022")
    assert strict["detection_rate"] == 0.0 and strict["false_per_gesture"] == 1.0
    assert strict["rule"] == "shrec2022"
    with pytest.raises(ConfigError, match="shrec2022"):
        score_recordings(short, [recording], rule="shrec")
