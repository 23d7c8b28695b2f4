"""Progress on stderr for a terminal, none for --json; the run summary's refusals and the
automaton's final state; a refusal that stays on the overlay long enough to read."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rich.console import Console

import wigwag.cli.program
import wigwag.pipeline
from wigwag import progress
from wigwag.app import build_pipeline
from wigwag.cli.progress import RichReporter
from wigwag.cli.run import run
from wigwag.skeletons import BODY25, convert
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator

#: Forward starts a long drive to E; every gesture after it is refused while it runs.
AUTOMATON = """\
initial_state: q0
cooldown: 1.0
always:
  stop: stop
transitions:
  - {from: q0, to: q1, with: forward, action: {type: set_navigation_goal, coordinate: E}}
  - {from: q1, to: q0, with: left, action: none}
"""
SCRIPT = tuple(
    ScriptStep(pose, hold)
    for pose, hold in [("rest", 1.0), ("forward", 1.5), ("rest", 0.5), ("left", 1.5), ("rest", 0.5),
                       ("right", 1.5), ("rest", 0.5), ("left", 1.5)]
)  # fmt: skip


def _operator() -> SyntheticOperator:
    return SyntheticOperator(SCRIPT, dropout=0.0)


@pytest.fixture(scope="module")
def frames(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The scripted operator as OpenPose JSON, one file per frame (what ``run`` reads)."""
    folder = tmp_path_factory.mktemp("frames")
    operator = _operator()
    size = np.array([operator.width, operator.height])
    for frame in operator:
        people = []
        for skeleton in frame.skeletons or ():
            points = convert(skeleton, BODY25).points[:, :2] * size
            found = np.isfinite(points).all(axis=1)
            rows = np.column_stack([np.where(found[:, None], points, 0.0), found * 0.8])
            people.append({"pose_keypoints_2d": [round(float(v), 3) for v in rows.ravel()]})
        (folder / f"frame_{frame.index:06d}_keypoints.json").write_text(json.dumps({"people": people}))
    return folder


@pytest.fixture(scope="module")
def automaton(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("automaton") / "drive.yaml"
    path.write_text(AUTOMATON)
    return path


@pytest.fixture
def terminal(monkeypatch: pytest.MonkeyPatch) -> io.StringIO:
    """The CLI's stderr as a terminal that writes into a buffer."""
    buffer = io.StringIO()
    monkeypatch.setattr(wigwag.cli.program, "errors", Console(file=buffer, force_terminal=True, width=100))
    return buffer


@pytest.mark.slow
def test_run_on_a_terminal_shows_frames_done_of_the_total_on_stderr(
    frames: Path, terminal: io.StringIO, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run(source=str(frames), robot="log") == 0
    total = len(list(frames.iterdir()))
    shown = terminal.getvalue()
    assert "frames" in shown and f"/{total}" in shown
    assert "━" not in capsys.readouterr().out  # no bar among the summary on stdout


@pytest.mark.slow
def test_run_with_json_prints_no_progress_even_on_a_terminal(
    frames: Path, terminal: io.StringIO, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run(source=str(frames), robot="log", json_summary=True) == 0
    assert terminal.getvalue() == ""
    json.loads(capsys.readouterr().out)  # stdout is the JSON alone


def test_no_progress_when_stderr_is_not_a_terminal(
    frames: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    buffer = io.StringIO()
    monkeypatch.setattr(wigwag.cli.program, "errors", Console(file=buffer))
    assert run(source=str(frames), robot="log") == 0
    assert buffer.getvalue() == ""


def test_the_summary_counts_the_refusals_by_reason_and_gives_the_final_automaton_state(
    frames: Path, automaton: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    options: dict[str, Any] = {"source": str(frames), "automaton": str(automaton), "world": "warehouse"}
    assert run(**options) == 0
    said = " ".join(capsys.readouterr().out.split())
    assert "automaton at the end │ q1, still waiting for set_navigation_goal E" in said
    assert "refused inputs │ 3: 3× waiting for set_navigation_goal E" in said
    assert run(**options, json_summary=True) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["automaton"] == {"state": "q1", "pending": "set_navigation_goal E"}
    assert summary["refusals"] == {
        "count": 3,
        "reasons": [{"reason": "waiting for set_navigation_goal E", "count": 3}],
    }


def test_a_teleop_run_gives_no_automaton_and_no_refusals(
    frames: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run(source=str(frames), robot="log", json_summary=True) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["automaton"] is None and summary["refusals"] == {"count": 0, "reasons": []}
    assert run(source=str(frames), robot="log") == 0
    assert "refused inputs" not in capsys.readouterr().out


class _Discard:
    def write(self, image: np.ndarray) -> bool | None:
        return None

    def close(self) -> None:
        pass


@pytest.mark.slow
def test_the_overlay_shows_a_refusal_for_two_seconds_not_one_frame(
    automaton: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    notes: list[tuple[float, tuple[str, ...]]] = []

    def keep(image: np.ndarray, info: Any) -> np.ndarray:
        notes.append((len(notes) / 15.0, info.notes))  # the operator's 15 fps
        return image  # what is drawn is not the point here: what it is told to draw is

    monkeypatch.setattr(wigwag.pipeline, "draw_overlay", keep)
    pipeline = build_pipeline(
        _operator(), automaton=str(automaton), world="warehouse", robot="sim", sinks=[_Discard()]
    )
    refused_at = [t for t, _ in pipeline.run().events][1:]  # the gestures after forward
    shown = [t for t, lines in notes if any(line.startswith("refused: waiting for") for line in lines)]
    first = [t for t in shown if refused_at[0] - 0.01 <= t < refused_at[1] - 0.01]
    # Shown from the refusal's frame on, for 2 s of frames (30 at 15 fps), then gone.
    assert len(first) == 30 and first[0] == pytest.approx(refused_at[0], abs=0.01)
    assert first[-1] == pytest.approx(refused_at[0] + 2.0 - 1 / 15, abs=0.01)


# ------------------------------------------------------------------ nested bars


@pytest.fixture
def bars() -> RichReporter:
    """The CLI's reporter, drawing on a terminal that writes into a buffer."""
    return RichReporter(Console(file=io.StringIO(), force_terminal=True, width=100))


def test_an_outer_bar_counts_each_inner_task_as_it_ends(bars: RichReporter) -> None:
    """Training's nets (each with its epochs): the outer count is on the display as soon
    as each inner task ends, not held back by the inner task's own pushes."""
    with progress.reporting(bars), progress.task("nets", total=3) as outer:
        for net in range(3):
            with progress.task("epochs", total=40) as inner:
                for _ in range(40):
                    inner.advance(loss=0.5)
            outer.advance()
            assert bars.shown()["nets"] == (net + 1, 3)
    assert bars.shown() == {}  # every bar gone with its task


def test_an_outer_bar_shows_its_steps_while_its_next_inner_task_runs(bars: RichReporter) -> None:
    """eval --open-set advances its models' bar as each model starts: what it says then
    is on the display for the whole of the (long) inner task."""
    with progress.reporting(bars), progress.task("open-set models", total=4) as outer:
        outer.advance(0, model="leaving out Close")
        outer.advance(1, model="leaving out Open")  # within 0.1 s of the first: held back
        with progress.task("nets", total=3):
            assert bars.shown()["open-set models"] == (1, 4)
            assert bars.shown()["nets"] == (0, 3)
