"""A real walker composited across a real gesturing operator, run as ``wigwag run`` runs.

Issue 27 item 4: the operator must be kept while a bystander crosses in front. The clip is
made of real footage: each frame is a frame of ``thumbs_up.mp4`` (a real person raising a
thumb, Apache-2.0) scaled to 0.4 of the clip's width at the bottom of a wider black frame
(the video's own background is a black curtain), with a real walker pasted over it: the
woman in the blue jacket of ``street_multi_person.avi`` (frames 150-205, every 4th, played
forwards and back), cut out with MediaPipe Pose's own segmentation mask (the model inside
the wheel; the mask's soft edge is the paste's alpha), scaled so her neck (nose to
shoulders) is ``size`` times the operator's. She comes into view at 0.4 s, stands beside
the operator for ``pause`` seconds, then crosses in front of them in ``crossing``
seconds. The street video's licence is non-commercial research: the clips are built into
a temporary folder and deleted (``--keep DIR`` keeps them to look at; never commit them).

Each clip is run as ``wigwag run --source clip.mp4 --gestures marshalling --max-people 3
--tracker-events --tracker-lost-after 1.0 --log run.jsonl`` (in process, through
:func:`wigwag.app.build_pipeline`, with a tap that sees the tracker's operator), with the
appearance cue on and off (``--tracker-skip-appearance``). Each frame's operator is judged
against the composition: whose shoulders it has, the operator's (where thumbs_up.mp4 has
them) or the walker's (where she was pasted). A frame is *wrong* when the tracker answers
the walker, or a new track in place of the first operator (after a loss). ::

    .venv/bin/python benchmarks/bench_crossing_video.py --sizes 1.0 1.2 --pauses 0.4 0.8 --crossings 1.2 1.6

``tests/test_crossing_video.py`` runs one of these clips (1.0x, 0.8 s, 1.6 s).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

VIDEOS = Path(__file__).resolve().parents[2] / "shared" / "data" / "media" / "videos"
OPERATOR_VIDEO = VIDEOS / "thumbs_up.mp4"
WALKER_VIDEO = VIDEOS / "street_multi_person.avi"
FPS = 25.0
#: A clip ends 0.8 s after the crossing: the operator must be answered on its last 5 frames.
BACK_FRAMES = 5
#: MediaPipe Pose's landmarks of the shoulders (the legacy solution's indices).
_NOSE, _LEFT_SHOULDER, _RIGHT_SHOULDER = 0, 11, 12


@dataclass(frozen=True)
class Cutout:
    """One frame of the walker: her pixels (BGR) and alpha (0..1) cropped to her mask, her
    shoulders' midpoint in the crop's pixels, and her neck (the nose to that midpoint: a
    size that turning side on does not change)."""

    pixels: np.ndarray
    alpha: np.ndarray
    shoulders: tuple[float, float]
    neck: float


#: The street video's frames where the woman in the blue jacket walks (before, she stands
#: hugging a friend, seen from behind).
WALKER_FRAMES = (150, 205)


def walker_cutouts(frames: int = 14, *, every: int = 4, start: int = WALKER_FRAMES[0]) -> list[Cutout]:
    """The walker of the street video on ``frames`` frames (every ``every``-th from
    ``start``: the video is 50 fps, the clip 25), cut out by MediaPipe Pose's segmentation
    (the person one-person Pose follows there: the woman in the blue jacket)."""
    import mediapipe as mp

    cutouts: list[Cutout] = []
    capture = cv2.VideoCapture(str(WALKER_VIDEO))
    pose = mp.solutions.pose.Pose(static_image_mode=False, model_complexity=1, enable_segmentation=True)
    try:
        index = 0
        if capture.set(cv2.CAP_PROP_POS_FRAMES, start):  # her frames only (a seek, when it works)
            index = start
        while len(cutouts) < frames:
            ok, image = capture.read()
            index += 1
            if not ok:
                break
            if (index - 1) < start or (index - 1 - start) % every:
                continue  # only her frames go through Pose (tracking across the gaps)
            found = pose.process(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
            if found.pose_landmarks is None or found.segmentation_mask is None:
                continue
            cutout = _cut(image, found.pose_landmarks.landmark, found.segmentation_mask)
            if cutout is not None:
                cutouts.append(cutout)
    finally:
        pose.close()
        capture.release()
    return cutouts


def _cut(image: np.ndarray, landmarks: Any, mask: np.ndarray) -> Cutout | None:
    """Her pixels: the mask, kept to the box of her own landmarks (grown by a third of her
    neck, and a neck above for the head), so the people she walks with stay out."""
    height, width = image.shape[:2]
    left, right, nose = landmarks[_LEFT_SHOULDER], landmarks[_RIGHT_SHOULDER], landmarks[_NOSE]
    mx, my = (left.x + right.x) / 2 * width, (left.y + right.y) / 2 * height
    neck = math.hypot(nose.x * width - mx, nose.y * height - my)
    seen = [(p.x * width, p.y * height) for p in landmarks if p.visibility > 0.5]
    if len(seen) < 5 or not neck > 2:
        return None
    lx, ly = np.min(seen, axis=0)
    hx = np.max(seen, axis=0)[0]
    keep = np.zeros_like(mask, dtype=bool)
    keep[max(int(ly - neck), 0) :, max(int(lx - neck / 3), 0) : int(hx + neck / 3) + 1] = True
    mask = np.where(keep, mask, 0.0)
    ys, xs = np.nonzero(mask > 0.5)
    if len(xs) < 100:
        return None
    x0, y0 = max(int(xs.min()) - 4, 0), max(int(ys.min()) - 4, 0)
    x1, y1 = min(int(xs.max()) + 5, width), min(int(ys.max()) + 5, height)
    alpha = cv2.GaussianBlur(mask.astype(np.float32), (5, 5), 0)[y0:y1, x0:x1]
    return Cutout(
        pixels=image[y0:y1, x0:x1].copy(),
        alpha=np.clip(alpha, 0.0, 1.0),
        shoulders=(mx - x0, my - y0),
        neck=neck,
    )


def operator_frames(width: int, frames: int, start: int = 0) -> list[np.ndarray]:
    """``frames`` frames of thumbs_up.mp4 from ``start``, scaled to :data:`OPERATOR_PART`
    of ``width`` and placed at the bottom in the middle of a 16:9 frame ``width`` wide, as
    a wider camera would see the operator, with room beside and above them. The rest is
    black, as the video's own background around the operator is (a black curtain)."""
    capture = cv2.VideoCapture(str(OPERATOR_VIDEO))
    images: list[np.ndarray] = []
    try:
        index = 0
        while len(images) < frames:
            ok, image = capture.read()
            if not ok:
                break
            if index >= start:
                part = round(width * OPERATOR_PART / 2) * 2
                small = cv2.resize(image, (part, part * 9 // 16), interpolation=cv2.INTER_AREA)
                wide = np.zeros((width * 9 // 16, width, 3), dtype=np.uint8)
                left = (width - part) // 2
                wide[wide.shape[0] - small.shape[0] :, left : left + part] = small
                images.append(wide)
            index += 1
    finally:
        capture.release()
    return images


@dataclass
class Clip:
    """A composited clip's truth, frame by frame: the walker's shoulders' midpoint (x, y in
    the clip's pixels; None where she is out of the frame) and her shoulder width."""

    path: Path
    width: int
    height: int
    walker: list[tuple[float, float] | None] = field(default_factory=list)
    walker_width: float = 0.0


#: The part of the clip's width the operator's video fills, and the operator's shoulders
#: in the clip (thumbs_up.mp4's, MediaPipe Pose, medians over the video, moved to where
#: :func:`operator_frames` puts it; parts of the clip's width and height), their
#: width (part of the clip's width) and their neck (nose to the shoulders' midpoint, part
#: of its height). The walker is sized by her neck against the operator's.
OPERATOR_PART = 0.4
OPERATOR_SHOULDERS = (0.5 + OPERATOR_PART * (0.485 - 0.5), 1 - OPERATOR_PART * (1 - 0.93))
OPERATOR_WIDTH = 0.43 * OPERATOR_PART
OPERATOR_NECK = 0.43 * OPERATOR_PART


def build_clip(
    out: Path,
    *,
    size: float,
    width: int = 960,
    frames: int = 80,
    enter: int = 10,
    pause_s: float = 0.8,
    crossing_s: float = 1.6,
    cutouts: list[Cutout] | None = None,
) -> Clip:
    """Write the composited clip to ``out`` (H.264 MP4 through wigwag's writer): the
    operator's video throughout; the walker from frame ``enter``, standing at the left for
    ``pause_s`` (beside the operator, apart), then crossing in front of them to the right
    in ``crossing_s`` seconds, her shoulders
    ``size`` times the operator's neck, half a neck above the operator's."""
    from wigwag.video import VideoSink

    backgrounds = operator_frames(width, frames)
    height = backgrounds[0].shape[0]
    cutouts = cutouts if cutouts is not None else walker_cutouts(frames)
    neck = size * OPERATOR_NECK * height
    scale = neck / float(np.median([c.neck for c in cutouts]))
    y = OPERATOR_SHOULDERS[1] * height - neck / 2
    target = size * OPERATOR_WIDTH * width
    clip = Clip(out, width, height, walker_width=target)
    pause = int(pause_s * FPS)
    start_x, end_x = 0.12 * width, 0.88 * width
    with VideoSink(out, fps=FPS) as writer:
        for index, background in enumerate(backgrounds):
            image = background.copy()
            at: tuple[float, float] | None = None
            if index >= enter:
                moving = max(0, index - enter - pause) / (crossing_s * FPS)
                x = start_x + min(moving, 1.0) * (end_x - start_x)
                cutout = cutouts[_ping_pong(index - enter, len(cutouts))]
                if _paste(image, cutout, scale, (x, y)):
                    at = (x, y)
            clip.walker.append(at)
            writer.write(image)
    return clip


def _ping_pong(index: int, count: int) -> int:
    """The cutouts played forwards, then backwards, and so on: her motion never jumps."""
    if count < 2:
        return 0
    phase = index % (2 * count - 2)
    return phase if phase < count else 2 * count - 2 - phase


def _paste(image: np.ndarray, cutout: Cutout, scale: float, at: tuple[float, float]) -> bool:
    """Paste ``cutout`` scaled by ``scale`` with its shoulders' midpoint at ``at``; whether
    any of it landed in the image."""
    pixels = cv2.resize(cutout.pixels, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
    alpha = cv2.resize(cutout.alpha, None, fx=scale, fy=scale, interpolation=cv2.INTER_LINEAR)
    x0 = round(at[0] - cutout.shoulders[0] * scale)
    y0 = round(at[1] - cutout.shoulders[1] * scale)
    h, w = image.shape[:2]
    ax0, ay0, ax1, ay1 = max(x0, 0), max(y0, 0), min(x0 + pixels.shape[1], w), min(y0 + pixels.shape[0], h)
    if ax1 <= ax0 or ay1 <= ay0:
        return False
    region = (slice(ay0, ay1), slice(ax0, ax1))
    crop = (slice(ay0 - y0, ay1 - y0), slice(ax0 - x0, ax1 - x0))
    weight = alpha[crop][..., None]
    image[region] = (weight * pixels[crop] + (1 - weight) * image[region]).astype(np.uint8)
    return True


@dataclass
class Verdict:
    """One run on a clip: per frame who the tracker answered (``operator``, ``walker`` or
    None), the log's operator events and the commands sent."""

    who: list[str | None]
    events: list[dict[str, Any]]
    commands: int
    crossing: list[int]

    @property
    def kept(self) -> bool:
        """The operator kept: never the walker nor a new track, and the operator again on
        each of the last :data:`BACK_FRAMES` frames (held through the cover, then back)."""
        return self.wrong == 0 and self.who[-BACK_FRAMES:] == ["operator"] * BACK_FRAMES

    @property
    def wrong(self) -> int:
        """Frames where the walker was answered as the operator, or a track other than the
        first one was."""
        return sum(w == "walker" or w == "new track" for w in self.who)


class _OperatorTap:
    """Keeps each frame's operator skeleton (the tracker's answer)."""

    def __init__(self) -> None:
        self.operators: list[Any] = []

    def write(self, record: Any) -> None:
        if record.frame is not None:
            self.operators.append(record.operator)

    def close(self) -> None:
        pass


def run_clip(
    clip: Clip, log: Path, *, appearance: bool, max_people: int = 3, lost_after: float = 1.0
) -> Verdict:
    """``wigwag run --source clip --max-people N --tracker-events --log log`` (in process,
    through ``build_pipeline``, so that a tap sees the operator), and each frame judged."""
    from wigwag.app import build_pipeline
    from wigwag.sources.base import open_source

    tap = _OperatorTap()
    with open_source(str(clip.path)) as source:
        pipeline = build_pipeline(
            source, taps=[tap], gestures="marshalling", robot="log", log=log, max_people=max_people,
            tracker_events=True, tracker_skip_appearance=not appearance, tracker_lost_after=lost_after,
        )  # fmt: skip
        pipeline.run()
    lines = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    events = [e for line in lines for e in line.get("operator_events", ())]
    commands = sum(len(line["commands"]) for line in lines if line.get("frame") is not None)
    who = [_who(operator, clip, index) for index, operator in enumerate(tap.operators)]
    crossing = [i for i, at in enumerate(clip.walker) if at is not None and _near_operator(at, clip)]
    return Verdict(who, events, commands, crossing)


def _near_operator(at: tuple[float, float], clip: Clip) -> bool:
    """Whether the walker, shoulders at ``at``, overlaps the operator's upper body."""
    reach = (OPERATOR_WIDTH * clip.width + clip.walker_width) / 2
    return abs(at[0] - OPERATOR_SHOULDERS[0] * clip.width) < reach


def _who(operator: Any, clip: Clip, index: int) -> str | None:
    """Whose shoulders the tracker's operator has: the operator's (their place in
    thumbs_up.mp4), the walker's (where she was pasted), or a new track's."""
    if operator is None:
        return None
    if operator.track_id != 0:
        return "new track"
    points = operator.points
    middle = (points[_LEFT_SHOULDER, :2] + points[_RIGHT_SHOULDER, :2]) / 2 * (clip.width, clip.height)
    if not np.isfinite(middle).all():
        return "operator"  # no shoulders to place them by; the track is the operator's
    mine = math.dist(middle, (OPERATOR_SHOULDERS[0] * clip.width, OPERATOR_SHOULDERS[1] * clip.height))
    walker = clip.walker[index]
    theirs = math.inf if walker is None else math.dist(middle, walker)
    return "operator" if mine <= theirs else "walker"


def tracker_cost(clip: Clip, repeats: int = 7) -> dict[str, float]:
    """The tracker's time per frame on ``clip``'s frames with two or more people, with the
    appearance cue and without (``--tracker-skip-appearance``), in microseconds: MultiPose
    runs once, then the two trackers go through the frames in turn, ``repeats`` times each,
    interleaved; medians of each run's mean."""
    import statistics
    import time

    from wigwag.estimators.multi_pose import pose_estimator
    from wigwag.sources.base import open_source
    from wigwag.tracking import OperatorTracker

    estimator = pose_estimator(max_people=3)
    seen = []
    with open_source(str(clip.path)) as source:
        for frame in source:
            seen.append((frame.image, estimator.estimate(frame), frame.t))
    estimator.close()
    crowded = sum(len(skeletons) > 1 for _, skeletons, _ in seen)
    runs: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(repeats):
        for skip in (True, False):
            tracker = OperatorTracker(skip_appearance=skip, lost_after=1.0)
            started = time.perf_counter()
            for image, skeletons, t in seen:
                tracker.see(image)
                tracker.update(skeletons, t)
            runs[skip].append((time.perf_counter() - started) / len(seen) * 1e6)
    return {
        "frames": len(seen),
        "frames_with_two_or_more": crowded,
        **_similarities(clip, seen),
        "without_cue_us": round(statistics.median(runs[True]), 1),
        "with_cue_us": round(statistics.median(runs[False]), 1),
    }


def search_cost(clip: Clip) -> dict[str, float]:
    """What MultiPose's search for a missing operator (estimators/operator_search.py) costs
    on ``clip``, run as ``wigwag run`` runs it (the tracker with the cue tells MultiPose its
    operator after each frame): milliseconds of the search's own call on the frames it
    searched, microseconds on the others, beside the whole estimate's per frame."""
    import statistics
    import time

    from wigwag.estimators.multi_pose import MultiPose
    from wigwag.sources.base import open_source
    from wigwag.tracking import OperatorTracker

    estimator = MultiPose(max_people=3)
    search = estimator._search
    timed: list[tuple[bool, float]] = []
    original = search.run

    def run(*args: Any) -> None:
        before, started = search.searches, time.perf_counter()
        original(*args)
        timed.append((search.searches > before, time.perf_counter() - started))

    search.run = run  # type: ignore[method-assign]
    tracker = OperatorTracker(lost_after=1.0)
    estimates = []
    with open_source(str(clip.path)) as source:
        for frame in source:
            started = time.perf_counter()
            skeletons = estimator.estimate(frame)
            estimates.append(time.perf_counter() - started)
            tracker.see(frame.image)
            estimator.follow(tracker.update(skeletons, frame.t))
    estimator.close()
    searched = [d for yes, d in timed if yes]
    idle = [d for yes, d in timed if not yes]
    return {
        "frames": len(timed),
        "frames_searched": len(searched),
        "search_ms_p50": round(statistics.median(searched) * 1e3, 2) if searched else 0.0,
        "search_ms_mean": round(statistics.fmean(searched) * 1e3, 2) if searched else 0.0,
        "idle_us_p50": round(statistics.median(idle) * 1e6, 2) if idle else 0.0,
        "estimate_ms_p50": round(statistics.median(estimates) * 1e3, 2),
    }


def search_cost_blanked(frames: int = 60, blanked: tuple[int, int] = (20, 45)) -> dict[str, float]:
    """The search's cost where it searches: two copies of thumbs_up.mp4 side by side (the
    right one mirrored; tests/estimators/test_follow_search.py's scene), the left person the
    operator, blanked (black) on frames ``blanked[0]`` to ``blanked[1]`` - 1, MultiPose told
    the left person while seen and None while blanked, as the tracker would. The frames
    searched, the estimate's median milliseconds on the blanked frames (compare a run with
    ``operator_search.SEARCH_S`` 0) and the frame the operator is found again."""
    import statistics
    import time

    from wigwag.estimators.multi_pose import MultiPose
    from wigwag.types import Frame

    capture = cv2.VideoCapture(str(OPERATOR_VIDEO))
    estimator = MultiPose(max_people=3)
    search, timed, back = estimator._search, [], None
    searched = 0
    try:
        for index in range(frames):
            ok, image = capture.read()
            if not ok:
                break
            small = cv2.resize(image, (640, 360), interpolation=cv2.INTER_AREA)
            pair = np.zeros((360, 1280, 3), dtype=np.uint8)
            covered = blanked[0] <= index < blanked[1]
            if not covered:
                pair[:, :640] = small
            pair[:, 640:] = small[:, ::-1]
            before, started = search.searches, time.perf_counter()
            skeletons = estimator.estimate(Frame(t=index / FPS, index=index, image=pair))
            searched += search.searches > before
            if covered:
                timed.append(time.perf_counter() - started)
            left = next((s for s in skeletons if np.nanmedian(s.points[:, 0]) < 0.35), None)
            if back is None and left is not None and index >= blanked[1]:
                back = index
            estimator.follow(None if covered else left)
    finally:
        capture.release()
        estimator.close()
    return {
        "blanked_frames": blanked[1] - blanked[0],
        "frames_searched": searched,
        "estimate_ms_p50_blanked": round(statistics.median(timed) * 1e3, 2) if timed else 0.0,
        "operator_back_at_frame": -1 if back is None else back,
    }


def _similarities(clip: Clip, seen: list[tuple[Any, list[Any], float]]) -> dict[str, list[float]]:
    """How like the tracker's remembered look each person's is, on the frames with a
    remembered look, by who they are (the composition's truth): 5th, 50th, 95th percentile."""
    from wigwag.features.appearance import appearance, look_similarity
    from wigwag.tracking import OperatorTracker

    tracker = OperatorTracker(lost_after=1.0)
    found: dict[str, list[float]] = {"operator": [], "walker": []}
    for index, (image, skeletons, t) in enumerate(seen):
        tracker.see(image)
        tracker.update(skeletons, t)
        remembered = tracker._look.look if tracker._look is not None else None
        if remembered is None or len(skeletons) < 2:
            continue
        for skeleton in skeletons:
            look = appearance(image, skeleton)  # None without both shoulders
            if look is not None:
                found[_whose(skeleton, clip, index)].append(look_similarity(remembered, look))
    return {
        f"{who}_similarity_p5_p50_p95": [round(float(v), 2) for v in np.percentile(values, [5, 50, 95])]
        for who, values in found.items()
        if values
    }


def _whose(skeleton: Any, clip: Clip, index: int) -> str:
    """Whose shoulders ``skeleton`` has: the operator's or the walker's, the nearer."""
    points = skeleton.points
    middle = (points[_LEFT_SHOULDER, :2] + points[_RIGHT_SHOULDER, :2]) / 2 * (clip.width, clip.height)
    mine = math.dist(middle, (OPERATOR_SHOULDERS[0] * clip.width, OPERATOR_SHOULDERS[1] * clip.height))
    walker = clip.walker[index]
    return "operator" if walker is None or mine <= math.dist(middle, walker) else "walker"


#: Each frame's answer in one letter: the operator, the walker, nobody (hidden), a new track.
_LETTERS = {"operator": "o", "walker": "W", None: ".", "new track": "N"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--sizes", type=float, nargs="+", default=[1.0, 1.2])
    parser.add_argument("--pauses", type=float, nargs="+", default=[0.4, 0.8],
                        help="seconds the walker stands beside the operator first")  # fmt: skip
    parser.add_argument("--crossings", type=float, nargs="+", default=[1.2, 1.6],
                        help="seconds the walker takes to cross")  # fmt: skip
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--lost-after", type=float, default=1.0, help="the tracker's lost_after")
    parser.add_argument(
        "--cost", action="store_true", help="time the tracker (cue on, off) and the search instead"
    )
    parser.add_argument("--keep", type=Path, help="keep the clips in this folder (do not commit them)")
    args = parser.parse_args(argv)
    for path in (OPERATOR_VIDEO, WALKER_VIDEO):
        if not path.is_file():
            print(f"real video not found: {path}", file=sys.stderr)
            return 2
    cutouts = walker_cutouts()
    if args.cost:
        with tempfile.TemporaryDirectory() as folder:
            clip = build_clip(Path(folder) / "crossing.mp4", size=1.0, width=args.width, cutouts=cutouts)
            print(json.dumps(tracker_cost(clip)))
            lost = build_clip(Path(folder) / "lost.mp4", size=1.0, width=args.width, frames=70, pause_s=0.4,
                              crossing_s=1.2, cutouts=cutouts)  # fmt: skip
            print(json.dumps({"search": "0.4 s beside, 1.2 s crossing", **search_cost(lost)}))
            print(json.dumps({"search": "blanked side by side", **search_cost_blanked()}))
        return 0
    totals = {False: [0, 0, 0], True: [0, 0, 0]}  # walker frames, wrong frames, runs kept
    with tempfile.TemporaryDirectory() as folder:
        where = args.keep or Path(folder)
        where.mkdir(parents=True, exist_ok=True)
        for pause, crossing, size in itertools.product(args.pauses, args.crossings, args.sizes):
            # 0.4 s alone, the pause beside, the crossing, then 0.8 s for the operator to be found again.
            frames = round((0.4 + pause + crossing + 0.8) * FPS)
            clip = build_clip(where / f"crossing_{pause}_{crossing}_{size}.mp4", size=size, width=args.width,
                              frames=frames, pause_s=pause, crossing_s=crossing, cutouts=cutouts)  # fmt: skip
            for appearance in (False, True):
                log = where / f"crossing_{pause}_{crossing}_{size}_{appearance}.jsonl"
                verdict = run_clip(clip, log, appearance=appearance, lost_after=args.lost_after)
                walker = sum(w == "walker" for w in verdict.who)
                kept = verdict.kept
                total = totals[appearance]
                total[0], total[1], total[2] = total[0] + walker, total[1] + verdict.wrong, total[2] + kept
                print(json.dumps({
                    "pause_s": pause, "crossing_s": crossing, "size": size, "appearance": appearance,
                    "frames": len(verdict.who), "crossing_frames": len(verdict.crossing),
                    "walker_frames": walker, "wrong": verdict.wrong, "kept": kept,
                    "hidden": sum(w is None for w in verdict.who), "commands": verdict.commands,
                    "events": [f"{e['event']} {e['track']}" for e in verdict.events],
                    "frames_who": "".join(_LETTERS[w] for w in verdict.who),
                }), flush=True)  # fmt: skip
    for appearance, (walker, wrong, kept) in totals.items():
        print(
            json.dumps({"appearance": appearance, "walker_frames": walker, "wrong": wrong, "runs_kept": kept})
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
