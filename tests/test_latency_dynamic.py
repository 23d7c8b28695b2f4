"""Dynamic gestures reported live by the online frame spotter, on SFINGE3D recordings 19-24
held apart (trained as ``train --recordings`` does, on 1-18 and the Dictionary): issue 26's
goal of a report at most 10 frames after the gesture ends (p50 over the dynamic gestures),
with detection >= 0.90 and <= 0.15 false per gesture by the SFINGE3D rule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmarks.bench_latency import DYNAMIC_GOAL_FRAMES, dynamic_instances, dynamic_spotter
from wigwag.learn.sequences import SFINGE3D_DYNAMIC
from wigwag.learn.spotting.frames import score_recordings

pytestmark = [pytest.mark.realdata, pytest.mark.slow]


def test_the_online_spotter_reports_dynamic_gestures_within_10_frames_of_their_end(shared_data: Path) -> None:
    if not (shared_data / "sequences" / "sfinge3d" / "Sequences_dev").is_dir():
        pytest.skip("SFINGE3D recordings absent from ../shared/data")
    spotter, held_apart = dynamic_spotter(quick=False)
    assert [r.name for r in held_apart] == [f"{n}.txt" for n in range(19, 25)]
    instances, spotted = dynamic_instances(spotter, held_apart)
    after = [i["frames_after_end"] for i in instances if i["dynamic"] and i["frames_after_end"] is not None]
    p50 = float(np.percentile(after, 50))
    assert p50 <= DYNAMIC_GOAL_FRAMES, (
        f"online report p50 {p50} frames after the end, goal {DYNAMIC_GOAL_FRAMES}"
    )
    live = score_recordings(spotted, held_apart, only=SFINGE3D_DYNAMIC)
    assert live["detection_rate"] >= 0.90 and live["false_per_gesture"] <= 0.15, live
    # Live and whole-recording spotting name the same performances from the same frames;
    # only an online report's end (the frame that confirmed it) and score differ.
    for recording, reported in zip(held_apart, spotted, strict=True):
        whole = spotter.spot(recording.frames)
        assert [(d.name, d.start) for d in reported] == [(d.name, d.start) for d in whole]
        assert all(r.end <= w.end for r, w in zip(reported, whole, strict=True))
