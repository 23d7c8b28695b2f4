"""Every run says each event's delay: recognizer to wire always, from the onset where one is
labelled (``wigwag run --onsets``), in the log, the summary and the live view's topic."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from benchmarks.golden_logs import write_openpose
from wigwag.app import build_pipeline
from wigwag.cli import app
from wigwag.errors import ConfigError
from wigwag.latency import LabelledOnset, load_onsets
from wigwag.pipeline import StageRecord
from wigwag.skeletons import BODY25, convert
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator

runner = CliRunner()
FPS = 15.0
#: At rest, then forward: the robot starts moving on the forward event.
FORWARD = (ScriptStep("rest", 1.0), ScriptStep("forward", 2.0), ScriptStep("rest", 0.5))
#: A stop shown to a robot at rest: the controller has nothing to send.
STOP_AT_REST = (ScriptStep("rest", 1.0), ScriptStep("stop", 1.5), ScriptStep("rest", 0.5))


@dataclass
class Tops:
    """Each frame's top gesture and event, as a tap sees them: what the delay is counted from."""

    rows: list[tuple[int, float, str | None, str | None, bool]] = field(default_factory=list)
    latency: list[tuple[int, dict[str, Any]]] = field(default_factory=list)

    def write(self, record: StageRecord) -> None:
        if record.frame is None:
            return
        top = max(record.gestures, key=lambda g: g.score).name if record.gestures else None
        event = record.event
        onset = event is not None and event.is_onset
        self.rows.append((record.frame.index, record.t, top, None if event is None else event.name, onset))
        if record.latency is not None:
            self.latency.append((record.frame.index, record.latency))

    def close(self) -> None:
        """Nothing to release."""

    def streak_start(self, gesture: str, before: int) -> int:
        """The first frame of the unbroken run of frames naming ``gesture`` up to ``before``."""
        frames = [index for index, _t, top, _e, _o in self.rows if index <= before]
        named = {index for index, _t, top, _e, _o in self.rows if top == gesture}
        start = before
        while start - 1 in named and start - 1 in frames:
            start -= 1
        return start


def _run(
    script: tuple[ScriptStep, ...], tmp_path: Path, **outputs: Any
) -> tuple[Any, Tops, list[dict[str, Any]]]:
    tops = Tops()
    log = tmp_path / "run.jsonl"
    pipeline = build_pipeline(
        SyntheticOperator(script, fps=FPS, dropout=0.0),
        gestures="marshalling",
        robot="sim",
        estimator="passthrough",
        taps=[tops],
        log=log,
    )
    if outputs:
        pipeline.outputs = replace(pipeline.outputs, **outputs)
    summary = pipeline.run()
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    return summary, tops, lines


def test_an_events_delay_in_frames_runs_from_the_first_frame_the_recognizer_named_it(tmp_path: Path) -> None:
    summary, tops, lines = _run(FORWARD, tmp_path)
    (event_line,) = [line for line in lines if "latency" in line]
    assert event_line["event"]["name"] == "forward" and event_line["commands"][0]["type"] == "velocity"
    b = event_line["frame"]
    a = tops.streak_start("forward", b)
    latency = event_line["latency"]
    assert (latency["recognized_frame"], latency["frames"]) == (a, b - a)
    # The default filter at 15 fps: the 4th vote of 4-of-6 three frames after the first, then
    # 0.3 s of hold (5 frames): 8 frames from the recognizer's first answer to the command.
    assert b - a == 8
    assert latency["media_ms"] == pytest.approx(1000 * (b - a) / FPS, abs=0.01)
    assert 0 < latency["processing_ms"] < 1000
    assert latency["ms"] == pytest.approx(latency["media_ms"] + latency["processing_ms"], abs=0.02)
    assert latency["commanded"] is True and "no_command" not in latency
    (delay,) = summary.latency.latest
    assert (delay.frame, delay.recognized_frame, delay.frames) == (b, a, b - a)


def test_a_gesture_shown_twice_counts_each_event_from_its_own_run(tmp_path: Path) -> None:
    # A second's rest between them: far longer than the filter's window of 6 frames.
    script = (*FORWARD[:2], ScriptStep("rest", 1.0), ScriptStep("forward", 2.0), ScriptStep("rest", 0.5))
    _, tops, lines = _run(script, tmp_path)
    events = [line for line in lines if "latency" in line]
    assert [line["event"]["name"] for line in events] == ["forward", "forward"]
    for line in events:
        start = tops.streak_start("forward", line["frame"])
        assert (line["latency"]["recognized_frame"], line["latency"]["frames"]) == (
            start,
            line["frame"] - start,
        )


def test_only_the_line_of_an_events_first_frame_carries_its_latency(tmp_path: Path) -> None:
    _, tops, lines = _run(FORWARD, tmp_path)
    onsets = [index for index, _t, _top, _event, onset in tops.rows if onset]
    assert [line["frame"] for line in lines if "latency" in line] == onsets
    assert [index for index, _ in tops.latency] == onsets  # and the taps get the same object


def test_an_event_that_sends_no_command_says_why(tmp_path: Path) -> None:
    summary, _, lines = _run(STOP_AT_REST, tmp_path)
    (event_line,) = [line for line in lines if "latency" in line]
    assert event_line["event"]["name"] == "stop" and event_line["commands"] == []
    latency = event_line["latency"]
    assert latency["commanded"] is False and latency["ms"] is None
    assert latency["no_command"] == "nothing to send: the robot was already stopped"
    assert latency["frames"] is not None  # the filter's part is known all the same
    said = summary.as_dict()["latency"]
    assert (said["events"], said["commanded"], said["without_command"]) == (1, 0, 1)
    assert said["recognizer_to_wire"]["ms_p50"] is None


def test_the_summary_gives_p50_and_p95_over_the_runs_events(tmp_path: Path) -> None:
    summary, _, lines = _run(SyntheticOperator().script, tmp_path)
    delays = [line["latency"] for line in lines if "latency" in line]
    wired = [d for d in delays if d["commanded"]]
    assert len(wired) >= 8
    said = summary.as_dict()["latency"]
    assert said["events"] == len(delays) == summary.event_count
    p50, p95 = np.percentile([d["ms"] for d in wired], [50, 95])
    assert said["recognizer_to_wire"]["ms_p50"] == pytest.approx(p50, abs=0.02)
    assert said["recognizer_to_wire"]["ms_p95"] == pytest.approx(p95, abs=0.02)
    assert said["recognizer_to_wire"]["frames_p50"] == np.percentile([d["frames"] for d in wired], 50)
    assert said["onset_to_command"] is None  # nothing labelled


def _first_truth_frame(script: tuple[ScriptStep, ...], pose: str) -> int:
    operator = SyntheticOperator(script, fps=FPS, dropout=0.0)
    return next(frame.index for frame in operator if operator.truth(frame.t) == pose)


def test_an_event_after_a_labelled_onset_gets_the_delay_from_it(tmp_path: Path) -> None:
    onset = _first_truth_frame(FORWARD, "forward")
    _, tops, lines = _run(FORWARD, tmp_path, onsets=(LabelledOnset(onset, frozenset({"forward"})),))
    (event_line,) = [line for line in lines if "latency" in line]
    b = event_line["frame"]
    recognized = next(i for i, _t, top, _e, _o in tops.rows if i >= onset and top == "forward")
    got = event_line["latency"]["onset"]
    assert (got["frame"], got["recognized"], got["event"], got["command"]) == (
        onset,
        recognized - onset,
        b - onset,
        b - onset,
    )
    processing = event_line["latency"]["processing_ms"]
    assert got["ms"] == pytest.approx(1000 * (b - onset) / FPS + processing, abs=0.02)


def test_an_onset_labelled_before_the_gesture_counts_the_recognizers_frames_too(tmp_path: Path) -> None:
    _, tops, lines = _run(FORWARD, tmp_path, onsets=(LabelledOnset(0, frozenset({"forward"})),))
    (event_line,) = [line for line in lines if "latency" in line]
    first = next(i for i, _t, top, _e, _o in tops.rows if top == "forward")
    assert first > 10  # the operator rests first
    got = event_line["latency"]["onset"]
    assert (got["recognized"], got["event"]) == (first, event_line["frame"])


def test_an_onset_of_another_gesture_matches_no_event(tmp_path: Path) -> None:
    summary, _, lines = _run(FORWARD, tmp_path, onsets=(LabelledOnset(0, frozenset({"left"})),))
    assert all("onset" not in line["latency"] for line in lines if "latency" in line)
    said = summary.as_dict()["latency"]["onset_to_command"]
    assert (said["labelled"], said["matched"], said["ms_p50"]) == (1, 0, None)


# --- The onsets file -------------------------------------------------------------------------


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "onsets.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_the_repositorys_onsets_file_loads_for_its_videos() -> None:
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "labels" / "onsets.yaml"
    found = load_onsets(path, "/data/media/videos/open_hand.mp4", gesture_set="finger_bits")
    assert found == (LabelledOnset(46, frozenset({"stop"})),)
    # A set the label does not name: every name it gives.
    found = load_onsets(path, "videos/open_hand.mp4", gesture_set="marshalling")
    assert found == (LabelledOnset(46, frozenset({"open_palm", "stop", "Open"})),)  # curve_gesture's too


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "videos/a.mp4:\n  kind: static\n  onsett: 53\n  gesture: thumb_up\n",
            r"onsets\.yaml:3: videos/a\.mp4\.onsett: unknown key 'onsett' \(did you mean 'onset'\?\)",
        ),
        (
            "videos/a.mp4:\n  onset: 53\n  gesture: thumb_up\n"
            "videos/b.mp4:\n  onset: -4\n  gesture: thumb_up\n",
            r"onsets\.yaml:5: videos/b\.mp4\.onset",
        ),
        ("videos/a.mp4:\n  kind: wave\n  onset: 3\n  gesture: x\n", r"onsets\.yaml:2: videos/a\.mp4\.kind"),
        ("- 53\n", r"onsets\.yaml:1: an onsets file maps video paths to labels, got list"),
        ("videos/a.mp4:\n  onset: []\n  gesture: {}\n", r"onsets\.yaml:2: videos/a\.mp4\.onset"),
        ("videos/a.mp4:\n  onset: 3\n  gesture: {}\n", r"onsets\.yaml:3: videos/a\.mp4\.gesture"),
        ("videos/a.mp4:\n  onset: 53\n  gesture: [thumb_up\n", r"onsets\.yaml:\d+: invalid YAML"),
    ],
)
def test_a_bad_onsets_file_is_an_error_naming_its_file_and_line(
    tmp_path: Path, text: str, message: str
) -> None:
    with pytest.raises(ConfigError, match=message):
        load_onsets(_write(tmp_path, text), "videos/a.mp4")


def test_an_onsets_file_without_the_source_or_with_an_unknown_gesture_is_an_error(tmp_path: Path) -> None:
    path = _write(tmp_path, "videos/a.mp4:\n  onset: 53\n  gesture: thumbs_upp\n")
    with pytest.raises(
        ConfigError, match=r"onsets\.yaml:1: no entry .*videos/b\.mp4 \(entries: videos/a\.mp4\)"
    ):
        load_onsets(path, "videos/b.mp4")
    with pytest.raises(
        ConfigError, match=r"onsets\.yaml:3: videos/a\.mp4\.gesture: thumbs_upp is not a gesture"
    ):
        load_onsets(path, "videos/a.mp4", classes=["thumb_up", "open_palm"])


def _openpose_folder(tmp_path: Path, script: tuple[ScriptStep, ...]) -> Path:
    """The synthetic operator's frames as OpenPose JSON files, one a frame: a folder source."""
    operator = SyntheticOperator(script, fps=FPS, dropout=0.0)
    people: list[np.ndarray | None] = []
    for frame in operator:
        skeletons = frame.skeletons or ()
        body = convert(skeletons[0], BODY25) if skeletons else None
        people.append(
            None if body is None else body.points[:, :2] * np.array([operator.width, operator.height])
        )
    return write_openpose(tmp_path / "operator_frames", people)


def _run_command(folder: Path, onsets: Path) -> list[str]:
    return ["run", "--source", str(folder), "--fps", "15", "--robot", "log", "--onsets", str(onsets)]


def test_run_refuses_a_bad_onsets_file_before_the_first_frame(tmp_path: Path) -> None:
    folder = _openpose_folder(tmp_path, FORWARD)
    path = _write(tmp_path, "operator_frames:\n  onset: 20\n  gesture: forwardd\n")
    result = runner.invoke(app, _run_command(folder, path))
    assert result.exit_code == 2, result.output
    assert "onsets.yaml:3: operator_frames.gesture: forwardd is not a gesture" in " ".join(
        result.output.split()
    )


def test_run_with_onsets_prints_and_gives_the_onset_to_command_delay(tmp_path: Path) -> None:
    onset = _first_truth_frame(FORWARD, "forward")
    folder = _openpose_folder(tmp_path, FORWARD)
    label = {"kind": "arm", "onset": onset, "gesture": "forward"}
    path = _write(tmp_path, yaml.safe_dump({"operator_frames": label}))
    result = runner.invoke(app, _run_command(folder, path))
    assert result.exit_code == 0, result.output
    said = " ".join(result.stdout.replace("│", " ").split())
    assert "recognizer → wire p50/p95" in said and "onset → command p50/p95" in said
    assert "1 of 1 labelled onsets gave an event, 1 a command" in said
    result = runner.invoke(app, [*_run_command(folder, path), "--json"])
    onset_to_command = json.loads(result.stdout)["latency"]["onset_to_command"]
    assert (onset_to_command["labelled"], onset_to_command["matched"], onset_to_command["commanded"]) == (
        1,
        1,
        1,
    )
    assert onset_to_command["frames_p50"] is not None and onset_to_command["frames_p50"] >= 0


# --- Agreement with the benchmark ----------------------------------------------------------


@pytest.mark.realdata
@pytest.mark.slow
def test_the_run_log_agrees_with_bench_latency_on_thumbs_up(shared_data: Path, tmp_path: Path) -> None:
    from benchmarks.bench_latency import MEDIA, ONSETS, ReceiptRobot, Trace, delays
    from wigwag.sources import open_source

    name = "videos/thumbs_up.mp4"
    label = yaml.safe_load(ONSETS.read_text(encoding="utf-8"))[name]
    onsets = load_onsets(ONSETS, str(MEDIA / name), gesture_set="canned")
    robot, trace, log = ReceiptRobot(), Trace(), tmp_path / "thumbs_up.jsonl"
    with open_source(str(MEDIA / name)) as source:
        pipeline = build_pipeline(source, hands="canned", robot=robot, taps=[trace], log=log)
        pipeline.outputs = replace(pipeline.outputs, onsets=onsets)
        pipeline.run()
        fps = source.fps or 30.0
    bench = delays(trace, robot.receipts, onset=label["onset"], gesture="thumb_up", want="motion")
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    (logged,) = [line["latency"] for line in lines if "onset" in line.get("latency", {})]
    onset = logged["onset"]
    assert (onset["recognized"], onset["event"], onset["command"]) == (
        bench["recognized"],
        bench["event"],
        bench["command"],
    )
    assert onset["command"] == bench["robot"]  # the command reached the robot on its own frame
    # Milliseconds: the same media time; the log adds that frame's own processing where the
    # benchmark adds the run's p50 frame time.
    media = 1000.0 * onset["command"] / fps
    assert onset["ms"] == pytest.approx(media + logged["processing_ms"], abs=0.02)


def test_two_runs_of_one_recording_log_the_same_but_for_the_wall_time(tmp_path: Path) -> None:
    from tests.logcheck import replayable_log

    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    _run(FORWARD, tmp_path / "a")
    _run(FORWARD, tmp_path / "b")
    first, second = replayable_log(tmp_path / "a" / "run.jsonl"), replayable_log(tmp_path / "b" / "run.jsonl")
    assert first == second
    (latency,) = [line["latency"] for line in first if "latency" in line]
    assert (latency["processing_ms"], latency["ms"]) == (None, None) and latency["frames"] == 8
