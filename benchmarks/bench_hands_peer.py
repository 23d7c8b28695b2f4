"""wigwag's hands path against a Kazuhito00-style loop, side by side in one run (issue 15).

The peer is the main loop of Kazuhito00/hand-gesture-recognition-using-mediapipe's
``app.py`` without drawing, display or key handling: ``cv2.VideoCapture`` → the copy it
keeps for drawing (``copy.deepcopy``) → ``cvtColor(BGR2RGB)`` with ``flags.writeable``
off → ``mp.solutions.hands.Hands(static_image_mode=False, max_num_hands=1,
min_detection_confidence=0.7, min_tracking_confidence=0.5)`` → for each hand its landmark
list in pixels (``calc_landmark_list``), ``pre_process_landmark`` (relative to the
wrist, flattened, divided by the largest absolute value) and the keypoint classifier, a
42-20-10-3 ReLU/softmax MLP. Theirs is a TFLite model trained on ``keypoint.csv``; here it
is scikit-learn's ``MLPClassifier((20, 10))`` trained on that same file (from
``../shared/data/hand_landmarks/kazuhito``), run as their ``KeyPointClassifier.__call__``
runs it (one row, argmax of the output) by a numpy forward pass of the learned weights.
The image is not mirrored on either side (their app flips the camera; a file is left as
it is). Their point-history classifier (index fingertip, 16 frames) is left out, which
only makes the peer faster.

wigwag is ``wigwag run --source VIDEO --hands seed002 --robot log`` in process, built by
``build_pipeline`` as ``wigwag run`` builds it (no sinks, so nothing draws).

Both loops time their frame loop only (the MediaPipe graph, the model and the pipeline
are built before the clock starts) and run in this process, interleaved A B A B … for
each video, so a machine loaded by other work slows both alike: the ratio of each pair is
what counts, and the table gives medians. wigwag's hands default is MediaPipe's
palm-detection threshold, 0.5 (the peer's 0.7 missed hands in real photos: issue 23,
benchmarks/eval_hand_detection.py); a third run per pair is wigwag with the peer's 0.7, to
show that setting's share; the goal is judged on wigwag's defaults. Beside
frames per second (wall clock) the table gives CPU time per frame (``time.process_time``:
every thread of the process, MediaPipe's included), which other work on the machine
disturbs less. Also timed: bare ``Hands.process`` per frame with ``max_num_hands`` 1 and
2 on the same frames (decoded and converted beforehand).

A fourth run per pair is wigwag with ``--workers 2``: two MediaPipe graphs in worker
processes taking frames in turn (:class:`wigwag.estimators.ParallelHands`), issue 26's
first try at 1.25x the peer; a fifth is wigwag with ``--hands-model lite``, MediaPipe's
lite landmark model (its second try), whose landmarks are compared with the full model's
once per video as the two graphs' are. Each run also gives its per-frame latency, p50 and p95: for the
peer from ``cap.read()`` returning to its classifier's answer, for wigwag from the decoder
handing the frame out (on the read-ahead's thread) to the end of its pipeline step, wait in
the read-ahead's queue included. Once more per video, one graph and ``--workers 2`` each
play the video at its own frame rate (as a camera gives it), for their latency only. Once
per video, the landmarks of two graphs taking frames in turn are compared with one graph's:
frames with a hand for each, and the distance in pixels (the mean over the 21 points,
median and p95 over the frames). And once per video the peer's loop is timed stage by stage
(decode, copy, cvtColor, ``Hands.process`` and the latter's CPU time over wall time: how
many cores MediaPipe's graph keeps busy).

Exits 1 in full mode if a video's median ratio wigwag/peer is below 1.0 (issue 15's goal),
or if neither ``--workers 2`` nor ``--hands-model lite`` reaches 1.25x the peer with a p95
latency no worse than one full graph's on every video (issue 26's);
``--quick`` (a few frames, one pair) only checks that everything runs. Exits 0 with
"skipped" when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import copy
import json
import logging
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from rich.console import Console
from rich.table import Table

from wigwag.app import build_pipeline
from wigwag.sources import PacedSource, open_source

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
VIDEOS = {name: DATA / "media" / "videos" / f"{name}.mp4" for name in ("open_hand", "thumbs_up")}
KEYPOINTS = DATA / "hand_landmarks" / "kazuhito" / "keypoint.csv"
HANDS = "seed002"  # the shipped finger-code table: what `wigwag run --hands seed002` uses
PAIRS = 7
QUICK_FRAMES = 10
BARE_REPEATS = 3
GOAL = 1.0  # issue 15: wigwag's defaults level with the peer
GOAL_WORKERS = 1.25  # issue 26: the best shipped option 1.25x the peer, p95 latency no worse
PEER_THRESHOLD = 0.7
WORKERS = 2  # the parallel row: --workers 2, one MediaPipe graph per core

console = Console(width=120)  # the table is wider than a pipe's default 80 columns


class KeyPointClassifier:
    """Kazuhito00's keypoint classifier shape (42-20-10-N, ReLU, softmax) trained on their
    ``keypoint.csv``, called one row at a time as theirs is."""

    def __init__(self, csv: Path) -> None:
        from sklearn.neural_network import MLPClassifier

        table = np.loadtxt(csv, delimiter=",", dtype=np.float32)
        model = MLPClassifier(hidden_layer_sizes=(20, 10), max_iter=300, random_state=0)
        model.fit(table[:, 1:], table[:, 0].astype(int))
        self.weights = [w.astype(np.float32) for w in model.coefs_]
        self.biases = [b.astype(np.float32) for b in model.intercepts_]

    def __call__(self, landmark_list: list[float]) -> int:
        x = np.array([landmark_list], dtype=np.float32)
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            x = np.maximum(x @ w + b, 0.0)
        logits = x @ self.weights[-1] + self.biases[-1]
        e = np.exp(logits - logits.max())
        result = e / e.sum()
        return int(np.argmax(np.squeeze(result)))


def calc_landmark_list(image: np.ndarray, landmarks: Any) -> list[list[int]]:
    """Their ``calc_landmark_list``: each landmark in whole pixels, clipped to the image."""
    image_width, image_height = image.shape[1], image.shape[0]
    landmark_point = []
    for landmark in landmarks.landmark:
        landmark_x = min(int(landmark.x * image_width), image_width - 1)
        landmark_y = min(int(landmark.y * image_height), image_height - 1)
        landmark_point.append([landmark_x, landmark_y])
    return landmark_point


def pre_process_landmark(landmark_list: list[list[int]]) -> list[float]:
    """Their ``pre_process_landmark``: relative to the wrist, flattened, divided by max abs."""
    temp_landmark_list = copy.deepcopy(landmark_list)
    base_x, base_y = 0, 0
    for index, landmark_point in enumerate(temp_landmark_list):
        if index == 0:
            base_x, base_y = landmark_point[0], landmark_point[1]
        temp_landmark_list[index][0] = temp_landmark_list[index][0] - base_x
        temp_landmark_list[index][1] = temp_landmark_list[index][1] - base_y
    flat = [float(v) for point in temp_landmark_list for v in point]
    max_value = max(map(abs, flat))
    return [n / max_value for n in flat]


def run_peer(video: Path, classifier: KeyPointClassifier, frames: int | None) -> dict[str, Any]:
    """The Kazuhito00-style loop over ``video``; frames per second of its frame loop."""
    import mediapipe as mp

    hands = mp.solutions.hands.Hands(
        static_image_mode=False, max_num_hands=1, min_detection_confidence=0.7, min_tracking_confidence=0.5
    )
    cap = cv2.VideoCapture(str(video))
    count = found = 0
    signs: dict[int, int] = {}
    started, cpu = time.perf_counter(), time.process_time()
    latencies: list[float] = []
    while frames is None or count < frames:
        ret, image = cap.read()
        decoded = time.perf_counter()
        if not ret:
            break
        count += 1
        debug_image = copy.deepcopy(image)
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        image.flags.writeable = False
        results = hands.process(image)
        image.flags.writeable = True
        if results.multi_hand_landmarks is not None:
            for hand_landmarks, _handedness in zip(
                results.multi_hand_landmarks, results.multi_handedness, strict=True
            ):
                landmark_list = calc_landmark_list(debug_image, hand_landmarks)
                hand_sign_id = classifier(pre_process_landmark(landmark_list))
                signs[hand_sign_id] = signs.get(hand_sign_id, 0) + 1
                found += 1
        latencies.append(time.perf_counter() - decoded)
    elapsed, cpu = time.perf_counter() - started, time.process_time() - cpu
    cap.release()
    hands.close()
    return {
        "frames": count,
        "hands": found,
        "seconds": elapsed,
        "fps": count / elapsed,
        "cpu_ms_per_frame": cpu / count * 1e3,
        "latency_ms_p50": _percentile_ms(latencies, 50),
        "latency_ms_p95": _percentile_ms(latencies, 95),
        "signs": signs,
    }


def _percentile_ms(seconds: list[float], q: float) -> float:
    return float(np.percentile(seconds, q)) * 1e3


def run_wigwag(
    video: Path,
    frames: int | None,
    *,
    peer_threshold: bool = False,
    workers: int = 1,
    hands_model: str = "full",
    paced: bool = False,
) -> dict[str, Any]:
    """``wigwag run --source VIDEO --hands seed002 --robot log`` in process; frames per
    second of its frame loop. ``peer_threshold``: with the peer's palm-detection threshold
    (``--min-detection-confidence 0.7`` instead of wigwag's 0.5), to tell that setting's
    share of the difference; ``workers``: ``--workers`` (MediaPipe graphs in processes);
    ``hands_model``: ``--hands-model`` (MediaPipe's full or lite landmark model);
    ``paced``: the video played at its own frame rate, as a camera gives it (``--realtime``).

    A frame's latency is from the moment the decoder hands it out (on the read-ahead's
    thread) to the end of the pipeline's step for it, so it includes the wait in the
    read-ahead's queue; the peer's is from ``cap.read()`` returning to its classifier's
    answer."""
    with open_source(str(video)) as opened:
        source = PacedSource(opened) if paced else opened
        decoded: list[float] = []
        read = source.read

        def timed_read() -> Any:
            frame = read()
            decoded.append(time.perf_counter())
            return frame

        source.read = timed_read  # type: ignore[method-assign]
        options: dict[str, Any] = {"workers": workers, "hands_model": hands_model}
        if peer_threshold:
            options["min_detection_confidence"] = PEER_THRESHOLD
        pipeline = build_pipeline(source, hands=HANDS, robot="log", **options)
        latencies: list[float] = []

        def done(count: int) -> None:
            latencies.append(time.perf_counter() - decoded[count - 1])

        started, cpu = time.perf_counter(), time.process_time()
        summary = pipeline.run(max_frames=frames, on_frame=done)
        elapsed, cpu = time.perf_counter() - started, time.process_time() - cpu
        pipeline.perception.estimator.close()
    figures = summary.as_dict()
    return {
        "frames": summary.frames,
        "seconds": elapsed,
        "fps": summary.frames / elapsed,
        # With workers, MediaPipe's time is in their processes, not in this one's.
        "cpu_ms_per_frame": cpu / summary.frames * 1e3,
        "latency_ms_p50": _percentile_ms(latencies, 50),
        "latency_ms_p95": _percentile_ms(latencies, 95),
        "commands": figures["commands"],
        "gesture_frames": figures["gesture_frames"],
        "estimator_p50_ms": figures["stages_ms"].get("estimator", {}).get("p50"),
    }


def agreement(video: Path, workers: int) -> dict[str, Any]:
    """How far ``workers`` graphs taking frames in turn are from one graph on ``video``:
    frames with a hand for each, and the mean distance (pixels) between their 21
    landmarks on frames where both found one (median and p95 over those frames)."""
    from wigwag.estimators import MediaPipeHands, ParallelHands

    with open_source(str(video)) as source:
        all_frames = list(iter(source.read, None))
    serial = MediaPipeHands(max_num_hands=1)
    ones = [serial.estimate(frame) for frame in all_frames]
    serial.close()
    parallel = ParallelHands(workers=workers, max_num_hands=1)
    try:
        turns = []
        for number, frame in enumerate(all_frames):
            # What the read-ahead does: the next frame goes to its graph before this one is asked for.
            for ahead in all_frames[number : number + 2]:
                parallel.prepare(ahead)
            turns.append(parallel.estimate(frame))
    finally:
        parallel.close()
    return _compared(ones, turns)


def lite_agreement(video: Path) -> dict[str, Any]:
    """How far MediaPipe's lite landmark model is from the full one on ``video``, each one
    graph tracking every frame: as :func:`agreement` says it."""
    from wigwag.estimators import MediaPipeHands

    with open_source(str(video)) as source:
        all_frames = list(iter(source.read, None))
    found = []
    for complexity in (1, 0):
        graph = MediaPipeHands(max_num_hands=1, model_complexity=complexity)
        found.append([graph.estimate(frame) for frame in all_frames])
        graph.close()
    return _compared(*found)


def _compared(ones: list[list[Any]], turns: list[list[Any]]) -> dict[str, Any]:
    """Frames with a hand in each of two runs, and their landmarks' mean distance (px)."""
    distances = [
        float(np.linalg.norm((a[0].points[:, :2] - b[0].points[:, :2]) * a[0].image_size, axis=1).mean())
        for a, b in zip(ones, turns, strict=True)
        if a and b and a[0].image_size is not None
    ]
    return {
        "frames": len(ones),
        "serial_hands": sum(map(bool, ones)),
        "parallel_hands": sum(map(bool, turns)),
        "both": len(distances),
        "distance_px_p50": float(np.median(distances)) if distances else float("nan"),
        "distance_px_p95": float(np.percentile(distances, 95)) if distances else float("nan"),
        "distance_px_mean": float(np.mean(distances)) if distances else float("nan"),
    }


def bare_hands(video: Path, frames: int | None) -> dict[str, float]:
    """Milliseconds per frame of bare ``Hands.process`` (wigwag's other options) with
    ``max_num_hands`` 1 and 2, median of BARE_REPEATS passes over the same RGB frames."""
    import mediapipe as mp

    cap = cv2.VideoCapture(str(video))
    images: list[np.ndarray] = []
    while frames is None or len(images) < frames:
        ret, image = cap.read()
        if not ret:
            break
        images.append(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
    cap.release()
    result: dict[str, list[float]] = {"max_num_hands_1_ms": [], "max_num_hands_2_ms": []}
    for _ in range(1 if frames is not None and frames <= QUICK_FRAMES else BARE_REPEATS):
        for most in (1, 2):
            hands = mp.solutions.hands.Hands(static_image_mode=False, max_num_hands=most)
            started = time.perf_counter()
            for image in images:
                hands.process(image)
            result[f"max_num_hands_{most}_ms"].append((time.perf_counter() - started) / len(images) * 1e3)
            hands.close()
    return {key: statistics.median(values) for key, values in result.items()}


def peer_stages(video: Path, frames: int | None) -> dict[str, float]:
    """The peer's loop once more, each stage timed: ms per frame of decode, the drawing
    copy, ``cvtColor`` and ``Hands.process``, and ``Hands.process``'s CPU time over its wall
    time (1.0: MediaPipe's graph keeps one core busy, no more)."""
    import mediapipe as mp

    hands = mp.solutions.hands.Hands(
        static_image_mode=False, max_num_hands=1, min_detection_confidence=0.7, min_tracking_confidence=0.5
    )
    cap = cv2.VideoCapture(str(video))
    wall = dict.fromkeys(("decode", "copy", "cvtColor", "process"), 0.0)
    process_cpu, count = 0.0, 0
    while frames is None or count < frames:
        started = time.perf_counter()
        ret, image = cap.read()
        wall["decode"] += time.perf_counter() - started
        if not ret:
            break
        count += 1
        started = time.perf_counter()
        copy.deepcopy(image)
        wall["copy"] += time.perf_counter() - started
        started = time.perf_counter()
        rgb = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        rgb.flags.writeable = False
        wall["cvtColor"] += time.perf_counter() - started
        started, cpu = time.perf_counter(), time.process_time()
        hands.process(rgb)
        wall["process"] += time.perf_counter() - started
        process_cpu += time.process_time() - cpu
    cap.release()
    hands.close()
    figures = {f"{stage}_ms": seconds / count * 1e3 for stage, seconds in wall.items()}
    figures["process_cpu_per_wall"] = process_cpu / wall["process"]
    return figures


def paced_latency(video: Path, frames: int | None) -> dict[str, list[float]]:
    """Per-frame latency p50 and p95 (ms) of one graph and of ``--workers``, the video
    played at its own frame rate: what an operator in front of a camera gets, where
    neither has frames waiting. One run each, interleaved."""
    figures: dict[str, list[float]] = {}
    for workers in (1, WORKERS):
        run = run_wigwag(video, frames, workers=workers, paced=True)
        figures[str(workers)] = [run["latency_ms_p50"], run["latency_ms_p95"]]
    return figures


def bench_video(
    video: Path, classifier: KeyPointClassifier, pairs: int, frames: int | None
) -> dict[str, Any]:
    runs: list[dict[str, Any]] = []
    for _ in range(pairs):
        peer = run_peer(video, classifier, frames)
        ours = run_wigwag(video, frames)
        at_peers = run_wigwag(video, frames, peer_threshold=True)
        parallel = run_wigwag(video, frames, workers=WORKERS)
        lite = run_wigwag(video, frames, hands_model="lite")
        cpu_ratio = peer["cpu_ms_per_frame"] / ours["cpu_ms_per_frame"]
        runs.append(
            {
                "peer": peer,
                "wigwag": ours,
                "wigwag_threshold_07": at_peers,
                "wigwag_workers": parallel,
                "wigwag_lite": lite,
                "ratio": ours["fps"] / peer["fps"],
                "ratio_workers": parallel["fps"] / peer["fps"],
                "ratio_lite": lite["fps"] / peer["fps"],
                "cpu_ratio": cpu_ratio,
                "ratio_threshold_07": at_peers["fps"] / peer["fps"],
                "cpu_ratio_threshold_07": peer["cpu_ms_per_frame"] / at_peers["cpu_ms_per_frame"],
            }
        )
    return {
        "frames": runs[0]["peer"]["frames"],
        "peer_fps": statistics.median(r["peer"]["fps"] for r in runs),
        "wigwag_fps": statistics.median(r["wigwag"]["fps"] for r in runs),
        "ratio": statistics.median(r["ratio"] for r in runs),
        "ratios": [r["ratio"] for r in runs],
        "peer_cpu_ms": statistics.median(r["peer"]["cpu_ms_per_frame"] for r in runs),
        "wigwag_cpu_ms": statistics.median(r["wigwag"]["cpu_ms_per_frame"] for r in runs),
        "cpu_ratio": statistics.median(r["cpu_ratio"] for r in runs),
        "ratio_threshold_07": statistics.median(r["ratio_threshold_07"] for r in runs),
        "cpu_ratio_threshold_07": statistics.median(r["cpu_ratio_threshold_07"] for r in runs),
        "wigwag_workers_fps": statistics.median(r["wigwag_workers"]["fps"] for r in runs),
        "ratio_workers": statistics.median(r["ratio_workers"] for r in runs),
        "ratios_workers": [r["ratio_workers"] for r in runs],
        "wigwag_lite_fps": statistics.median(r["wigwag_lite"]["fps"] for r in runs),
        "ratio_lite": statistics.median(r["ratio_lite"] for r in runs),
        "ratios_lite": [r["ratio_lite"] for r in runs],
        **{
            f"{kind}_latency_ms_{q}": statistics.median(r[kind][f"latency_ms_{q}"] for r in runs)
            for kind in ("peer", "wigwag", "wigwag_workers", "wigwag_lite")
            for q in ("p50", "p95")
        },
        "wigwag_answers_workers": runs[0]["wigwag_workers"]["gesture_frames"],
        "wigwag_answers_lite": runs[0]["wigwag_lite"]["gesture_frames"],
        "peer_hands": runs[0]["peer"]["hands"],
        "wigwag_commands": runs[0]["wigwag"]["commands"],
        "wigwag_answers": runs[0]["wigwag"]["gesture_frames"],
        "wigwag_answers_threshold_07": runs[0]["wigwag_threshold_07"]["gesture_frames"],
        "paced_latency_ms": paced_latency(video, frames),
        "bare": bare_hands(video, frames),
        "peer_stages": peer_stages(video, frames),
        "agreement": agreement(video, WORKERS),
        "agreement_lite": lite_agreement(video),
        "runs": runs,
    }


def _answers(frames: dict[str, int]) -> str:
    return " ".join(f"{name} {count}" for name, count in sorted(frames.items(), key=lambda item: -item[1]))


def _latency(result: dict[str, Any], kind: str) -> str:
    return f"{result[f'{kind}_latency_ms_p50']:.1f} / {result[f'{kind}_latency_ms_p95']:.1f}"


def goal_met(result: dict[str, Any], kind: str) -> bool:
    """Issue 26's goal on one video for option ``kind`` (``workers``, ``lite``): at least
    GOAL_WORKERS times the peer's frames per second, with a p95 per-frame latency no worse
    than one full graph's (wigwag's default)."""
    faster = result[f"ratio_{kind}"] >= GOAL_WORKERS
    return bool(faster and result[f"wigwag_{kind}_latency_ms_p95"] <= result["wigwag_latency_ms_p95"])


def print_table(results: dict[str, dict[str, Any]], pairs: int) -> None:
    table = Table(title=f"hands path, frames/s (median of {pairs} interleaved pairs)")
    for column in ("", *results):
        table.add_column(column, justify="right" if column else "left")
    rows: dict[str, Callable[[dict[str, Any]], str]] = {
        "frames": lambda r: str(r["frames"]),
        "Kazuhito00-style loop, fps": lambda r: f"{r['peer_fps']:.1f}",
        f"wigwag run --hands {HANDS}, fps": lambda r: f"{r['wigwag_fps']:.1f}",
        "ratio wigwag / peer (median of pairs)": lambda r: f"{r['ratio']:.2f}",
        "  each pair": lambda r: " ".join(f"{x:.2f}" for x in r["ratios"]),
        "Kazuhito00-style loop, CPU ms/frame": lambda r: f"{r['peer_cpu_ms']:.1f}",
        "wigwag, CPU ms/frame": lambda r: f"{r['wigwag_cpu_ms']:.1f}",
        "CPU ratio peer / wigwag (median of pairs)": lambda r: f"{r['cpu_ratio']:.2f}",
        f"wigwag --workers {WORKERS}, fps": lambda r: f"{r['wigwag_workers_fps']:.1f}",
        f"ratio wigwag --workers {WORKERS} / peer": lambda r: f"{r['ratio_workers']:.2f}",
        "  each pair ": lambda r: " ".join(f"{x:.2f}" for x in r["ratios_workers"]),
        "per-frame latency p50 / p95 ms, peer": lambda r: _latency(r, "peer"),
        "  wigwag": lambda r: _latency(r, "wigwag"),
        f"  wigwag --workers {WORKERS}": lambda r: _latency(r, "wigwag_workers"),
        f"frames with a hand, 1 graph / {WORKERS}": lambda r: (
            f"{r['agreement']['serial_hands']} / {r['agreement']['parallel_hands']}"
        ),
        f"landmarks {WORKERS} graphs vs 1, px p50 / p95": lambda r: (
            f"{r['agreement']['distance_px_p50']:.1f} / {r['agreement']['distance_px_p95']:.1f}"
        ),
        f"frames per answer, --workers {WORKERS}": lambda r: _answers(r["wigwag_answers_workers"]),
        "wigwag --hands-model lite, fps": lambda r: f"{r['wigwag_lite_fps']:.1f}",
        "ratio wigwag --hands-model lite / peer": lambda r: f"{r['ratio_lite']:.2f}",
        "  each pair  ": lambda r: " ".join(f"{x:.2f}" for x in r["ratios_lite"]),
        "  latency p50 / p95 ms": lambda r: _latency(r, "wigwag_lite"),
        "  frames with a hand, full / lite": lambda r: (
            f"{r['agreement_lite']['serial_hands']} / {r['agreement_lite']['parallel_hands']}"
        ),
        "  landmarks lite vs full, px p50 / p95": lambda r: (
            f"{r['agreement_lite']['distance_px_p50']:.1f} / {r['agreement_lite']['distance_px_p95']:.1f}"
        ),
        "  frames per answer": lambda r: _answers(r["wigwag_answers_lite"]),
        "wigwag with the peer's detection threshold 0.7: ratio": lambda r: f"{r['ratio_threshold_07']:.2f}",
        "  CPU ratio": lambda r: f"{r['cpu_ratio_threshold_07']:.2f}",
        "frames per answer, 0.5": lambda r: _answers(r["wigwag_answers"]),
        "frames per answer, 0.7": lambda r: _answers(r["wigwag_answers_threshold_07"]),
        "peer's stages, ms/frame: decode, copy, cvtColor, process": lambda r: " ".join(
            f"{r['peer_stages'][f'{stage}_ms']:.2f}" for stage in ("decode", "copy", "cvtColor", "process")
        ),
        "  Hands.process CPU / wall": lambda r: f"{r['peer_stages']['process_cpu_per_wall']:.2f}",
        "at the video's own rate: latency p50 / p95 ms, 1 graph": lambda r: "{:.1f} / {:.1f}".format(
            *r["paced_latency_ms"]["1"]
        ),
        f"  --workers {WORKERS}": lambda r: "{:.1f} / {:.1f}".format(*r["paced_latency_ms"][str(WORKERS)]),
        "bare Hands, max_num_hands 1, ms/frame": lambda r: f"{r['bare']['max_num_hands_1_ms']:.1f}",
        "bare Hands, max_num_hands 2, ms/frame": lambda r: f"{r['bare']['max_num_hands_2_ms']:.1f}",
        "  2 / 1": lambda r: f"{r['bare']['max_num_hands_2_ms'] / r['bare']['max_num_hands_1_ms']:.2f}",
    }
    for label, cell in rows.items():
        table.add_row(label, *(cell(r) for r in results.values()))
    console.print(table)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=PAIRS, help="Interleaved peer/wigwag pairs per video.")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_FRAMES} frames, one pair: does it run?")
    parser.add_argument("--json", type=Path, default=None, help="Write every figure to this file.")
    args = parser.parse_args()
    missing = [str(path) for path in (*VIDEOS.values(), KEYPOINTS) if not path.exists()]
    if missing:
        console.print(f"skipped: {', '.join(missing)} absent", highlight=False)
        return 0
    logging.basicConfig(level=logging.WARNING)
    pairs, frames = (1, QUICK_FRAMES) if args.quick else (args.pairs, None)
    classifier = KeyPointClassifier(KEYPOINTS)
    results = {name: bench_video(video, classifier, pairs, frames) for name, video in VIDEOS.items()}
    print_table(results, pairs)
    level = all(r["ratio"] >= GOAL for r in results.values())
    met = {kind: all(goal_met(r, kind) for r in results.values()) for kind in ("workers", "lite")}
    if args.quick:
        console.print("quick run: the ratios are not checked", highlight=False)
    else:
        for ok, goal in (
            (level, f"wigwag at least {GOAL:g}x the peer"),
            (met["workers"], f"wigwag --workers {WORKERS} at least {GOAL_WORKERS:g}x the peer, p95 no worse"),
            (met["lite"], f"wigwag --hands-model lite at least {GOAL_WORKERS:g}x the peer, p95 no worse"),
        ):
            verdict = "[green]PASS[/green]" if ok else "[red]FAIL[/red]"
            console.print(f"{goal}, on every video: {verdict}")
    if args.json is not None:
        figures = {
            "quick": args.quick,
            "pairs": pairs,
            "goal": GOAL,
            "goal_workers": GOAL_WORKERS,
            "workers": WORKERS,
            "videos": results,
        }
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    return 0 if args.quick or (level and any(met.values())) else 1


if __name__ == "__main__":
    sys.exit(main())
