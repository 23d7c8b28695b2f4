"""Spotting gestures in SFINGE3D's real continuous recordings, scored on recordings held apart.

The goals of issue 11, by the dataset's rule (label right, start in [gt_start - 20,
gt_end]) on recordings the spotter never saw: a detection rate of at least 0.80 and at
most 0.25 false detections per true gesture, for all 13 gestures and for the 8 dynamic
ones. benchmarks/eval_spotting.py gives the README's 4-fold and leave-one-out figures.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests.conftest import SHARED_DATA
from wigwag.cli import app
from wigwag.learn.sequences import SFINGE3D_DYNAMIC, read_sfinge3d_dictionary, read_sfinge3d_recordings
from wigwag.learn.spotting.frames import score_recordings, spotter_training_streams
from wigwag.recognizers.spotting.frames import FrameSpotter

SFINGE3D = SHARED_DATA / "sequences" / "sfinge3d"
RECORDINGS = SFINGE3D / "Sequences_dev"
DETECTION_GOAL = 0.80
FALSE_GOAL = 0.25

pytestmark = [
    pytest.mark.realdata,
    pytest.mark.skipif(not RECORDINGS.is_dir(), reason=f"SFINGE3D recordings not found at {RECORDINGS}"),
]


def test_two_fold_over_recordings_meets_the_goals_for_all_and_for_dynamic_gestures() -> None:
    """Each half of the recordings scored by a spotter trained on the other half and the
    Dictionary: every scored recording is unseen."""
    dictionary = read_sfinge3d_dictionary(SFINGE3D)
    recordings = read_sfinge3d_recordings(RECORDINGS)
    assert len(recordings) == 24
    found: list[list] = [[] for _ in recordings]  # type: ignore[type-arg]
    for fold in (0, 1):
        train = [r for i, r in enumerate(recordings) if i % 2 != fold]
        spotter = FrameSpotter()
        spotter.fit(*spotter_training_streams(dictionary, train))
        for i, recording in enumerate(recordings):
            if i % 2 == fold:
                found[i] = spotter.spot(recording.frames)
    every = score_recordings(found, recordings)
    dynamic = score_recordings(found, recordings, only=SFINGE3D_DYNAMIC)
    print({"all": every, "dynamic": dynamic})
    assert every["gestures"] == 98 and dynamic["gestures"] == 62
    for score in (every, dynamic):
        assert score["detection_rate"] >= DETECTION_GOAL
        assert score["false_per_gesture"] <= FALSE_GOAL


def test_the_cli_trains_on_recordings_reports_the_held_apart_ones_and_spots_as_json(tmp_path: Path) -> None:
    runner = CliRunner()
    model = tmp_path / "spotter.npz"
    trained = runner.invoke(
        app,
        [
            "train",
            str(SFINGE3D / "Dictionary"),
            "--recordings",
            str(RECORDINGS),
            "--out",
            str(model),
            "--json",
        ],
    )
    assert trained.exit_code == 0, trained.output
    summary = json.loads(trained.output)
    assert summary["test_recordings"] == [f"{n}.txt" for n in range(19, 25)]
    held_apart = summary["held_apart"]
    assert held_apart["detection_rate"] >= DETECTION_GOAL
    assert held_apart["false_per_gesture"] <= FALSE_GOAL

    spotted = runner.invoke(app, ["spot", str(RECORDINGS / "21.txt"), "--model", str(model), "--json"])
    assert spotted.exit_code == 0, spotted.output
    detections = json.loads(spotted.output)
    assert detections and all(set(d) == {"name", "start", "end", "score"} for d in detections)
    # 21.txt holds two, swipe_O and one (sequencesGT.csv line 21).
    assert [d["name"] for d in detections] == ["two", "swipe_O", "one"]

    scored = runner.invoke(app, ["eval", str(RECORDINGS), "--model", str(model), "--json"])
    assert scored.exit_code == 0, scored.output
    report = json.loads(scored.output)
    # The eval knows which recordings trained the model, so their figures are flagged.
    assert report["recordings_seen_in_training"] == [f"{n}.txt" for n in range(1, 19)]
    assert report["dynamic"]["gestures"] + report["static"]["gestures"] == report["all"]["gestures"]
    # Both rules are reported; the SHREC 2022 rule also wants the boundaries right.
    strict = report["shrec2022"]
    assert strict["all"]["rule"] == "shrec2022" and strict["all"]["gestures"] == report["all"]["gestures"]
    assert summary["held_apart_shrec2022"]["gestures"] == held_apart["gestures"]


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # 5 iterations: a tiny model
def test_a_leap_model_refuses_rows_of_another_width(tmp_path: Path) -> None:
    runner = CliRunner()
    model = tmp_path / "spotter.npz"
    spotter = FrameSpotter(hidden=(8,), max_iter=5)
    recordings = read_sfinge3d_recordings(RECORDINGS)[:2]
    spotter.fit(*spotter_training_streams(None, recordings))
    spotter.save(model)
    csv = tmp_path / "rows.csv"
    csv.write_text("\n".join(",".join(["0.5"] * 22) for _ in range(40)) + "\n")
    result = runner.invoke(app, ["spot", str(csv), "--model", str(model)])
    assert result.exit_code == 2
    assert "22 values per frame" in result.output and "140" in result.output
