"""Spotting gestures in SFINGE3D's real continuous recordings, on recordings the model never saw.

    .venv/bin/python benchmarks/eval_spotting.py [--json out.json] [--quick]

The 24 recordings of ``Sequences_dev`` (3-5 gestures each, static ones included, with
non-gesture hand motion between them) are cut into 4 folds by recording (recording i is in
fold i mod 4). Each fold is scored by a frame spotter trained on the other 18 recordings
and the whole Dictionary (468 isolated gestures), by the dataset's rule: a detection is
correct when its label matches and its start lies in [gt_start - 20, gt_end]; everything
else is a false detection. Reported for all 13 gestures, the 8 dynamic and the 5 static,
and again by the stricter SHREC 2022 rule (label right, the detection covers at least half
of the gesture and is at most twice its length), under ``shrec2022``.

Three protocols:

- ``defaults``: the spotter's options as ``wigwag train --recordings`` sets them
  (``TRAINED_SPOTTER_OPTIONS``: online, merge_gap 10, extend_end 8, the last two chosen
  by leave-3-out over recordings 1-18, which 3 of the 4 folds score). The constructor's
  defaults (context half-width, smoothing, threshold, shortest run) were chosen while
  looking at this same 4-fold protocol: the figure is optimistic by those choices;
- ``nested``: the post-processing options (threshold, shortest run, gap bridging) are
  chosen inside each training fold, by a 3-fold cross-validation over its 18 recordings,
  then applied to the held-apart fold: nothing about the scored recordings is used;
- ``leave-one-out``: each recording scored by a spotter trained on the other 23 (defaults).

``--quick`` runs ``defaults`` only. tests/learn/test_realdata_spotting.py asserts the goals
(detection >= 0.80, <= 0.25 false detections per true gesture) on held-apart recordings.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from rich.progress import track

from wigwag.learn.sequences import (
    SFINGE3D_CLASSES,
    SFINGE3D_DYNAMIC,
    LabelledRecording,
    SequenceDataset,
    read_sfinge3d_dictionary,
    read_sfinge3d_recordings,
)
from wigwag.learn.spotting.frames import TRAINED_SPOTTER_OPTIONS, score_recordings, spotter_training_streams
from wigwag.recognizers.spotting.detector import Detection
from wigwag.recognizers.spotting.frames import FrameSpotter

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
SFINGE3D = DATA / "sequences" / "sfinge3d"
STATIC = tuple(c for c in SFINGE3D_CLASSES if c not in SFINGE3D_DYNAMIC)
#: Post-processing options the nested protocol chooses among (inside each training fold).
GRID = {"threshold": (0.5, 0.6, 0.7), "min_frames": (8, 12, 16), "merge_gap": (4, 6, 10)}


def folds(recordings: Sequence[LabelledRecording], k: int) -> list[tuple[list[int], list[int]]]:
    """(train, test) indices with recording i in fold i mod k."""
    return [
        ([i for i in range(len(recordings)) if i % k != f], [i for i in range(len(recordings)) if i % k == f])
        for f in range(k)
    ]


def fit(dictionary: SequenceDataset, recordings: Sequence[LabelledRecording], **options: Any) -> FrameSpotter:
    """A spotter with ``wigwag train --recordings``'s options (``options`` on top)."""
    spotter = FrameSpotter(**{**TRAINED_SPOTTER_OPTIONS, **options})
    return spotter.fit(*spotter_training_streams(dictionary, recordings, none_label=spotter.none_label))


def scores(found: Sequence[Sequence[Detection]], recordings: Sequence[LabelledRecording]) -> dict[str, Any]:
    """All, dynamic and static gestures by the SFINGE3D rule, and under ``shrec2022`` by
    the SHREC 2022 rule."""
    parts: dict[str, Any] = {"all": None, "dynamic": SFINGE3D_DYNAMIC, "static": STATIC}

    def by(rule: str) -> dict[str, Any]:
        return {
            part: score_recordings(found, recordings, only=only, rule=rule) for part, only in parts.items()
        }

    return {**by("sfinge3d"), "shrec2022": by("shrec2022")}


def _objective(score: dict[str, Any]) -> float:
    return float(score["detection_rate"] - score["false_per_gesture"])


def cross_validate(
    dictionary: SequenceDataset, recordings: list[LabelledRecording], k: int, *, nested: bool = False
) -> dict[str, Any]:
    """Every recording scored by a spotter that never saw it; with ``nested``, the
    post-processing is chosen by an inner cross-validation over the training recordings."""
    found: list[list[Detection]] = [[] for _ in recordings]
    chosen = []
    started = time.perf_counter()
    for train, test in track(folds(recordings, k), description=f"{k}-fold{' nested' if nested else ''}"):
        spotter = fit(dictionary, [recordings[i] for i in train])
        if nested:
            best = choose_post_processing(dictionary, [recordings[i] for i in train])
            chosen.append(best)
            spotter = copy.copy(spotter)
            for name, value in best.items():
                setattr(spotter, name, value)
        for i in test:
            found[i] = spotter.spot(recordings[i].frames)
    result = scores(found, recordings)
    result["seconds"] = round(time.perf_counter() - started, 1)
    result["per_class_recall"] = per_class_recall(found, recordings)
    if nested:
        result["chosen"] = chosen
    return result


def choose_post_processing(
    dictionary: SequenceDataset, recordings: list[LabelledRecording]
) -> dict[str, Any]:
    """The grid's best options by detection rate minus false detections per true gesture,
    on frame probabilities out of a 3-fold cross-validation over ``recordings``."""
    proba: list[np.ndarray] = [np.empty(0) for _ in recordings]
    for train, test in folds(recordings, 3):
        inner = fit(dictionary, [recordings[i] for i in train])
        for i in test:
            proba[i] = inner.frame_proba(recordings[i].frames)
    # Every inner spotter knows the same classes (the Dictionary holds all 13 and none),
    # so the last one turns any fold's probabilities into performances.
    template = inner
    best: tuple[float, dict[str, Any]] = (-np.inf, {})
    for values in itertools.product(*GRID.values()):
        options = dict(zip(GRID, values, strict=True))
        trial = copy.copy(template)
        for name, value in options.items():
            setattr(trial, name, value)
        found = [trial.performances(p) for p in proba]
        value = _objective(score_recordings(found, recordings))
        if value > best[0]:
            best = (value, options)
    return best[1]


def per_class_recall(
    found: Sequence[Sequence[Detection]], recordings: Sequence[LabelledRecording]
) -> dict[str, float]:
    return {
        name: round(float(score_recordings(found, recordings, only=(name,))["detection_rate"] or 0.0), 3)
        for name in SFINGE3D_CLASSES
    }


def cost_per_frame(dictionary: SequenceDataset, recordings: list[LabelledRecording]) -> dict[str, float]:
    """Median microseconds of one live ``update`` and of a whole recording's ``spot`` per frame."""
    spotter = fit(dictionary, recordings[:18])
    frames = recordings[20].frames
    times = []
    for row in frames:
        started = time.perf_counter()
        spotter.update(row)
        times.append(time.perf_counter() - started)
    spotter.finish()
    started = time.perf_counter()
    spotter.spot(frames)
    batch = (time.perf_counter() - started) / len(frames)
    return {
        "update_median_us": round(1e6 * float(np.median(times)), 1),
        "spot_us_per_frame": round(1e6 * batch, 1),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    parser.add_argument("--quick", action="store_true", help="the defaults protocol only")
    args = parser.parse_args()
    if not (SFINGE3D / "Sequences_dev").is_dir():
        print(f"SFINGE3D recordings not found under {SFINGE3D}; nothing to measure", file=sys.stderr)
        return 1
    dictionary = read_sfinge3d_dictionary(SFINGE3D)
    recordings = read_sfinge3d_recordings(SFINGE3D / "Sequences_dev")
    results: dict[str, Any] = {
        "recordings": len(recordings),
        "gestures": sum(len(r.truth) for r in recordings),
        "defaults": cross_validate(dictionary, recordings, 4),
    }
    if not args.quick:
        results["nested"] = cross_validate(dictionary, recordings, 4, nested=True)
        results["leave_one_out"] = cross_validate(dictionary, recordings, len(recordings))
        results["cost"] = cost_per_frame(dictionary, recordings)
    for protocol in ("defaults", "nested", "leave_one_out"):
        if protocol in results:
            row = results[protocol]
            for rule, scored in (("SFINGE3D", row), ("SHREC 2022", row["shrec2022"])):
                text = "  ".join(
                    f"{part} {scored[part]['detection_rate']:.3f} / {scored[part]['false_per_gesture']:.3f}"
                    for part in ("all", "dynamic", "static")
                )
                where = f"{protocol:>14}, {rule:>10} rule"
                print(f"{where}: detection / false per gesture: {text}  ({row['seconds']} s)")
    print(json.dumps(results, indent=1))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
