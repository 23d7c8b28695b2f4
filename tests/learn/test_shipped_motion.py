"""The shipped fingertip_paths spotter and traffic arm classifier, rebuilt from the real
data by their recipes, meet their figures' goals (the integrator's reproduction test
compares their answers with the shipped files)."""

from __future__ import annotations

from pathlib import Path

import pytest

from wigwag.learn.shipped import fingertip_paths, traffic
from wigwag.learn.shipped.recipe import FIGURE_KINDS, Figure
from wigwag.models import resolve_model
from wigwag.recognizers.spotting.frames import FrameSpotter

pytestmark = pytest.mark.realdata


def _figure(figures: list[Figure], starts: str) -> float:
    (figure,) = [f for f in figures if f.what.startswith(starts)]
    return figure.value


def _needs(root: Path, *paths: Path) -> None:
    for path in paths:
        if not (root / path).exists():
            pytest.skip(f"real data not found at {root / path}")


@pytest.fixture(scope="module")
def fingertip_model() -> tuple[Path, Path]:
    from tests.conftest import SHARED_DATA

    _needs(SHARED_DATA, fingertip_paths.KAZUHITO)
    # The shipped file: tests/learn/test_shipped_models.py checks that a rebuild answers as it does.
    return SHARED_DATA, Path(resolve_model("fingertip_paths"))


@pytest.fixture(scope="module")
def traffic_model() -> tuple[Path, Path]:
    from tests.conftest import SHARED_DATA

    _needs(SHARED_DATA, traffic.POSES)
    # The shipped file: tests/learn/test_shipped_models.py checks that a rebuild answers as it does.
    return SHARED_DATA, Path(resolve_model("traffic"))


def test_fingertip_paths_records_stop_as_its_still_label_and_names_only_real_classes(
    fingertip_model: tuple[Path, Path],
) -> None:
    root, model = fingertip_model
    spotter = FrameSpotter.load(model)
    assert spotter.meta_["trained_on"]["still_labels"] == ["Stop"]
    # Trained without SFINGE3D (its card names it, as evaluation data only).
    assert "Sequences_dev" not in str(spotter.meta_["trained_on"])
    answers = fingertip_paths.sample(root, model)
    assert 100 <= len(answers) <= 500
    assert set(answers) <= {"Clockwise", "Counter Clockwise", "Move", "Stop", "nothing"}


def test_fingertip_paths_finds_the_held_out_gestures_and_fires_rarely_on_unseen_motion(
    fingertip_model: tuple[Path, Path],
) -> None:
    root, model = fingertip_model
    figures = fingertip_paths.evaluate(root, model)
    assert {f.kind for f in figures} <= set(FIGURE_KINDS)
    assert _figure(figures, "dynamic gestures detected (SFINGE3D rule)") >= 0.80
    assert _figure(figures, "false detections per true gesture, between the held-out Stop") <= 0.02
    assert _figure(figures, "false detections per minute of generated") <= 0.5
    if (root / fingertip_paths.SFINGE3D).is_dir():
        assert _figure(figures, "dynamic gestures detected, between real") >= 0.70
        assert _figure(figures, "false detections per true gesture, between real") <= 0.05
        assert _figure(figures, "false detections per minute of real") <= 1.0
    if (root / fingertip_paths.ASL_ONE_FINGER).is_file():
        assert _figure(figures, "detections of Clockwise, Counter Clockwise or Move per 'Static'") == 0.0
        assert _figure(figures, "detections of Clockwise, Counter Clockwise or Move per 'Z'") <= 0.2
    if (root / fingertip_paths.OPEN_HAND).is_file():
        assert _figure(figures, "dynamic gestures reported while the hand is held still") == 0
        # The hand is raised and lowered first: one Move for that at most, never a circle.
        assert _figure(figures, "dynamic gestures reported over the whole video") <= 1


def test_traffic_names_the_signals_and_rejects_poses_it_never_saw(traffic_model: tuple[Path, Path]) -> None:
    root, model = traffic_model
    figures = traffic.evaluate(root, model)
    assert _figure(figures, "shipped classifier: Traffic_* signals named right") >= 0.92
    assert _figure(figures, "shipped classifier: the 14 non-signal classes answered nothing") >= 0.98
    assert _figure(figures, "false accepts") <= 0.03
    if (root / traffic.STREET).is_file():
        assert _figure(figures, "motion commands sent while nobody signals") == 0
        assert _figure(figures, "frames of people walking answered as a signal") <= 0.02
    answers = traffic.sample(root, model)
    assert 100 <= len(answers) <= 500 and "nothing" in answers


def test_traffic_moves_no_robot_in_a_street_where_nobody_signals(
    traffic_model: tuple[Path, Path], tmp_path: Path
) -> None:
    from tests.logcheck import read_log
    from wigwag.app import teleop_choice
    from wigwag.cli.run import run

    root, model = traffic_model
    assert teleop_choice(None, gestures=str(model)) == "traffic"
    video = root / "media/videos/street_multi_person.avi"
    _needs(root, video)
    log = tmp_path / "run.jsonl"
    assert run(source=str(video), gestures=str(model), robot="log", log=log) == 0
    lines = read_log(log)
    assert len(lines) >= 200
    assert not [c for line in lines for c in line["commands"] if c["type"] == "velocity"]
