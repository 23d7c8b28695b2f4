"""Speed of A* on a large occupancy grid: the compiled kernel against the Python reference.

The grid is the shipped warehouse world scaled to 960 x 1600 cells at 5 cm (a 48 x 80 m
hall: its solid cells resampled nearest-neighbour, then grown by the robot's 0.2 m radius
as the simulator does), planned from the charging dock (south-west) to waypoint E
(north-east). Both planners run in this process, interleaved, and each figure is the median
of the repeats. The paths must be identical, here and on random small grids.

Goal (full mode): the compiled A* on the 960 x 1600 grid within 150 ms (issue 15; the
Python planner took 1435 ms). ``--quick`` plans on a 240 x 400 version with 3 repeats: it
checks that everything runs and that the paths agree, not the goal. Exits 1 when the paths
differ, or (full mode only) when the goal is missed::

    .venv/bin/python benchmarks/bench_planner.py [--quick] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
from rich.console import Console
from rich.table import Table

from wigwag import jit
from wigwag.robots.navigation import Cell, astar, inflate, warm_up_planner
from wigwag.robots.world import load_world

GOAL_MS = 150.0
ROBOT_RADIUS = 0.2
console = Console()


def warehouse_grid(rows: int, cols: int) -> tuple[np.ndarray, Cell, Cell, float]:
    """The warehouse's blocked cells scaled to ``rows`` x ``cols``, the dock's and E's cells,
    and the scaled resolution (metres per cell)."""
    world = load_world("warehouse")
    solid = world.grid.data >= 100
    height, width = solid.shape
    index_r = np.arange(rows) * height // rows
    index_c = np.arange(cols) * width // cols
    scaled = solid[index_r[:, None], index_c[None, :]]
    resolution = world.grid.resolution * width / cols
    blocked = inflate(scaled, ROBOT_RADIUS, resolution)

    def cell(name: str) -> Cell:
        r, c = world.grid.to_cell(world.waypoints[name].x, world.waypoints[name].y)
        return (r * rows // height + rows // height // 2, c * cols // width + cols // width // 2)

    return blocked, cell("dock"), cell("E"), resolution


def random_grids_agree(count: int, seed: int = 0) -> int:
    """How many of ``count`` random small grids give different compiled and Python paths."""
    rng = np.random.default_rng(seed)
    differ = 0
    for _ in range(count):
        rows, cols = (int(n) for n in rng.integers(2, 60, 2))
        blocked = rng.random((rows, cols)) < rng.uniform(0.0, 0.45)
        start = (int(rng.integers(rows)), int(rng.integers(cols)))
        goal = (int(rng.integers(rows)), int(rng.integers(cols)))
        compiled = astar(blocked, start, goal)
        with jit.disabled():
            reference = astar(blocked, start, goal)
        differ += compiled != reference
    return differ


def interleaved_ms(runs: dict[str, Callable[[], object]], repeats: int) -> dict[str, float]:
    """Median wall time in ms of each run, the runs taking turns so load hits all alike;
    also its median CPU time (``<name>_cpu``), which other processes' load disturbs less."""
    times: dict[str, list[float]] = {name: [] for name in runs}
    cpu: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            started, started_cpu = time.perf_counter(), time.process_time()
            run()
            times[name].append((time.perf_counter() - started) * 1e3)
            cpu[name].append((time.process_time() - started_cpu) * 1e3)
    medians = {name: statistics.median(values) for name, values in times.items()}
    return medians | {f"{name}_cpu": statistics.median(values) for name, values in cpu.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small grid, 3 repeats; no goal check")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    rows, cols, repeats = (240, 400, 3) if args.quick else (960, 1600, 5)
    if not jit.ENABLED:
        console.print("WIGWAG_NO_JIT is set: nothing compiled to compare", highlight=False)
        return 1
    started = time.perf_counter()
    warm_up_planner()
    warm_s = time.perf_counter() - started
    blocked, start, goal, resolution = warehouse_grid(rows, cols)

    def reference() -> list[Cell] | None:
        with jit.disabled():
            return astar(blocked, start, goal)

    path = astar(blocked, start, goal)
    same = path is not None and path == reference()
    random_differ = random_grids_agree(50 if args.quick else 300)
    ms = interleaved_ms({"compiled": lambda: astar(blocked, start, goal), "python": reference}, repeats)
    results = {
        "grid": [rows, cols],
        "resolution_m": resolution,
        "path_cells": len(path or []),
        "compiled_ms": ms["compiled"],
        "python_ms": ms["python"],
        "compiled_cpu_ms": ms["compiled_cpu"],
        "python_cpu_ms": ms["python_cpu"],
        "speed_up": ms["python"] / ms["compiled"],
        "warm_up_s": warm_s,
        "same_path": same,
        "random_grids_differing": random_differ,
    }
    table = Table(title=f"A* on the warehouse scaled to {rows} x {cols} cells (median of {repeats})")
    table.add_column("")
    table.add_column("value", justify="right")
    table.add_row("path, cells", str(results["path_cells"]))
    table.add_row("compiled, ms", f"{ms['compiled']:.1f}")
    table.add_row("python (reference), ms", f"{ms['python']:.1f}")
    table.add_row("compiled, CPU ms", f"{ms['compiled_cpu']:.1f}")
    table.add_row("python (reference), CPU ms", f"{ms['python_cpu']:.1f}")
    table.add_row("python / compiled", f"{results['speed_up']:.1f}x")
    table.add_row("warm-up (compile or cache load), s", f"{warm_s:.2f}")
    table.add_row("same path as the reference", str(same))
    table.add_row("random grids with a different path", str(random_differ))
    console.print(table)
    ok = same and random_differ == 0
    if not args.quick:
        met = ms["compiled"] <= GOAL_MS
        console.print(f"goal: compiled <= {GOAL_MS:g} ms: {'PASS' if met else 'FAIL'}", highlight=False)
        ok &= met
    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            out.write(json.dumps(results, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
