"""Per-hand and two-hand answers on composited real footage: ``wigwag run --hands canned
--two-hands canned --max-hands 2`` on clips built at test time from thumbs_up.mp4 (the left
half of each frame beside its own mirror) and open_hand.mp4 (benchmarks/eval_two_hands_composite.py).

Composited real: the hands are real pixels, but the second hand is a mirror image of the
first (or of open_hand.mp4's hand), not one person's other hand."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from benchmarks.eval_two_hands_composite import FIRST, build_clip, load_videos, run_clip
from tests.logcheck import read_log

pytestmark = [pytest.mark.realdata, pytest.mark.slow]

#: The test's clips are shorter than the benchmark's: both hands from frame 20 to 100 (the
#: thumbs are up from frame 53), then the real hand alone to frame 130.
SPLIT, LAST = 100, 130
SPLIT_T = (SPLIT - FIRST) / 25.0
#: The per-hand and open-palm clips stop here: 37 frames with the thumb up.
SHORT = 90
#: The one-hand answers either hand may give on its way up: each with its side.
SIDED = {(name, side) for name in ("closed_fist", "thumb_up") for side in ("left", "right")}


@pytest.fixture(scope="module")
def videos() -> dict[str, list[np.ndarray]]:
    try:
        return load_videos(("thumbs",), stop=LAST) | load_videos(("palm",), stop=SHORT)
    except FileNotFoundError as missing:
        pytest.skip(str(missing))


@pytest.fixture(scope="module")
def both_then_one(videos: dict[str, list[np.ndarray]], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("clips") / "both_then_one.mp4"
    return build_clip("both_then_one", out, videos=videos, split=SPLIT, last=LAST)


def _run(clip: Path, log: Path, frames: int = LAST - FIRST, **options: Any) -> list[dict[str, Any]]:
    run_clip(clip, log, **options)
    lines = read_log(log)[:-1]
    assert len(lines) == frames
    return lines


def _answers(lines: list[dict[str, Any]]) -> set[tuple[str, str]]:
    return {(g["name"], g["hand"]) for line in lines for g in line["gestures"] if g["name"] != "nothing"}


def _events(lines: list[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(line["event"]["name"] for line in lines if line["event"]))


def _linear(lines: list[dict[str, Any]]) -> list[float]:
    return [c["linear"] for line in lines for c in line["commands"] if c["type"] == "velocity"]


def test_two_real_thumbs_go_forward_faster_and_one_thumb_answers_as_before(
    both_then_one: Path, tmp_path: Path
) -> None:
    lines = _run(both_then_one, tmp_path / "run.jsonl")
    both = [line for line in lines if line["t"] < SPLIT_T]
    one = [line for line in lines if line["t"] >= SPLIT_T]
    # Both hands rise as fists, each with its own side, then make the pair: in 40 or more of
    # the 47 frames from frame 53, when both thumbs are up (a hand MediaPipe misses for a
    # frame leaves the other's one-hand answer).
    assert {("closed_fist", "right"), ("closed_fist", "left"), ("both_thumbs_up", "both")} <= _answers(both)
    assert _answers(both) <= {*SIDED, ("both_thumbs_up", "both")}
    pairs = [line for line in both if [g["name"] for g in line["gestures"]] == ["both_thumbs_up"]]
    assert len(pairs) >= 40
    assert _events(both) == ["closed_fist", "both_thumbs_up"]
    assert max(_linear(both)) == pytest.approx(0.4)
    assert "both_thumbs_up" not in {g["name"] for line in one for g in line["gestures"]}
    # The mirrored hand gone: the real right hand's plain one-hand answer, at canned's speed.
    assert _answers(one) == {("thumb_up", "right")}
    assert _events(one)[-1] == "thumb_up"
    assert _linear(one)[-1] == pytest.approx(0.25)  # 10 frames to the event, then 5 to slow down
    assert not [c for line in lines for c in line["commands"] if c["type"] == "velocity" and c["angular"]]


def test_mirrored_swaps_every_side_and_keeps_the_pair(both_then_one: Path, tmp_path: Path) -> None:
    lines = _run(both_then_one, tmp_path / "mirrored.jsonl", mirrored=True)
    assert _answers(lines) == {
        ("closed_fist", "left"),
        ("closed_fist", "right"),
        ("both_thumbs_up", "both"),
        ("thumb_up", "left"),  # the real right hand, taken for a left one in a mirrored image
    }
    assert _events(lines) == ["closed_fist", "both_thumbs_up", "thumb_up"]


def test_a_per_hand_entry_names_one_of_two_real_hands_in_the_same_frames(
    videos: dict[str, list[np.ndarray]], tmp_path: Path
) -> None:
    # A user's pairs file: the left hand's thumb up is its own answer; the right's stays plain.
    pairs = tmp_path / "left_thumb.yaml"
    pairs.write_text("hands:\n  - {shape: thumb_up, hand: left}\n")
    clip = build_clip("both_then_one", tmp_path / "both.mp4", videos=videos, split=SHORT, last=SHORT)
    lines = _run(clip, tmp_path / "per_hand.jsonl", frames=SHORT - FIRST, two_hands=str(pairs))
    named = [{(g["name"], g["hand"]) for g in line["gestures"]} for line in lines]
    assert sum(found == {("left:thumb_up", "left"), ("thumb_up", "right")} for found in named) >= 30
    assert "left:thumb_up" in _events(lines)


def test_an_open_palm_beside_a_surer_thumb_up_stops_the_robot(
    videos: dict[str, list[np.ndarray]], tmp_path: Path
) -> None:
    clip = build_clip("palm_and_thumb", tmp_path / "palm.mp4", videos=videos, last=SHORT)
    lines = _run(clip, tmp_path / "palm.jsonl", frames=SHORT - FIRST)
    assert ("open_palm", "left") in _answers(lines) and ("thumb_up", "right") in _answers(lines)
    assert "open_palm" in _events(lines)
    assert not [v for v in _linear(lines) if v > 0]
