"""Live-path agreement of arm-motion models (issue 28, item 4): NATOPS sequences replayed
frame by frame through the live stage give the labels ``eval`` gives.

    .venv/bin/python benchmarks/eval_arm_motion_live.py [--models hmm,seed004,dtw] [--json out.json]

NATOPS (real Kinect-style recordings, ../shared/data/sequences/natops, NATOPS_TRAIN.ts only:
its test file is kept apart): a blocked split, each class's first 75 % of sequences to
train and the rest (45 sequences, in distribution: the same performers) to test. For each
model and each test sequence:

- ``eval``'s label: the model's ``predict`` on the whole sequence, as ``wigwag eval`` does;
- the live label: the sequence's 51 frames as MediaPipe Pose skeletons (:func:`natops_skeleton`:
  NATOPS' eight points at the joints ``features/arm_motion.py``'s ``NATOPS_FROM_POSE`` names,
  world = those points), one :meth:`ArmMotionRecognizer.recognize` call a frame, and the
  stage's answer at the last frame (its window, the training length, is then the sequence).

Agreement is the share of sequences where the two are equal; accuracy is against the truth;
``proba_max_abs_diff`` is how far each sequence's probabilities alone (what a live window
asks) are from those of eval's one call on all of them. The cost is the stage's time per
frame, wall and CPU (``time.process_time``), on the test sequences played as one continuous
stream (:func:`stream_costs`), with ``step`` 1 (a window classified every frame) and the
default (:func:`~wigwag.recognizers.arm_motion.default_step`), beside the same stage on the
batch path (``batch_*``: DTW's distance matrix, MiniRocket's batch features), the two fed
each frame in turn.

``--seed004``: seed 004's fused HMMs on the synthetic figure's world points
(:func:`seed004_synthetic_row`, SYNTHETIC). ``--street``: a model trained on the synthetic
arm motions below (:func:`synthetic_model`:
``beckon`` and ``wave_stop`` against ``none``, a kinematic figure, SYNTHETIC) run by
``wigwag run --arm-motion`` on the real street video (people walking, nobody signals), with
a teleop profile that drives on ``beckon``: the commands that move the robot (should be 0);
then the same model's stage on the street video and on thumbs_up.mp4 (:func:`no_signal_row`:
how many windows were full enough to classify, and what they answered).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.features.arm_motion import NATOPS_FROM_POSE, arm_motion_row
from wigwag.features.sequence import NATOPS_POINTS
from wigwag.learn.sequences import read_sequence_dataset
from wigwag.learn.splits import blocked_split
from wigwag.recognizers.arm_motion import ArmMotionRecognizer, default_step
from wigwag.recognizers.sequence import SequenceClassifier, create_sequence_recognizer
from wigwag.skeletons import MP_POSE33
from wigwag.sources.synthetic import POSES, ScriptStep, SyntheticOperator
from wigwag.types import NOTHING, Skeleton

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
NATOPS = DATA / "sequences" / "natops" / "NATOPS_TRAIN.ts"
STREET = DATA / "media" / "videos" / "street_multi_person.avi"
FPS = 30.0

#: The models compared: the registry name and options (``seed004``: the shipped seed004_hmm).
MODELS: dict[str, dict[str, Any]] = {
    "seed004": {"name": "hmm", "emission": "discrete", "n_states": 9, "resample_to": 60, "n_symbols": 12},
    "tied_hmm": {
        "name": "hmm",
        "emission": "gaussian",
        "center": True,
        "covariance_type": "tied",
        "n_iter": 5,
    },
    "dtw": {"name": "dtw"},
    "minirocket": {"name": "minirocket"},
    "ensemble": {"name": "ensemble"},
}

_JOINTS = [MP_POSE33.index(NATOPS_FROM_POSE[point]) for point in NATOPS_POINTS]


def natops_skeleton(frame: np.ndarray) -> Skeleton:
    """One NATOPS frame (24 values: x, y, z of its eight points) as a MediaPipe Pose
    skeleton: the points at the joints :data:`NATOPS_FROM_POSE` names, in the world points
    and (x, y) in the image points, every other joint missing."""
    world = np.full((len(MP_POSE33), 3), np.nan)
    world[_JOINTS] = np.asarray(frame, dtype=float).reshape(len(NATOPS_POINTS), 3)
    scores = np.zeros(len(MP_POSE33))
    scores[_JOINTS] = 1.0
    return Skeleton(layout=MP_POSE33, points=world.copy(), scores=scores, world=world)


def replay(stage: ArmMotionRecognizer, sequence: np.ndarray) -> str:
    """The stage's answer at the last frame of ``sequence``, replayed from a fresh stream."""
    stage.reset()
    name = NOTHING
    for index, frame in enumerate(sequence):
        skeleton = natops_skeleton(frame)
        gestures = stage.recognize([skeleton], skeleton, index / FPS)
        name = gestures[0].name if gestures else NOTHING
    return name


def stream_cost(stage: ArmMotionRecognizer, sequences: list[np.ndarray]) -> dict[str, float]:
    """The stage's cost a frame (ms) on the sequences played one after the other as one
    continuous stream (:func:`stream_costs` with this stage alone)."""
    return stream_costs({"": stage}, sequences)[""]


def stream_costs(
    stages: dict[str, ArmMotionRecognizer], sequences: list[np.ndarray]
) -> dict[str, dict[str, float]]:
    """Each stage's cost a frame (ms) on the sequences played one after the other as one
    continuous stream, the stages fed each frame in turn (their order alternating), so that
    the shared machine's load falls on all of them alike. Per stage: the median and mean
    frame, the median frame that classified a window, and the median cost a frame of a
    classification spread over its ``step`` frames; each in wall time (``_ms``) and in the
    CPU time of this process (``_cpu_ms``, ``time.process_time``: what the stage costs
    the machine, whatever else runs on it)."""
    skeletons = [natops_skeleton(frame) for frame in np.vstack(sequences)]
    names = list(stages)
    walls: dict[str, list[float]] = {name: [] for name in names}
    cpus: dict[str, list[float]] = {name: [] for name in names}
    for stage in stages.values():
        stage.reset()
    for index, skeleton in enumerate(skeletons):
        for name in names if index % 2 == 0 else names[::-1]:
            wall, cpu = time.perf_counter(), time.process_time()
            stages[name].recognize([skeleton], skeleton, index / FPS)
            cpus[name].append(1000 * (time.process_time() - cpu))
            walls[name].append(1000 * (time.perf_counter() - wall))
    return {name: _cost_figures(stages[name], walls[name], cpus[name]) for name in names}


def _cost_figures(stage: ArmMotionRecognizer, walls: list[float], cpus: list[float]) -> dict[str, float]:
    first = stage.window - 1
    classified = range(first, len(walls), stage.step)
    figures = {}
    for unit, costs in (("ms", walls), ("cpu_ms", cpus)):
        # A classifying frame and the step - 1 after it: the cost a frame with the
        # classification spread over its step (a median over blocks, robust to stalls).
        blocks = [
            statistics.fmean(costs[i : i + stage.step])
            for i in range(first, len(costs) - stage.step + 1, stage.step)
        ]
        figures |= {
            f"frame_{unit}_median": statistics.median(costs),
            f"frame_{unit}_mean": statistics.fmean(costs),
            f"classify_{unit}_median": statistics.median(costs[i] for i in classified),
            f"spread_{unit}_median": statistics.median(blocks),
        }
    return figures


def _batch_path(model: SequenceClassifier) -> SequenceClassifier:
    """A copy of ``model`` whose live windows take the batch path (the cost before the
    one-window paths), members included; the same fitted arrays."""
    import copy

    reference = copy.copy(model)
    members = [copy.copy(member) for member in getattr(model, "members_", ())]
    for part in [reference, *members]:
        if hasattr(part, "single_window_path"):
            part.single_window_path = False
    if members:
        reference.members_ = members  # type: ignore[attr-defined]
    return reference


def agreement(model: SequenceClassifier, sequences: list[np.ndarray], step: int) -> dict[str, Any]:
    """eval's and the live stage's labels of ``sequences`` under one fitted model, how far
    the live path's probabilities are from eval's, and the cost a frame of the live stage
    (``fast``) and of the same stage on the batch path (``batch``), interleaved."""
    X, lengths = np.vstack(sequences), [len(s) for s in sequences]
    offline = [str(n) for n in model.predict(X, lengths)]
    window = len(sequences[0])
    stage = ArmMotionRecognizer(model, features="natops_points", window=window, step=step)
    stage.warm_up()
    live = [replay(stage, sequence) for sequence in sequences]
    same = sum(a == b for a, b in zip(offline, live, strict=True))
    # Each sequence alone is what a live window asks the model; eval asks for all at once.
    alone = np.vstack([model.predict_proba(s, [len(s)]) for s in sequences])
    gap = float(np.abs(alone - model.predict_proba(X, lengths)).max())
    reference = ArmMotionRecognizer(_batch_path(model), features="natops_points", window=window, step=step)
    costs = stream_costs({"fast": stage, "batch": reference}, sequences)
    return {
        "offline": offline,
        "live": live,
        "agreement": same / len(sequences),
        "proba_max_abs_diff": gap,
        **{f"{k}": v for k, v in costs["fast"].items()},
        **{f"batch_{k}": v for k, v in costs["batch"].items()},
    }


def evaluate(names: list[str]) -> dict[str, Any]:
    dataset = read_sequence_dataset(NATOPS)
    train, test = blocked_split(dataset.labels)
    sequences = dataset.sequences()
    train_part = dataset.subset(train)
    truth = [str(dataset.labels[i]) for i in test]
    tested = [sequences[i] for i in test]
    results: dict[str, Any] = {
        "data": "NATOPS_TRAIN.ts, blocked split (real, in distribution)",
        "train": len(train),
        "test": len(test),
        "load": os.getloadavg()[0],
        "models": {},
    }
    for name in names:
        options = dict(MODELS[name])
        model = create_sequence_recognizer(options.pop("name"), **options)
        model.fit(train_part.X, train_part.labels.tolist(), train_part.lengths.tolist())
        row: dict[str, Any] = {"load_before": os.getloadavg()[0]}
        for step in (1, default_step(model)):
            found = agreement(model, tested, step)
            row[f"step{step}"] = {k: v for k, v in found.items() if k not in ("offline", "live")}
        row["accuracy_eval"] = float(np.mean([a == b for a, b in zip(found["offline"], truth, strict=True)]))
        row["accuracy_live"] = float(np.mean([a == b for a, b in zip(found["live"], truth, strict=True)]))
        row["load_after"] = os.getloadavg()[0]
        results["models"][name] = row
        print(name, json.dumps(row))
    return results


# --- Synthetic arm motions: a kinematic figure (SYNTHETIC) -------------------------------------

#: Frames per second of the synthetic motions, and the frames of one training example.
SYNTHETIC_FPS = 15.0
SYNTHETIC_FRAMES = 30
#: The teleop profile of the synthetic motions: a beckon drives, a wave overhead stops.
SYNTHETIC_TELEOP = (
    "description: synthetic arm motions (benchmarks/eval_arm_motion_live.py)\n"
    "mappings:\n  beckon: {linear: 0.3}\n  wave_stop: stop\n"
)


def motion_angles(motion: str, t: float, rate: float, depth: float, phase: float) -> np.ndarray:
    """The four arm angles (right shoulder, right elbow, left shoulder, left elbow) of a
    motion at time t: ``beckon`` (the right forearm swung to and from the body, arm held
    out), ``wave_stop`` (both arms crossed overhead, swaying), ``walk`` (arms swinging at
    the sides), or a static pose of the synthetic figure (``rest``, ``forward``, ...,
    held with a slow drift). ``rate`` in Hz, ``depth`` scales the swing (about 1)."""
    wave = math.sin(2 * math.pi * rate * t + phase)
    if motion == "beckon":
        return np.array([95.0, 50.0 + 38.0 * depth * wave, 86.0, 175.0])
    if motion == "wave_stop":
        return np.array(
            [168.0 + 10 * depth * wave, 215.0 + 18 * depth * wave, 14.0 - 7 * depth * wave, 325.0]
        )
    if motion == "walk":
        return np.array([172.0 + 7 * depth * wave, 95.0 + 6 * wave, 9.0 + 5 * depth * wave, 85.0 - 6 * wave])
    drift = 4.0 * depth * math.sin(2 * math.pi * 0.2 * t + phase)
    return np.array(POSES[motion]) + np.array([drift, -drift, drift / 2, drift])


class MotionOperator(SyntheticOperator):
    """The synthetic figure (``sources/synthetic.py``) performing ``segments``, each a
    (motion of :func:`motion_angles`, seconds) pair, with fresh rate, depth and phase per
    segment and ``noise_deg`` of angle noise a frame; frames labelled SYNTHETIC."""

    def __init__(
        self, segments: Sequence[tuple[str, float]], *, seed: int = 0, noise_deg: float = 2.0
    ) -> None:
        total = sum(seconds for _, seconds in segments)
        super().__init__(
            (ScriptStep("rest", total),),
            fps=SYNTHETIC_FPS,
            transition=0.0,
            noise_deg=noise_deg,
            dropout=0.0,
            seed=seed,
        )
        rng = np.random.default_rng(seed)
        self.segments = [
            (motion, start, (rng.uniform(0.9, 1.4), rng.uniform(0.8, 1.2), rng.uniform(0, 2 * math.pi)))
            for (motion, _), start in zip(
                segments, np.cumsum([0.0] + [s for _, s in segments])[:-1], strict=True
            )
        ]

    def motion_at(self, t: float) -> str:
        """The motion performed at t."""
        return next(motion for motion, start, _ in reversed(self.segments) if t >= start - 1e-9)

    def _angles(self, t: float) -> np.ndarray | None:
        motion, start, (rate, depth, phase) = next(s for s in reversed(self.segments) if t >= s[1] - 1e-9)
        noisy: np.ndarray = motion_angles(motion, t - start, rate, depth, phase) + self._rng.normal(
            0.0, self.noise_deg, 4
        )
        return noisy

    def skeleton(self, t: float, *, world: bool = False) -> Skeleton:
        """The figure at t as the source gives it (no image drawn); with ``world``, metric
        world points too (the flat figure 1.7 m tall about its hips, z = 0, MediaPipe's
        axes), for the feature sets that need them."""
        angles = self._angles(t)
        assert angles is not None
        pixels = self._body(angles, t)
        points = np.zeros((len(MP_POSE33), 3))
        points[:, :2] = pixels / (self.width, self.height)
        metric = None
        if world:
            hips = pixels[[MP_POSE33.index("left_hip"), MP_POSE33.index("right_hip")]].mean(axis=0)
            metric = np.zeros((len(MP_POSE33), 3))
            metric[:, :2] = (pixels - hips) * 1.7 / (self.height * 6.2 / 9.0)
        scores = np.full(len(MP_POSE33), 0.95)
        return Skeleton(MP_POSE33, points, scores, world=metric, image_size=(self.width, self.height))


#: The training examples' motions: the two gestures, and what is no gesture (walking, the
#: marshalling set's static poses held).
SYNTHETIC_CLASSES = {
    "beckon": ("beckon",),
    "wave_stop": ("wave_stop",),
    "none": ("walk", "rest", "forward", "left", "right", "slow_down"),
}


def synthetic_sequences(
    per_class: int = 12, seed: int = 0, features: str = "arm_angles"
) -> tuple[list[np.ndarray], list[str]]:
    """Training examples (rows of ``features``, SYNTHETIC_FRAMES frames each) and labels."""
    sequences, labels = [], []
    for c, (label, motions) in enumerate(SYNTHETIC_CLASSES.items()):
        for i in range(per_class):
            motion = motions[i % len(motions)]
            operator = MotionOperator([(motion, SYNTHETIC_FRAMES / SYNTHETIC_FPS)], seed=seed + 1000 * c + i)
            times = np.arange(SYNTHETIC_FRAMES) / SYNTHETIC_FPS
            skeletons = [operator.skeleton(t, world=features != "arm_angles") for t in times]
            sequences.append(np.stack([arm_motion_row(skeleton, features) for skeleton in skeletons]))
            labels.append(label)
    return sequences, labels


def synthetic_model(
    out: Path, *, recognizer: str = "dtw", features: str = "arm_angles", per_class: int = 12, **options: Any
) -> Path:
    """A model of the synthetic motions on ``features``, written as ``wigwag train`` would."""
    sequences, labels = synthetic_sequences(per_class, features=features)
    model = create_sequence_recognizer(recognizer, **options)
    model.fit(np.vstack(sequences), labels, [len(s) for s in sequences])
    return model.save(out, sequence_frames=SYNTHETIC_FRAMES, arm_features=features)


def street_row(folder: Path) -> dict[str, Any]:
    """``wigwag run --arm-motion`` on the street video: commands sent, and those that move."""
    model = synthetic_model(folder / "motions.npz")
    teleop = folder / "motions_teleop.yaml"
    teleop.write_text(SYNTHETIC_TELEOP)
    log = folder / "street.jsonl"
    wigwag = Path(sys.executable).parent / "wigwag"
    args = ["run", "--source", str(STREET), "--arm-motion", str(model), "--teleop", str(teleop)]
    subprocess.run([str(wigwag), *args, "--robot", "log", "--log", str(log)], check=True, capture_output=True)
    lines = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    commands = [c for line in lines for c in line.get("commands", [])]
    moving = [c for c in commands if any(abs(float(c.get(k, 0.0) or 0.0)) > 0 for k in ("linear", "angular"))]
    motions = [
        line for line in lines if any(g.get("recognizer") == "arm_motion" for g in line.get("gestures", []))
    ]
    return {
        "frames": len(lines),
        "operator_frames": sum(1 for line in lines if line.get("operator")),
        "commands": len(commands),
        "moving": len(moving),
        "motion_frames": len(motions),
    }


def seed004_synthetic_row(folder: Path) -> dict[str, Any]:
    """Seed 004's fused HMMs (``seed004_fused_hmm``) on ``arm_sequence`` rows of the
    synthetic figure's world points (SYNTHETIC): trained on the synthetic examples, then a
    fresh stream (walking, then beckoning) through the live stage: the share of beckon
    frames named beckon, of walking frames named nothing, the agreement of every classified
    window with ``predict`` on ``arm_motion_row``'s rows (the live rows are computed on
    floats), and the stage's cost a frame."""
    from wigwag.learn.sequence_training import load_recognizer_options

    options = load_recognizer_options(Path("seed004_fused_hmm"), "fused_hmm")
    path = synthetic_model(folder / "seed004.npz", recognizer="fused_hmm", features="arm_sequence", **options)
    stage = ArmMotionRecognizer.from_file(path)
    operator = MotionOperator([("walk", 4.0), ("beckon", 6.0)], seed=5)
    skeletons = [operator.skeleton(i / SYNTHETIC_FPS, world=True) for i in range(round(10 * SYNTHETIC_FPS))]
    names, costs = [], []
    for index, skeleton in enumerate(skeletons):
        started = time.perf_counter()
        gestures = stage.recognize([skeleton], skeleton, index / SYNTHETIC_FPS)
        costs.append(1000 * (time.perf_counter() - started))
        names.append(gestures[0].name if gestures else NOTHING)
    rows = np.stack([arm_motion_row(skeleton, "arm_sequence") for skeleton in skeletons])
    ends = list(range(stage.window - 1, len(skeletons), stage.step))
    windows = [rows[end - stage.window + 1 : end + 1] for end in ends]
    offline = stage.model.predict(np.vstack(windows), [stage.window] * len(windows)).tolist()
    walk, beckon = names[stage.window : 60], names[60 + stage.window :]
    blocks = [
        statistics.fmean(costs[i : i + stage.step]) for i in range(ends[0], len(costs) - stage.step + 1, 3)
    ]
    return {
        "walk_nothing": walk.count(NOTHING) / len(walk),
        "beckon_named": beckon.count("beckon") / len(beckon),
        "agreement": float(np.mean([names[end] == o for end, o in zip(ends, offline, strict=True)])),
        "frame_ms_median": statistics.median(costs),
        "spread_ms_median": statistics.median(blocks),
        "step": stage.step,
    }


def no_signal_row(video: Path, model: Path) -> dict[str, Any]:
    """A model through the live stage on a real video where nobody signals (MediaPipe Pose
    and the operator tracker as ``wigwag run`` builds them): the operator's frames, those
    whose row is finite and the longest run of them (a window needs ``window`` in a row),
    the frames whose window was classified and what they answered."""
    from wigwag.app import estimator_stage
    from wigwag.sources import open_source
    from wigwag.spec import PipelineSpec
    from wigwag.tracking import OperatorTracker

    spec = PipelineSpec()
    source = open_source(str(video))
    estimator, tracker = estimator_stage(spec, source), OperatorTracker(**spec.tracker.model_dump())
    stage = ArmMotionRecognizer.from_file(model)
    operator_frames = finite = run = longest = 0
    answers: dict[str, int] = {}
    for frame in source:
        operator = tracker.update(estimator.estimate(frame), frame.t)
        answer = stage.observe(operator, frame.t)
        if operator is not None:
            operator_frames += 1
            ok = bool(np.isfinite(arm_motion_row(operator, stage.features)).all())
            finite, run = finite + ok, run + 1 if ok else 0
            longest = max(longest, run)
        if answer is not None:
            answers[answer.name] = answers.get(answer.name, 0) + 1
    return {
        "video": video.name,
        "operator_frames": operator_frames,
        "finite_rows": finite,
        "longest_finite_run": longest,
        "window": stage.window,
        "classified_frames": sum(answers.values()),
        "answers": answers,
    }


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--models", default=",".join(MODELS), help="comma-separated: " + ", ".join(MODELS))
    parser.add_argument("--json", type=Path, help="write the figures here")
    parser.add_argument("--street", action="store_true", help="also the street video row")
    parser.add_argument(
        "--seed004", action="store_true", help="also seed 004's fused HMMs on synthetic motions"
    )
    args = parser.parse_args()
    if not NATOPS.exists():
        raise SystemExit(f"{NATOPS} not found: this benchmark needs ../shared/data")
    results = evaluate([n.strip() for n in args.models.split(",") if n.strip()]) if args.models else {}
    if args.seed004:
        with tempfile.TemporaryDirectory() as folder:
            results["seed004_synthetic"] = seed004_synthetic_row(Path(folder))
        print("seed004_synthetic", json.dumps(results["seed004_synthetic"]))
    if args.street:
        with tempfile.TemporaryDirectory() as folder:
            results["street"] = street_row(Path(folder))
            print("street", json.dumps(results["street"]))
            model = synthetic_model(Path(folder) / "motions.npz")
            videos = [STREET, DATA / "media" / "videos" / "thumbs_up.mp4"]
            results["no_signal"] = [no_signal_row(video, model) for video in videos if video.exists()]
        for row in results["no_signal"]:
            print("no_signal", json.dumps(row))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
