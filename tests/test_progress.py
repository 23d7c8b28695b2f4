"""Long work reports its progress through one hook: nested tasks that reach their totals,
and nothing at all when nobody listens."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SHARED_DATA
from wigwag import progress
from wigwag.learn.datasets import append_takahashi_rows, read_landmark_dataset
from wigwag.learn.training import train_model
from wigwag.progress import RecordingReporter

KAZUHITO = SHARED_DATA / "hand_landmarks" / "kazuhito" / "keypoint.csv"


def test_nested_tasks_reach_their_totals_and_close_in_order() -> None:
    seen = RecordingReporter()
    with progress.reporting(seen):
        for _ in progress.track(range(3), "folds"):
            with progress.task("epochs", total=4) as bar:
                for _ in range(4):
                    bar.advance(loss=0.1)
    assert seen.completed == {"folds": 3, "epochs": 12}
    assert seen.totals == {"folds": [3], "epochs": [4, 4, 4]}
    assert seen.open_tasks == [] and seen.calls[0] == ("start", "folds", 3) and seen.calls[-1] == ("done",)


def test_without_a_reporter_nothing_listens_and_the_items_all_come() -> None:
    assert not progress.is_reporting()
    assert list(progress.track(iter("abc"), "letters")) == ["a", "b", "c"]


def test_a_task_is_closed_when_its_block_raises() -> None:
    seen = RecordingReporter()
    with progress.reporting(seen), pytest.raises(ValueError), progress.task("work", total=2):
        raise ValueError("boom")
    assert seen.open_tasks == []
    assert not progress.is_reporting()  # the block's reporter is gone with the block


@pytest.mark.realdata
def test_training_a_hand_model_reports_the_model_its_nets_and_their_epochs(tmp_path: Path) -> None:
    if not KAZUHITO.exists():
        pytest.skip(f"real data not found at {KAZUHITO}")
    whole = read_landmark_dataset(KAZUHITO)
    small = tmp_path / "small.csv"
    for label in ("Open", "Close", "Pointer"):
        append_takahashi_rows(small, label, whole.points[whole.labels == label][::10])
    seen = RecordingReporter()
    with progress.reporting(seen):
        result = train_model(read_landmark_dataset(small), n_models=2, max_iter=40)
    assert result.evaluation is not None
    assert seen.totals["hand model: fit, then score"] == [2]
    assert seen.completed["hand model: fit, then score"] == 2
    assert seen.totals["nets"] == [2] and seen.completed["nets"] == 2
    # One epochs task per net, each advanced once per epoch it ran.
    assert seen.totals["epochs"] == [40, 40]
    assert 2 <= seen.completed["epochs"] <= 80
    assert seen.open_tasks == []


def test_the_dtw_distances_are_the_same_when_reported_in_blocks() -> None:
    from wigwag.recognizers.sequence.dtw import dtw_distance_matrix

    rng = np.random.default_rng(0)
    a = [rng.normal(size=(12, 2)) for _ in range(150)]
    b = [rng.normal(size=(10, 2)) for _ in range(5)]
    quiet = dtw_distance_matrix(a, b, window=3)
    seen = RecordingReporter()
    with progress.reporting(seen):
        reported = dtw_distance_matrix(a, b, window=3)
    np.testing.assert_allclose(reported, quiet)
    assert seen.completed["DTW distances"] == 150 == seen.totals["DTW distances"][0]
