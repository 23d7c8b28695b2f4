"""The operator kept while a real walker crosses in front of them, on composited real video.

Issue 27 item 4. The clip is built here, into ``tmp_path``, from two real videos
(``benchmarks/bench_crossing_video.py`` says how): the person of ``thumbs_up.mp4`` is the
operator, and the woman in the blue jacket of ``street_multi_person.avi``, cut out by
MediaPipe Pose's segmentation, walks across in front of them at their size (1.0x). On
this clip the operator used to be lost: MultiPose found them again only after more than
``lost_after`` (1.0 s). Now MultiPose searches their last place while they are missing
(estimators/operator_search.py) and the tracker holds a covered operator
(tracking.COVER_HOLD_S). Nothing made from the street video is kept (its licence is
non-commercial research). The run is
``wigwag run --source clip.mp4 --max-people 3 --tracker-events --tracker-lost-after 1.0``
(through :func:`wigwag.app.build_pipeline`, as the command runs it, with a tap that sees
which skeleton the tracker answered); MultiPose finds the people.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks.bench_crossing_video import OPERATOR_VIDEO, WALKER_VIDEO, build_clip, run_clip

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


def test_the_operator_is_kept_in_every_frame_a_real_walker_crosses_in_front(tmp_path: Path) -> None:
    for path in (OPERATOR_VIDEO, WALKER_VIDEO):
        if not path.is_file():
            pytest.skip(f"real video not found at {path} (tests read ../shared/data beside the repository)")
    # The walker enters at 0.4 s, stands beside the operator for 0.4 s, then crosses in
    # 1.2 s, her head the size of the operator's (1.0x): 70 frames at 25 fps.
    clip = build_clip(tmp_path / "crossing.mp4", size=1.0, frames=70, enter=10, pause_s=0.4, crossing_s=1.2)
    log = tmp_path / "run.jsonl"
    verdict = run_clip(clip, log, appearance=True, lost_after=1.0)
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    frames = [line for line in lines if line.get("frame") is not None]
    assert len(frames) == len(verdict.who) == 70
    # MultiPose saw the walker beside the operator before she crossed, and she crossed
    # their upper body for half a second or more.
    assert sum(line["people"] >= 2 for line in frames[10:30]) >= 5
    assert len(verdict.crossing) >= 10
    # Kept: on every frame the tracker answers the operator, or nobody while she hides
    # them; never the walker, and never a new operator (one track, seen again after).
    assert all(who in ("operator", None) for who in verdict.who), verdict.who
    assert sum(who is None for who in verdict.who) >= 5  # she really hid the operator
    assert verdict.kept and verdict.who[-20:] == ["operator"] * 20, verdict.who
    events = [f"{e['event']} {e['track']}" for e in verdict.events]
    assert events[0] == "chosen 0" and "covered 0" in events, events
    assert set(events[1:]) <= {"hidden 0", "covered 0", "kept 0", "reacquired 0"}, events
    # Neither person signals a marshalling command: the only command is the exit's stop.
    sent = [c["type"] for line in lines for c in line["commands"]]
    assert "velocity" not in sent, sent
