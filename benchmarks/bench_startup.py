"""What ``wigwag run`` costs over the bare MediaPipe loop it wraps: wall time, CPU, memory.

Every measurement is one fresh process, timed from the outside; wigwag's and the bare
loop's runs are interleaved (pair by pair, alternating which goes first) so that the load of
other programs on the machine falls on both alike, and the medians of their ratios are
what counts:

(a) ``wigwag run --source thumbs_up.mp4 --robot log`` (MediaPipe Pose on 195 frames):
    whole-process wall time and peak RSS, against a bare loop (``cv2.VideoCapture`` +
    ``mp.solutions.pose.Pose`` with wigwag's options, no drawing) run the same way;
(b) the same with ``--max-frames 1``: the CPU time (user + sys) of start-up;
(c) ``wigwag --help``: the wall time of the command that only prints.

Peak RSS and CPU come from ``os.wait4`` of each child (its own rusage, not the maximum
over all children). The children run as an installed wigwag does, with its bytecode
compiled once (``pip install`` compiles it; the bare loop's libraries were compiled the
same way): ``PYTHONDONTWRITEBYTECODE`` is dropped, the bytecode goes to a temporary
``PYTHONPYCACHEPREFIX``, and each command runs once before the timed pairs.
``--no-bytecode-cache`` keeps the environment as it is instead (in a checkout with
``PYTHONDONTWRITEBYTECODE=1`` every run then compiles wigwag's sources, about a second).

Exits 1 in full mode when a ratio misses its goal (issue 15); exits 0 with "skipped" when
the shared data folder is absent::

    PYTHONPATH=src .venv/bin/python benchmarks/bench_startup.py            # 5 pairs
    PYTHONPATH=src .venv/bin/python benchmarks/bench_startup.py --pairs 7 --json out.json
    PYTHONPATH=src .venv/bin/python benchmarks/bench_startup.py --quick    # 1 pair: it runs
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

VIDEO = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "media" / "videos" / "thumbs_up.mp4"

#: What the ratios must stay under (wigwag / bare loop, medians of interleaved pairs).
#: Frames of the "whole" run in --quick mode.
QUICK_FRAMES = 20
GOALS = {"run_wall": 1.10, "run_peak_rss": 1.15, "first_frame_cpu": 1.30}

#: The loop wigwag wraps, as a user would write it: the options are wigwag's MediaPipe Pose
#: defaults (estimators/mediapipe_solutions.py), BGR to RGB as wigwag does, no drawing.
BARE_LOOP = """
import sys
import cv2
import mediapipe as mp

frames = int(sys.argv[2]) if len(sys.argv) > 2 else None
capture = cv2.VideoCapture(sys.argv[1])
seen = 0
with mp.solutions.pose.Pose(
    static_image_mode=False, model_complexity=1, min_detection_confidence=0.5, min_tracking_confidence=0.5
) as pose:
    while frames is None or seen < frames:
        ok, image = capture.read()
        if not ok:
            break
        pose.process(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
        seen += 1
capture.release()
"""


@dataclass(frozen=True)
class Usage:
    """One child process: wall seconds, CPU seconds (user + sys) and peak RSS in MiB."""

    wall: float
    cpu: float
    peak_mib: float


def measure(command: Sequence[str], env: dict[str, str] | None = None) -> Usage:
    """Run ``command`` to its end and return its own resource use; raises if it fails."""
    with tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err, env=env)
        # wait4 gives this child's rusage alone; RUSAGE_CHILDREN would give the maximum
        # RSS over every child so far.
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)
        if child.returncode != 0:
            err.seek(0)
            tail = err.read().decode(errors="replace")[-2000:]
            raise RuntimeError(f"{' '.join(command)} exited {child.returncode}:\n{tail}")
    # ru_maxrss is in KiB on Linux.
    return Usage(wall=wall, cpu=usage.ru_utime + usage.ru_stime, peak_mib=usage.ru_maxrss / 1024)


def wigwag(*args: str) -> list[str]:
    return [sys.executable, "-m", "wigwag", *args]


def bare(*args: str) -> list[str]:
    return [sys.executable, "-c", BARE_LOOP, *args]


def pairs(
    first: list[str], second: list[str], count: int, env: dict[str, str] | None
) -> list[tuple[Usage, Usage]]:
    """``count`` interleaved runs of both commands, alternating which goes first, after one
    untimed run of each (it compiles the bytecode and fills the file cache for both)."""
    measure(first, env)
    measure(second, env)
    runs = []
    for index in range(count):
        if index % 2 == 0:
            a = measure(first, env)
            b = measure(second, env)
        else:
            b = measure(second, env)
            a = measure(first, env)
        runs.append((a, b))
    return runs


def child_environment(bytecode_cache: Path | None) -> dict[str, str]:
    """The children's environment: this one, with bytecode cached under ``bytecode_cache``
    (None: as it is)."""
    env = dict(os.environ)
    if bytecode_cache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(bytecode_cache)
    return env


def _median_ratio(runs: list[tuple[Usage, Usage]], field: str) -> float:
    return statistics.median(getattr(a, field) / getattr(b, field) for a, b in runs)


def _medians(runs: list[tuple[Usage, Usage]], field: str) -> tuple[float, float]:
    return (
        statistics.median(getattr(a, field) for a, _ in runs),
        statistics.median(getattr(b, field) for _, b in runs),
    )


def bench(
    video: Path, count: int, *, bytecode_cache: Path | None, whole_frames: int | None = None
) -> dict[str, Any]:
    """The three measurements, as medians and median ratios of ``count`` pairs; the "whole"
    run stops after ``whole_frames`` frames when given (the quick mode's)."""
    env = child_environment(bytecode_cache)
    video_arg = str(video)
    limit = [] if whole_frames is None else ["--max-frames", str(whole_frames)]
    bare_limit = [] if whole_frames is None else [str(whole_frames)]
    whole = pairs(
        wigwag("run", "--source", video_arg, "--robot", "log", *limit),
        bare(video_arg, *bare_limit),
        count,
        env,
    )
    one_frame = wigwag("run", "--source", video_arg, "--robot", "log", "--max-frames", "1")
    first = pairs(one_frame, bare(video_arg, "1"), count, env)
    interpreter = [sys.executable, "-c", "pass"]
    helps = pairs(wigwag("--help"), interpreter, count, env)
    result: dict[str, Any] = {
        "video": video_arg,
        "pairs": count,
        "bytecode_cached": bytecode_cache is not None,
        "measures": {},
    }
    for name, runs, field, unit in (
        ("run_wall", whole, "wall", "s"),
        ("run_peak_rss", whole, "peak_mib", "MiB"),
        # CPU time is less sensitive than wall time to other programs' load.
        ("run_cpu", whole, "cpu", "s"),
        ("first_frame_cpu", first, "cpu", "s"),
        ("first_frame_wall", first, "wall", "s"),
        ("help_wall", helps, "wall", "s"),
    ):
        ours, theirs = _medians(runs, field)
        result["measures"][name] = {
            "wigwag": round(ours, 3),
            "baseline": round(theirs, 3),
            "ratio": round(_median_ratio(runs, field), 3),
            "goal": GOALS.get(name),
            "unit": unit,
        }
    return result


_LABELS = {
    "run_wall": ("whole run, wall", "bare loop"),
    "run_peak_rss": ("whole run, peak RSS", "bare loop"),
    "run_cpu": ("whole run, CPU", "bare loop"),
    "first_frame_cpu": ("--max-frames 1, CPU", "bare loop, 1 frame"),
    "first_frame_wall": ("--max-frames 1, wall", "bare loop, 1 frame"),
    "help_wall": ("wigwag --help, wall", "python -c pass"),
}


def missed(result: dict[str, Any]) -> list[str]:
    """The measures whose ratio is above its goal."""
    return [
        name
        for name, row in result["measures"].items()
        if row["goal"] is not None and row["ratio"] > row["goal"]
    ]


def print_table(result: dict[str, Any]) -> None:
    cached = "bytecode cached" if result["bytecode_cached"] else "bytecode as the environment has it"
    print(f"{result['video']}: medians of {result['pairs']} interleaved pairs of fresh processes ({cached})")
    print(f"{'measure':<24} {'wigwag':>10} {'baseline':>9} {'ratio':>6} {'goal':>6}  baseline is")
    for name, row in result["measures"].items():
        label, baseline = _LABELS[name]
        goal = "" if row["goal"] is None else f"{row['goal']:.2f}"
        verdict = "" if row["goal"] is None else ("  ok" if row["ratio"] <= row["goal"] else "  MISSED")
        unit = row["unit"]
        print(
            f"{label:<24} {row['wigwag']:>6.2f} {unit:<3}{row['baseline']:>6.2f} {unit:<3}"
            f"{row['ratio']:>6.2f} {goal:>6}  {baseline}{verdict}"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=5, help="interleaved pairs per measure (5-7)")
    parser.add_argument(
        "--quick", action="store_true", help=f"one pair, {QUICK_FRAMES} frames: checks that it runs, no goals"
    )
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument(
        "--no-bytecode-cache",
        action="store_true",
        help="run the children in this environment as it is (PYTHONDONTWRITEBYTECODE included)",
    )
    parser.add_argument("--video", type=Path, default=VIDEO, help="the video (default: thumbs_up.mp4)")
    args = parser.parse_args()
    if not args.video.is_file():
        print(f"skipped: {args.video} absent (the shared data folder beside the repository)")
        return 0
    count = 1 if args.quick else args.pairs
    if count < 1:
        parser.error("--pairs must be at least 1")
    with tempfile.TemporaryDirectory(prefix="wigwag-bench-pyc-") as cache:
        result = bench(
            args.video,
            count,
            bytecode_cache=None if args.no_bytecode_cache else Path(cache),
            whole_frames=QUICK_FRAMES if args.quick else None,
        )
    result["missed"] = [] if args.quick else missed(result)
    print_table(result)
    if result["missed"]:
        print("goals missed: " + ", ".join(result["missed"]))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return 1 if result["missed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
