"""The shipped models as a user meets them: `wigwag run` by name in a bare folder, on real
photos and videos none of them trained on, scored against labels made by eye
(benchmarks/labels/shipped_media.yaml)."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmarks.eval_shipped_models import CASES, HAND_SOURCES, pooled, run_case

# Each case is `wigwag run` in its own process, as a user starts it.
pytestmark = [pytest.mark.subprocess, pytest.mark.slow]


@pytest.mark.realdata
def test_the_canned_set_names_unseen_gestures_and_rejects_other_shapes(shared_data: Path) -> None:
    results = [run_case(case, quick=False) for case in CASES if case.model == "canned"]
    assert {r["source"] for r in results} == set(HAND_SOURCES)
    assert not [r for r in results if "error" in r]
    canned = pooled(results)["canned"]
    # The goals: at least 0.90 of gesture frames named right, at most 0.05 of other
    # shapes accepted (measured 0.980 and 0.000).
    assert canned["named_right_share"] >= 0.90, canned
    assert canned["accepted_share"] <= 0.05, canned


@pytest.mark.realdata
@pytest.mark.parametrize("model", ["traffic", "fingertip_paths"])
def test_a_shipped_model_sends_no_motion_when_nobody_signals(model: str, shared_data: Path) -> None:
    (case,) = [case for case in CASES if case.model == model]
    result = run_case(case, quick=False)
    assert "error" not in result, result
    assert result["frames"] > 150
    assert result["moving_commands"] == 0, result
