"""Seed 003's exploration by pointing, on every shipped unknown world, with a scripted
operator: how much of the floor becomes known, in what simulated time, over what distance,
after how many pointing requests, and what it costs in wall time and A* planning.

Reproduce the summary and the picture (from the project root)::

    .venv/bin/python benchmarks/explore_world.py --out docs/explore.png --gif docs/explore.gif

The operator points, in the robot frame as the robot stands each time it asks, along the
script ``left, ahead, right, ahead`` repeated (``--script`` changes it); each world runs
until no frontier is left or ``--max-time`` simulated seconds. The JSON summary goes to
stdout (and to ``--json``). ``docs/explore.png`` shows, per world, the final map (known
free white, known walls black, still unknown grey), the robot's path, every pointing
(the operator where its ray starts, the ray, the pointed target on it and a dotted line on
to the goal it chose, numbered; a dashed ray for a pointing that chose none), and a second
panel of coverage over simulated time. ``--gif`` writes an animation of the first world.

A* planning time is measured here, by wrapping the simulator's ``plan_path`` with a
timer; the session itself reads no clock.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from scipy import ndimage

import wigwag.robots.sim as sim_module
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN
from wigwag.robots.sim import SimRobot
from wigwag.robots.sim_render import write_frames
from wigwag.robots.world import World
from wigwag.scenarios.explore import run_exploration
from wigwag.scenarios.explore_map import reachable_free
from wigwag.scenarios.explore_records import ExplorationResult, SessionFrame
from wigwag.scenarios.explore_render import draw_pointings, pointing_marks

ROOT = Path(__file__).resolve().parents[1]
WORLDS = ("explore_rooms", "explore_office")
SCRIPT = ("left", "ahead", "right", "ahead")

# Map colours (RGB): known free, known wall, unknown floor, unknown wall, outside the building.
COLOURS = {
    "free": (1.0, 1.0, 1.0),
    "wall": (0.1, 0.1, 0.1),
    "unknown": (0.72, 0.72, 0.72),
    "hidden wall": (0.55, 0.55, 0.55),
    "outside": (0.93, 0.88, 0.76),
}


class PlanTimer:
    """Wraps ``wigwag.robots.sim.plan_path`` while active and records each call's wall time."""

    def __init__(self) -> None:
        self.seconds: list[float] = []
        self._original: Callable[..., Any] | None = None

    def __enter__(self) -> PlanTimer:
        # The simulator calls plan_path through its own module's name, so that is the one to wrap.
        original: Callable[..., Any] = getattr(sim_module, "plan_path")  # noqa: B009
        self._original = original

        def timed(*args: Any, **kwargs: Any) -> Any:
            begin = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.seconds.append(time.perf_counter() - begin)

        setattr(sim_module, "plan_path", timed)  # noqa: B010
        return self

    def __exit__(self, *exc: object) -> None:
        assert self._original is not None
        setattr(sim_module, "plan_path", self._original)  # noqa: B010


def run_world(
    name: str, script: Sequence[str], *, max_time: float, frames: list[np.ndarray] | None, frame_every: float
) -> tuple[SimRobot, ExplorationResult, dict[str, Any]]:
    robot = SimRobot(world=name)
    next_frame = [0.0]

    def on_frame(frame: SessionFrame) -> None:
        if frames is not None and frame.t >= next_frame[0] - 1e-9:
            frames.append(frame.robot.map_image(360))
            next_frame[0] = frame.t + frame_every

    with PlanTimer() as timer:
        begin = time.perf_counter()
        result = run_exploration(
            robot,
            itertools.cycle(script),
            max_time=max_time,
            on_frame=on_frame if frames is not None else None,
        )
        wall = time.perf_counter() - begin
    if frames is not None:
        frames.append(robot.map_image(360))
    kinds: dict[str, int] = {}
    for failure in result.failures:
        kinds[failure.kind] = kinds.get(failure.kind, 0) + 1
    reached = sum(goal.status == "succeeded" for goal in result.goals)
    t90 = result.time_to_coverage(0.9)
    summary = {
        "world": name,
        "script": list(script),
        "finished": result.finished,
        "reason": result.reason,
        "coverage_percent": round(100 * result.final_coverage, 2),
        "reachable_free_cells": result.reachable_cells,
        "simulated_time_s": round(result.duration, 2),
        "time_to_90_percent_s": None if t90 is None else round(t90, 2),
        "distance_m": round(result.distance, 2),
        "pointing_requests": result.pointing_requests,
        "goals": len(result.goals),
        "goals_reached": reached,
        "failures": kinds,
        "wall_time_s": round(wall, 3),
        "plans": len(timer.seconds),
        "astar_plan_median_ms": round(1000 * statistics.median(timer.seconds), 3) if timer.seconds else None,
        "astar_plan_max_ms": round(1000 * max(timer.seconds), 3) if timer.seconds else None,
    }
    return robot, result, summary


def map_rgb(world: World) -> np.ndarray:
    known, truth = world.known.data, world.grid.data
    rgb = np.ones((*known.shape, 3))
    classes = {
        "free": known == FREE,
        "wall": (known == OCCUPIED) & (truth == OCCUPIED),
        "unknown": (known == UNKNOWN) & (truth == FREE),
        "hidden wall": (known == UNKNOWN) & (truth == OCCUPIED),
        "outside": truth == UNKNOWN,
    }
    for name, mask in classes.items():
        rgb[mask] = COLOURS[name]
    return rgb


def draw_map(ax: Axes, robot: SimRobot, result: ExplorationResult, summary: dict[str, Any]) -> None:
    world = robot.world
    assert world is not None
    x0, x1, y0, y1 = world.extent
    ax.imshow(map_rgb(world), extent=(x0, x1, y0, y1), origin="lower", interpolation="nearest", zorder=0)
    path = np.array([(x, y) for _, x, y, _ in result.trajectory])
    ax.plot(path[:, 0], path[:, 1], color="tab:blue", lw=1.4, zorder=2)
    sx, sy, _ = world.start
    ax.plot(sx, sy, "o", color="tab:blue", mec="black", ms=9, zorder=5)
    pointing_legend = draw_pointings(ax, pointing_marks(result))
    for goal in result.goals:
        gx, gy = goal.goal
        colour = "tab:purple" if goal.status == "succeeded" else "tab:red"
        ax.annotate(
            str(goal.number),
            (gx, gy),
            ha="center",
            va="center",
            fontsize=7,
            fontweight="bold",
            color="white",
            bbox={"boxstyle": "circle,pad=0.25", "fc": colour, "ec": "black", "lw": 0.6},
            zorder=7,
        )
    sealed, count = ndimage.label((world.grid.data == FREE) & ~reachable_free(world))
    for label in range(1, count + 1):
        rows, cols = np.nonzero(sealed == label)
        cx, cy = world.grid.to_world(float(rows.mean()), float(cols.mean()))
        ax.annotate("sealed room:\nno way in", (cx, cy), ha="center", va="center", fontsize=7, color="0.25")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        f"{summary['world']}: {summary['coverage_percent']:.1f} % of the floor known after "
        f"{summary['simulated_time_s']:.0f} s, {summary['distance_m']:.0f} m, "
        f"{summary['pointing_requests']} pointing requests",
        fontsize=10,
    )
    handles = [
        Line2D([], [], color="tab:blue", lw=1.4, label="robot path"),
        Line2D([], [], marker="o", color="tab:blue", mec="black", ls="", label="start"),
        *pointing_legend,
        Line2D([], [], marker="o", color="tab:purple", ls="", label="goal n, reached"),
        Line2D([], [], marker="o", color="tab:red", ls="", label="goal n, failed"),
        Patch(fc=COLOURS["free"], ec="0.5", label="known free"),
        Patch(fc=COLOURS["wall"], label="known wall"),
        Patch(fc=COLOURS["unknown"], label="unknown floor"),
        Patch(fc=COLOURS["hidden wall"], label="unknown wall"),
        Patch(fc=COLOURS["outside"], label="unmapped (solid)"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.9)


def draw_coverage(ax: Axes, results: Sequence[ExplorationResult]) -> None:
    for result, colour in zip(results, ("tab:blue", "tab:orange", "tab:green", "tab:red"), strict=False):
        times = [t - result.start_time for t, _ in result.coverage]
        values = [100 * c for _, c in result.coverage]
        ax.plot(times, values, color=colour, lw=1.8, label=result.world)
        asked = [goal.t - result.start_time for goal in result.goals]
        ax.plot(asked, np.interp(asked, times, values), "|", color=colour, ms=9, mew=1.5)
    ax.axhline(90, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("simulated time [s]")
    ax.set_ylabel("reachable floor known [%]")
    ax.set_ylim(0, 102)
    ax.set_xlim(left=0)
    ax.grid(True, alpha=0.3)
    ax.set_title("coverage over time (ticks: goals sent)", fontsize=10)
    ax.legend(loc="lower right", fontsize=8)


def render(path: Path, runs: Sequence[tuple[SimRobot, ExplorationResult, dict[str, Any]]]) -> Path:
    heights = []
    for robot, _, _ in runs:
        assert robot.world is not None
        x0, x1, y0, y1 = robot.world.extent
        heights.append((y1 - y0) / (x1 - x0))
    fig = Figure(figsize=(12.5, 0.6 + sum(7.0 * h + 0.9 for h in heights) + 3.4), dpi=110)
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(len(runs) + 1, 1, height_ratios=[*(7.0 * h + 0.9 for h in heights), 3.4])
    for i, (robot, result, summary) in enumerate(runs):
        draw_map(fig.add_subplot(grid[i]), robot, result, summary)
    draw_coverage(fig.add_subplot(grid[len(runs)]), [result for _, result, _ in runs])
    fig.suptitle(
        "Seed 003: exploring an unknown world from pointing directions "
        f"(scripted operator: {', '.join(runs[0][2]['script'])}, repeated)",
        fontsize=12,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--worlds", nargs="+", default=list(WORLDS), help="shipped world names or paths")
    parser.add_argument("--script", nargs="+", default=list(SCRIPT), help="pointing directions, repeated")
    parser.add_argument("--max-time", type=float, default=900.0, help="simulated seconds per world")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "explore.png", help="the picture")
    parser.add_argument("--gif", type=Path, default=None, help="an animation of the first world")
    parser.add_argument("--gif-every", type=float, default=2.0, help="simulated seconds between GIF frames")
    parser.add_argument("--json", type=Path, default=None, help="also write the summary here")
    args = parser.parse_args(argv)
    if not (math.isfinite(args.max_time) and args.max_time > 0):
        parser.error(f"--max-time must be a positive number of seconds, got {args.max_time}")

    runs = []
    frames: list[np.ndarray] = []
    for i, name in enumerate(args.worlds):
        wanted = frames if args.gif is not None and i == 0 else None
        runs.append(
            run_world(name, args.script, max_time=args.max_time, frames=wanted, frame_every=args.gif_every)
        )
    summary = {"runs": [run[2] for run in runs], "picture": str(render(args.out, runs))}
    if args.gif is not None:
        args.gif.parent.mkdir(parents=True, exist_ok=True)
        write_frames(frames, args.gif, fps=10.0)
        summary["gif"] = str(args.gif)
        summary["gif_bytes"] = args.gif.stat().st_size
    text = json.dumps(summary, indent=2)
    print(text)
    if args.json is not None:
        args.json.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
