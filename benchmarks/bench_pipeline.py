"""End-to-end cost of ``wigwag run``: per-stage latency, frame rate, CPU and peak memory.

Each case runs in a fresh child process (this script with ``--worker``) that builds the
pipeline exactly as ``wigwag run`` does (``open_source`` + ``build_pipeline``, robot sim,
gestures marshalling, no sinks) and reports its own ``getrusage(RUSAGE_SELF)`` at the end:
peak RSS and CPU time of the whole process, interpreter, MediaPipe's models and threads
included. (``RUSAGE_CHILDREN`` in the parent would give the maximum over all cases so far.)

``open_hand`` is the hands path: open_hand.mp4 through MediaPipe Hands and seed 002's finger
codes. A last case, ``bare_loop``, is the floor: cv2 reading thumbs_up.mp4 and MediaPipe Pose
on every frame, nothing of wigwag. Issue 15's goals: wigwag's thumbs_up run peaks at most
1.15x the bare loop's RSS, and every stage but the estimator (and the source) takes at
most 1 % of the estimator's p50, on the pose path and on the hands path. A live run never
loads numba (its per-frame templates, angles and finger codes are scalar Python); the
table says whether a case loaded it.

Exits 1 if a case peaks above the RSS limit or the ratio, or the street video (nobody
gestures) makes the robot move; ``--quick`` (20 frames a case) checks only the last.
Exits 0 with "skipped" when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from wigwag.app import build_pipeline
from wigwag.sources import open_source
from wigwag.sources.synthetic import SyntheticOperator

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
VIDEOS = DATA / "media" / "videos"
#: case name -> (source spec, estimator); "synthetic" is the scripted stick figure.
CASES = {
    "street": (str(VIDEOS / "street_multi_person.avi"), "pose"),
    "thumbs_up": (str(VIDEOS / "thumbs_up.mp4"), "pose"),
    "open_hand": (str(VIDEOS / "open_hand.mp4"), "hands"),
    "synthetic": ("synthetic", "passthrough"),
}
#: The hands path's gesture set (finger codes, seed 002), as in ``bench_hands_peer.py``.
HANDS = "seed002"
RSS_LIMIT_MB = 400.0
RSS_RATIO_GOAL = 1.15
SHARE_GOAL_PCT = 1.0
QUICK_FRAMES = 20
BARE = "bare_loop"

console = Console()


def bare_worker(frames: int | None) -> None:
    """cv2 + MediaPipe Pose on thumbs_up.mp4, nothing of wigwag: the RSS floor."""
    import cv2
    import mediapipe as mp

    capture = cv2.VideoCapture(CASES["thumbs_up"][0])
    pose = mp.solutions.pose.Pose(model_complexity=1)
    count = 0
    while frames is None or count < frames:
        ok, image = capture.read()
        if not ok:
            break
        pose.process(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
        count += 1
    pose.close()
    capture.release()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    print(
        json.dumps({"frames": count, "peak_rss_mb": usage.ru_maxrss / 1024, "numba": "numba" in sys.modules})
    )


def worker(case: str, frames: int | None) -> None:
    """Run one case in this process and print its figures as one JSON object."""
    if case == BARE:
        bare_worker(frames)
        return
    spec, estimator = CASES[case]
    with SyntheticOperator() if spec == "synthetic" else open_source(spec) as source:
        if estimator == "hands":
            pipeline = build_pipeline(source, hands=HANDS, robot="sim")
        else:
            pipeline = build_pipeline(source, gestures="marshalling", robot="sim", estimator=estimator)
        cpu, wall = time.process_time(), time.perf_counter()
        summary = pipeline.run(max_frames=frames)
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        pipeline.perception.estimator.close()
        fps = source.fps
    usage = resource.getrusage(resource.RUSAGE_SELF)
    result = summary.as_dict()
    result.update(
        run_cpu_s=cpu,
        run_wall_s=wall,
        media_fps=fps,
        media_s=summary.frames / (fps or 1.0),
        peak_rss_mb=usage.ru_maxrss / 1024,  # Linux reports KiB
        process_cpu_s=usage.ru_utime + usage.ru_stime,
        numba="numba" in sys.modules,
    )
    print(json.dumps(result))


def measure(case: str, frames: int | None) -> dict[str, Any]:
    command = [sys.executable, __file__, "--worker", case]
    if frames is not None:
        command += ["--frames", str(frames)]
    started = time.perf_counter()
    child = subprocess.run(command, capture_output=True, text=True, check=False)
    process_wall = time.perf_counter() - started
    if child.returncode != 0:
        raise SystemExit(f"case {case}: worker exited {child.returncode}\n{child.stderr}")
    result: dict[str, Any] = json.loads(child.stdout)
    if case == BARE:
        return result
    stages = result["stages_ms"]
    estimator = stages.get("estimator", {}).get("p50", 0.0)
    others = sum(v["p50"] for k, v in stages.items() if k not in ("estimator", "source"))
    result["non_estimator_ms"] = others
    result["non_estimator_pct"] = 100.0 * others / estimator if estimator else None
    cores = os.cpu_count() or 1
    cpu_pct = 100.0 * result["run_cpu_s"] / result["run_wall_s"]
    result.update(
        process_wall_s=process_wall,
        cpu_pct_one_core=cpu_pct,
        cpu_pct_all_cores=cpu_pct / cores,
        cores=cores,
        # Share of one core needed to keep up with the input at its own frame rate.
        realtime_load_pct=100.0 * result["run_cpu_s"] / result["media_s"],
        velocity_commands=result["commands"].get("velocity", 0),
    )
    return result


def _table(title: str, cases: list[str]) -> Table:
    table = Table(title=title)
    table.add_column("")
    for case in cases:
        table.add_column(case, justify="right")
    return table


def print_tables(results: dict[str, dict[str, Any]]) -> None:
    cases = list(results)
    cores = results[cases[0]]["cores"]
    rows = {
        "frames": lambda r: str(r["frames"]),
        "frames / s": lambda r: f"{r['fps']:.1f}",
        "input frame rate": lambda r: f"{r['media_fps']:.0f}",
        "CPU % of 1 core": lambda r: f"{r['cpu_pct_one_core']:.0f}",
        f"CPU % of {cores} cores": lambda r: f"{r['cpu_pct_all_cores']:.0f}",
        "real-time load % (1 core)": lambda r: f"{r['realtime_load_pct']:.0f}",
        "start-up s": lambda r: f"{r['process_wall_s'] - r['run_wall_s']:.2f}",
        "peak RSS MB": lambda r: f"{r['peak_rss_mb']:.0f}",
        "numba loaded": lambda r: str(r["numba"]),
        "stages but estimator, p50 ms": lambda r: f"{r['non_estimator_ms']:.3f}",
        "  % of the estimator p50": lambda r: (
            "-" if r["non_estimator_pct"] is None else f"{r['non_estimator_pct']:.2f}"
        ),
        "velocity commands": lambda r: str(r["velocity_commands"]),
        "commands": lambda r: ", ".join(f"{k} {v}" for k, v in sorted(r["commands"].items())),
    }
    overview = _table("wigwag run: marshalling gestures, sim robot", cases)
    for label, cell in rows.items():
        overview.add_row(label, *(cell(results[c]) for c in cases))
    console.print(overview)
    stages = _table("stage latency ms, p50 / p95", cases)
    for stage in dict.fromkeys(stage for r in results.values() for stage in r["stages_ms"]):
        cells = [results[c]["stages_ms"].get(stage) for c in cases]
        stages.add_row(stage, *(f"{s['p50']:.3f} / {s['p95']:.3f}" if s else "-" for s in cells))
    console.print(stages)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=None, help="Stop each run after N frames.")
    parser.add_argument("--json", type=Path, default=None, help="Write every figure to this file.")
    parser.add_argument(
        "--quick", action="store_true", help=f"{QUICK_FRAMES} frames a case; only the street video's check"
    )
    parser.add_argument("--worker", choices=[*CASES, BARE], help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.quick:
        args.frames = QUICK_FRAMES
    if args.worker:
        worker(args.worker, args.frames)
        return 0
    missing = [spec for spec, _ in CASES.values() if spec != "synthetic" and not Path(spec).exists()]
    if missing:
        console.print(f"skipped: {', '.join(missing)} absent", highlight=False)
        return 0

    results = {case: measure(case, args.frames) for case in CASES}
    bare = measure(BARE, args.frames)
    print_tables(results)
    ratio = results["thumbs_up"]["peak_rss_mb"] / bare["peak_rss_mb"]
    ratio_ok = ratio <= RSS_RATIO_GOAL
    console.print(
        f"peak RSS, thumbs_up: wigwag {results['thumbs_up']['peak_rss_mb']:.0f} MB, bare cv2 + MediaPipe "
        f"Pose loop {bare['peak_rss_mb']:.0f} MB: {ratio:.3f}x (goal <= {RSS_RATIO_GOAL}x: "
        f"{'PASS' if ratio_ok else 'FAIL'})",
        highlight=False,
    )
    # Against MediaPipe Pose only: the synthetic case's estimator passes keypoints through.
    shares = {
        c: results[c]["non_estimator_pct"]
        for c, (_, estimator) in CASES.items()
        if estimator in ("pose", "hands")
    }
    share_ok = all(v <= SHARE_GOAL_PCT for v in shares.values())
    console.print(
        "stages but the estimator, % of its p50: "
        + ", ".join(f"{c} {v:.2f}" for c, v in shares.items())
        + f" (goal <= {SHARE_GOAL_PCT:g} %: {'PASS' if share_ok else 'FAIL'})",
        highlight=False,
    )
    over = {case: r["peak_rss_mb"] for case, r in results.items() if r["peak_rss_mb"] > RSS_LIMIT_MB}
    street_moves = results["street"]["velocity_commands"]
    rss_verdict = "PASS" if not over else f"FAIL ({', '.join(over)})"
    console.print(f"peak RSS under {RSS_LIMIT_MB:.0f} MB: {rss_verdict}", highlight=False)
    moves_verdict = "PASS" if not street_moves else "FAIL"
    console.print(f"street video velocity commands: {street_moves} ({moves_verdict})", highlight=False)
    if args.json is not None:
        figures = {
            "rss_limit_mb": RSS_LIMIT_MB,
            "rss_pass": not over,
            "rss_ratio": ratio,
            "bare_loop": bare,
            "cases": results,
        }
        args.json.write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")
    if args.quick:
        console.print("quick run: the goals are not checked", highlight=False)
        return 1 if street_moves else 0
    return 1 if over or street_moves or not ratio_ok or not share_ok else 0


if __name__ == "__main__":
    sys.exit(main())
