"""The shipped ``--dynamic fingertip_paths``: Kazuhito00's four fingertip gestures, spotted
on a hand that also moves without meaning them.

A :class:`~wigwag.recognizers.spotting.frames.FrameSpotter` over index-fingertip paths (as
``wigwag train point_history.csv --recordings ... --still-label Stop`` builds), trained on
``hand_landmarks/kazuhito/point_history.csv`` (Apache-2.0) alone. What it must not fire
on, non-gesture motion, is generated (:func:`synthetic_motion`): the only real recordings
of a hand wandering between gestures in the shared data (SFINGE3D's) have no licence, so
they serve here as unseen evaluation data only, never for training.

``Stop`` (the still fingertip) is recorded as the model's still label (its metadata's
``trained_on.still_labels``), which :class:`~wigwag.recognizers.dynamic_hands.DynamicHandRecognizer`
reads, so ``run --dynamic fingertip_paths`` needs no ``--still-label Stop``.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from wigwag.learn.sequences import (
    LabelledRecording,
    SequenceDataset,
    read_point_history_csv,
    read_sfinge3d_recordings,
)
from wigwag.learn.shipped.recipe import KAZUHITO_POINT_HISTORY, Figure, Recipe
from wigwag.learn.splits import blocked_split
from wigwag.learn.spotting.frames import held_apart_recordings, score_recordings, spotter_training_streams
from wigwag.learn.spotting.paths import (
    LIVE_FPS,
    chained_path,
    non_gesture_motion,
    path_spotter_recordings,
    sfinge3d_tip_scale,
)
from wigwag.recognizers.spotting.detector import Detection
from wigwag.recognizers.spotting.frames import FrameSpotter

__all__ = [
    "RECIPE",
    "STILL_LABELS",
    "evaluate",
    "sample",
    "still_paths",
    "synthetic_motion",
    "train",
]

logger = logging.getLogger(__name__)

KAZUHITO = Path(KAZUHITO_POINT_HISTORY.path)
SFINGE3D = Path("sequences/sfinge3d/Sequences_dev")
ASL_ONE_FINGER = Path("hand_landmarks/asl_jjocram/dynamic/point_history_one_finger.csv")

#: Kazuhito's class for a still fingertip: a class of the model, never reported live.
STILL_LABELS = ("Stop",)
#: The seed of every random number of training (streams, synthetic motion, nets).
SEED = 0
#: As the CLI's trainer: every 4th point-history row (the rest come back chained).
_ROW_STEP = 4
#: Synthetic stretches of non-gesture motion generated for training.
_STRETCHES = 600
#: The most rows :func:`still_paths` chains into one path.
_LONGEST_CHAIN = 2000
#: A wandering hand's speed (image units a frame) and heading change (radians a frame):
#: turning enough that 16 frames of it are neither a straight Move nor a circle.
_WANDER_SPEED = (0.002, 0.012)
_WANDER_TURN = (0.3, 0.7)
#: The kinds of :func:`synthetic_motion`, with how often each is drawn.
MOTION_KINDS = {"tremor": 0.2, "drift": 0.2, "wander": 0.25, "scribble": 0.15, "arc": 0.1, "glitch": 0.1}


# -- non-gesture motion ------------------------------------------------------------------------


def _smooth(values: np.ndarray, frames: int) -> np.ndarray:
    """``values`` (T, D) low-passed by a moving average of ``frames`` frames (same length)."""
    if frames <= 1:
        return values
    kernel = np.ones(frames) / frames
    padded = np.pad(values, ((frames, frames), (0, 0)), mode="edge")
    return np.column_stack([np.convolve(padded[:, d], kernel, mode="same") for d in range(values.shape[1])])[
        frames:-frames
    ]


def _walk(rng: np.random.Generator, length: int, speed: float, turn: float) -> np.ndarray:
    """A path whose heading random-walks by ``turn`` radians a frame (its sign free to swap,
    so it wanders rather than circles) at ``speed`` image units a frame, varying ±50%."""
    heading = rng.uniform(-np.pi, np.pi) + np.cumsum(rng.normal(0.0, turn, length))
    pace = speed * np.clip(1.0 + _smooth(rng.normal(0.0, 1.5, (length, 1)), 10)[:, 0], 0.5, 1.5)
    steps = np.column_stack([np.cos(heading), np.sin(heading)]) * pace[:, None]
    return np.asarray(np.cumsum(steps, axis=0))


def _one_stretch(rng: np.random.Generator, kind: str, length: int) -> np.ndarray:
    """One stretch (T, 2) of ``kind``; see :func:`synthetic_motion`."""
    t = np.arange(length)
    if kind == "tremor":
        path = np.zeros((length, 2))
    elif kind == "drift":
        path = _walk(rng, length, rng.uniform(0.0005, 0.004), rng.uniform(0.05, 0.3))
    elif kind == "wander":
        path = _walk(rng, length, rng.uniform(*_WANDER_SPEED), rng.uniform(*_WANDER_TURN))
    elif kind == "scribble":  # back and forth along a direction that itself turns
        axis = rng.uniform(-np.pi, np.pi) + np.cumsum(rng.normal(0.0, 0.05, length))
        swing = rng.uniform(0.005, 0.04) * np.sin(2 * np.pi * t / rng.uniform(8, 30) + rng.uniform(0, 6.3))
        path = np.column_stack([np.cos(axis), np.sin(axis)]) * swing[:, None]
    elif kind == "arc":  # part of a turn, never a whole circle, then still
        radius, sweep = rng.uniform(0.02, 0.1), rng.uniform(np.pi / 6, 0.8 * np.pi) * rng.choice([-1, 1])
        moving = int(rng.integers(8, 30))
        angle = np.clip(t / moving, 0.0, 1.0) * sweep + rng.uniform(-np.pi, np.pi)
        path = radius * np.column_stack([np.cos(angle), np.sin(angle)])
    elif kind == "glitch":  # a tracker that jumps: one-frame outliers and a new resting place
        path = np.zeros((length, 2))
        for frame in rng.integers(0, length, int(rng.integers(1, 4))):
            path[frame] += rng.normal(0.0, 0.04, 2)
        path[int(rng.integers(length)) :] += rng.normal(0.0, 0.03, 2)
    else:
        raise ValueError(f"unknown kind of synthetic motion {kind!r}")
    # Every fingertip a tracker gives trembles: landmark noise on top of the motion.
    path = path + rng.normal(0.0, rng.uniform(0.0003, 0.002), (length, 2))
    return np.asarray(path - path[0])


def synthetic_motion(
    rng: np.random.Generator, count: int = _STRETCHES, frames: tuple[int, int] = (60, 300)
) -> list[np.ndarray]:
    """``count`` stretches (T, 2) of generated non-gesture fingertip motion, image units at
    30 fps, each starting at (0, 0): a trembling still hand, slow drift, a wandering hand
    (heading random-walking, never steady enough to be a circle or a long straight Move),
    back-and-forth scribbles, part of an arc, and tracker jumps. Each with landmark noise.

    Sizes and speeds are set against Kazuhito's own rows: a tremor spreads about as far as
    a ``Stop`` row (0.002-0.012), a wandering hand goes 0.002-0.012 a frame (a ``Move`` row's
    median speed is 0.012) and arcs have the circles' radii (0.02-0.1) but turn at most 0.8 pi.
    None of it is real motion: figures measured on it are synthetic."""
    kinds, weights = list(MOTION_KINDS), np.array(list(MOTION_KINDS.values()))
    stretches = []
    for _ in range(count):
        kind = kinds[int(rng.choice(len(kinds), p=weights / weights.sum()))]
        stretches.append(_one_stretch(rng, kind, int(rng.integers(frames[0], frames[1] + 1))))
    return stretches


def still_paths(
    history: SequenceDataset, rows: Sequence[int] | np.ndarray, labels: Sequence[str]
) -> list[np.ndarray]:
    """The ``rows`` of classes ``labels`` chained into the longest real paths they make
    (see :func:`~wigwag.learn.spotting.paths.chained_path`), each starting at (0, 0)."""
    allowed = {int(r) for r in rows if history.labels[int(r)] in labels}
    ordered, paths, i = sorted(allowed), [], 0
    while i < len(ordered):
        first = ordered[i]
        path = chained_path(
            history, list(range(first, min(first + _LONGEST_CHAIN, len(history.labels)))), allowed
        )
        paths.append(path - path[0])
        # Each row after the first adds one frame: skip the rows the path took in.
        taken = first + len(path) - int(history.lengths[first]) + 1
        while i < len(ordered) and ordered[i] < taken:
            i += 1
    return paths


# -- training ----------------------------------------------------------------------------------------


def _history(root: Path) -> SequenceDataset:
    return read_point_history_csv(root / KAZUHITO)


def _dynamic(spotter: FrameSpotter) -> list[str]:
    return [str(c) for c in spotter.classes_ if c != spotter.none_label and c not in STILL_LABELS]


def fit_spotter(history: SequenceDataset, rows: np.ndarray, motion: Sequence[np.ndarray]) -> FrameSpotter:
    """A path spotter of ``history``'s ``rows`` between ``motion``, as the CLI trains one."""
    # Kazuhito's gestures last 16 frames: a run of 12 frames (the Leap default) misses many.
    # Online as the CLI writes it: a run is reported live once it is long enough to keep.
    spotter = FrameSpotter(features="path", min_frames=8, confirm=8, random_state=SEED)
    rng = np.random.default_rng(SEED)
    recordings = path_spotter_recordings(history, rows[::_ROW_STEP], motion, rng=rng)
    streams, labels = spotter_training_streams(None, recordings, none_label=spotter.none_label)
    return spotter.fit(streams, labels)


def _training_motion(history: SequenceDataset, rows: np.ndarray) -> list[np.ndarray]:
    """Synthetic non-gesture motion and the real still fingertip of the ``rows``' Stop."""
    return [*synthetic_motion(np.random.default_rng(SEED + 1)), *still_paths(history, rows, STILL_LABELS)]


def train(root: Path, out: Path) -> Path:
    """Write the spotter of the blocked split's train rows (each class's first 75%) of
    Kazuhito's file between synthetic non-gesture motion and the file's own still paths."""
    history = _history(root)
    rows, _ = blocked_split(history.labels)
    motion = _training_motion(history, rows)
    spotter = fit_spotter(history, rows, motion)
    logger.info("fingertip_paths: %d rows between %d stretches of non-gesture motion", len(rows), len(motion))
    summary = {
        "classes": [str(c) for c in spotter.classes_],
        "still_labels": list(STILL_LABELS),
        "source": str(KAZUHITO),
        "split": "blocked",
        "train_rows": len(rows),
        "non_gesture_motion": "synthetic (wigwag.learn.shipped.fingertip_paths.synthetic_motion, seed "
        f"{SEED + 1}) and the train rows' Stop paths",
    }
    return spotter.save(out, trained_on=summary)


# -- evaluation ----------------------------------------------------------------------------------------


def _spot_all(spotter: FrameSpotter, recordings: Sequence[LabelledRecording]) -> list[list[Detection]]:
    return [spotter.spot(r.frames) for r in recordings]


def _held_out_streams(
    history: SequenceDataset, test: np.ndarray, motion: Sequence[np.ndarray], name: str
) -> list[LabelledRecording]:
    return path_spotter_recordings(history, test, motion, rng=np.random.default_rng(1), chain=1, name=name)


def _false_per_minute(spotter: FrameSpotter, stretches: Sequence[np.ndarray]) -> tuple[int, float]:
    """Detections of a dynamic gesture in one stream of ``stretches`` joined end to end, and
    the minutes it lasts at 30 fps."""
    parts = [stretches[0]]
    for stretch in stretches[1:]:
        parts.append(parts[-1][-1] + stretch - stretch[0])
    stream = np.concatenate(parts)
    found = [d for d in spotter.spot(stream) if d.name in _dynamic(spotter)]
    return len(found), len(stream) / LIVE_FPS / 60.0


def blocked_figures(
    root: Path, spotter: FrameSpotter, history: SequenceDataset, test: np.ndarray
) -> list[Figure]:
    """A spotter trained on the blocked split's train rows only, on its ``test`` rows: in
    distribution (between the held-out Stop paths), and between unseen real motion."""
    dynamic = _dynamic(spotter)
    still = still_paths(history, test, STILL_LABELS)
    streams = _held_out_streams(history, test, still, "held-out stream")
    score = score_recordings(_spot_all(spotter, streams), streams, only=dynamic)
    data = "kazuhito point_history.csv, blocked split: each class's last 25% of rows, one after another"
    figures = [
        Figure(
            "dynamic gestures detected (SFINGE3D rule), between the held-out Stop rows",
            score["detection_rate"],
            "in distribution",
            data,
        ),
        Figure(
            "false detections per true gesture, between the held-out Stop rows",
            score["false_per_gesture"],
            "in distribution",
            data,
            "per gesture",
        ),
    ]
    sfinge = root / SFINGE3D
    if (sfinge / "sequencesGT.csv").is_file():
        recordings = read_sfinge3d_recordings(sfinge)
        _, apart = held_apart_recordings(recordings, "blocked")
        scale = sfinge3d_tip_scale(
            recordings, history.subset(blocked_split(history.labels)[0]), still_labels=STILL_LABELS
        )
        streams = _held_out_streams(history, test, non_gesture_motion(apart, scale=scale), "held-out stream")
        score = score_recordings(_spot_all(spotter, streams), streams, only=dynamic)
        data = (
            "kazuhito point_history.csv blocked test rows between the non-gesture motion of SFINGE3D "
            "Sequences_dev 19-24 (no licence: evaluation only), as wigwag train --recordings checks"
        )
        figures += [
            Figure(
                "dynamic gestures detected, between real non-gesture motion",
                score["detection_rate"],
                "unseen",
                data,
            ),
            Figure(
                "false detections per true gesture, between real non-gesture motion",
                score["false_per_gesture"],
                "unseen",
                data,
                "per gesture",
            ),
        ]
    return figures


def unseen_motion_figures(root: Path, spotter: FrameSpotter) -> list[Figure]:
    """False detections on motion that is none of the four gestures, from sources the
    spotter never saw (both without a licence: evaluation only)."""
    history = _history(root)
    figures = []
    sfinge = root / SFINGE3D
    if (sfinge / "sequencesGT.csv").is_file():
        recordings = read_sfinge3d_recordings(sfinge)
        scale = sfinge3d_tip_scale(recordings, history, still_labels=STILL_LABELS)
        false, minutes = _false_per_minute(spotter, non_gesture_motion(recordings, scale=scale))
        figures.append(
            Figure(
                "false detections per minute of real non-gesture hand motion",
                false / minutes,
                "unseen",
                f"SFINGE3D Sequences_dev 1-24: every frame no gesture covers ({minutes:.1f} min), index "
                "fingertip projected and scaled to Kazuhito's gesture sizes",
                "per minute",
            )
        )
    asl = root / ASL_ONE_FINGER
    if asl.is_file():
        other = read_point_history_csv(asl)
        still = still_paths(history, blocked_split(history.labels)[1], STILL_LABELS)
        for name in dict.fromkeys(str(n) for n in other.labels):
            rows = np.flatnonzero(other.labels == name)
            paths = still_paths(other, rows, [name])
            parts: list[np.ndarray] = []
            for k, path in enumerate(paths):
                parts += [still[k % len(still)], path]
            parts.append(still[len(paths) % len(still)])
            false, minutes = _false_per_minute(spotter, parts)
            figures.append(
                Figure(
                    f"detections of Clockwise, Counter Clockwise or Move per {name!r} performance",
                    false / len(paths),
                    "unseen",
                    f"asl_jjocram point_history_one_finger.csv (no licence: evaluation only): its {name!r} "
                    f"rows chained into {len(paths)} paths, each between held-out kazuhito Stop rows",
                    "per performance",
                )
            )
    return figures


#: A real hand through MediaPipe Hands: raised and lowered by a quarter of the image in
#: its first 2.4 s (frames 15-60), then held still from frame 85 to the end (202 frames).
OPEN_HAND = Path("media/videos/open_hand.mp4")
#: The first frame of ``OPEN_HAND`` from which the hand is held still.
OPEN_HAND_STILL_FROM = 85
#: The static side of the live runs: the shipped finger-code table.
LIVE_STATIC = "seed002"


def live_detections(root: Path, model: Path, *, static: str = LIVE_STATIC) -> list[tuple[str, int, int]]:
    """The dynamic gestures ``run --source open_hand.mp4 --hands <static> --dynamic <model>``
    reports, as (name, first frame, last frame) of each performance: the pipeline's
    estimator, tracker and recognizer, frame by frame."""
    from wigwag.app import estimator_stage
    from wigwag.recognizers.dynamic_hands import DynamicHandRecognizer
    from wigwag.sources.base import open_source
    from wigwag.spec import PipelineSpec
    from wigwag.tracking import OperatorTracker

    source = open_source(str(root / OPEN_HAND))
    estimator = estimator_stage(PipelineSpec.of(hands=static), source)
    recognizer = DynamicHandRecognizer.from_specs(static, model, describe=False)
    tracker = OperatorTracker()
    found: list[tuple[str, int, int, object]] = []
    try:
        while (frame := source.read()) is not None:
            skeletons = estimator.estimate(frame)
            answers = recognizer.recognize(skeletons, tracker.update(skeletons, frame.t), frame.t)
            for gesture in answers:
                onset = gesture.payload.get("dynamic") and (not found or found[-1][3] is not gesture.payload)
                if onset:
                    found.append(
                        (
                            gesture.name,
                            int(gesture.payload["start"]),
                            int(gesture.payload["end"]),
                            gesture.payload,
                        )
                    )
    finally:
        estimator.close()
        source.close()
    return [(name, start, end) for name, start, end, _ in found]


def live_figures(root: Path, model: Path) -> list[Figure]:
    """Dynamic detections on a real video of a hand, all of it and its still part."""
    found = live_detections(root, model)
    still = [d for d in found if d[2] >= OPEN_HAND_STILL_FROM]
    data = (
        f"media/videos/open_hand.mp4 (202 frames at 25 fps) through MediaPipe Hands, static side "
        f"{LIVE_STATIC}; the hand rises and falls by a quarter of the image in frames 15-60, then "
        f"is held still from frame {OPEN_HAND_STILL_FROM}"
    )
    return [
        Figure(
            "dynamic gestures reported while the hand is held still",
            float(len(still)),
            "unseen",
            data,
            "detections",
        ),
        Figure(
            "dynamic gestures reported over the whole video", float(len(found)), "unseen", data, "detections"
        ),
    ]


def evaluate(root: Path, model: Path) -> list[Figure]:
    """The card's figures, of the model file: on the blocked split's test rows (it trained
    on the train rows only), and on unseen motion."""
    history = _history(root)
    spotter = FrameSpotter.load(model)
    _, test = blocked_split(history.labels)
    figures = [*blocked_figures(root, spotter, history, test), *unseen_motion_figures(root, spotter)]
    # Motion of the training kinds, but generated from a seed training never drew from.
    false, minutes = _false_per_minute(spotter, synthetic_motion(np.random.default_rng(SEED + 2), 200))
    figures.append(
        Figure(
            "false detections per minute of generated non-gesture motion",
            false / minutes,
            "synthetic",
            f"synthetic_motion with seed {SEED + 2} (training used seed {SEED + 1}): {minutes:.1f} min",
            "per minute",
        )
    )
    if (root / OPEN_HAND).is_file():
        figures += live_figures(root, model)
    return figures


#: The rows of :func:`sample_stream`: every 260th.
_SAMPLE_STEP = 260


def sample_stream(root: Path) -> np.ndarray:
    """A fixed stream (T, 2) of real rows: every 260th row of the file (21 rows, of all four
    classes), each continuing where the last ended: 336 frames."""
    history = _history(root)
    sequences = history.sequences()
    parts = [sequences[i] for i in range(0, len(sequences), _SAMPLE_STEP)]
    stream = [parts[0]]
    for part in parts[1:]:
        stream.append(stream[-1][-1] + part - part[0])
    return np.concatenate(stream)


def sample(root: Path, model: Path) -> list[str]:
    """The model's answer for every frame of :func:`sample_stream`."""
    return [str(name) for name in FrameSpotter.load(model).predict(sample_stream(root))]


RECIPE = Recipe(
    name="fingertip_paths",
    flag="--dynamic",
    summary="Kazuhito00's dynamic fingertip gestures (Clockwise, Counter Clockwise, Move), "
    "spotted on a hand that also moves without meaning them",
    inputs=(KAZUHITO_POINT_HISTORY,),
    train=train,
    evaluate=evaluate,
    sample=sample,
    notes=(
        "Pairs with a static hand model or code table: run --hands <static> --dynamic fingertip_paths.",
        "Stop (a still fingertip) is recorded as the still label: no --still-label needed.",
        "Its non-gesture motion is synthetic (tremor, drift, wandering, scribbles, part arcs, "
        "tracker jumps): real non-gesture recordings in the shared data have no licence.",
        "Clockwise and Counter Clockwise are named as in Kazuhito's mirrored (selfie) preview: "
        "an unmirrored camera sees a user's clockwise circle as Counter Clockwise.",
        "Online: a gesture is reported 19 frames after the 8th frame of its run, about 0.4 s "
        "(12 frames at 30 fps) after a 16-frame gesture ends.",
    ),
)
