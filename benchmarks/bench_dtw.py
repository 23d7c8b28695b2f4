"""1-NN DTW per live query: the one-window search (``NearestTemplates``: each class's
nearest template, pruned, on one thread), and the full row of the distance matrix on one
thread, on all cores, and as ``parallel="auto"`` chooses.

One 51x24 NATOPS sequence against all 180 training templates (what docs/dynamic.md quotes),
``DTWNearestNeighbor.predict_proba`` as a live system calls it (``one_window``; the matrix
rows with ``single_window_path`` off), the answers checked equal. Each figure is the median
over ``--repeats`` repeats of 20 calls, in milliseconds per query: wall time, and the CPU
time this process used (which shows OpenMP threads spinning when cores are busy). The
1-minute load average and the usable cores are printed alongside: on a loaded machine the
figures move with the load. Target: auto under 10 ms. Exits 1 if it fails and 0 with
"skipped" when the shared data folder is absent.

    .venv/bin/python benchmarks/bench_dtw.py [--repeats 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from wigwag.learn.sequences import read_sequence_dataset
from wigwag.recognizers.sequence import DTWNearestNeighbor

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
NATOPS = DATA / "sequences" / "natops" / "NATOPS_TRAIN.ts"
TARGET_MS = 10.0
CALLS = 20


def per_query_ms(model: DTWNearestNeighbor, X: Any, lengths: list[int], repeats: int) -> tuple[float, float]:
    walls, cpus = [], []
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(CALLS):
            model.predict_proba(X, lengths)
        walls.append((time.perf_counter() - wall) / CALLS * 1e3)
        cpus.append((time.process_time() - cpu) / CALLS * 1e3)
    return statistics.median(walls), statistics.median(cpus)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="repeats of 20 calls per choice")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--quick", action="store_true", help="one repeat of each choice; no target")
    args = parser.parse_args()
    if args.quick:
        args.repeats = 1
    if not NATOPS.exists():
        print(f"skipped: {NATOPS} absent (the shared data folder sits beside the repository)")
        return 0
    data = read_sequence_dataset(NATOPS)
    one = data.subset([0])
    lengths = one.lengths.tolist()
    serial = DTWNearestNeighbor(parallel="serial").fit(data.X, data.labels.tolist(), data.lengths.tolist())
    results: dict[str, Any] = {
        "templates": len(serial.templates_),
        "usable_cores": len(os.sched_getaffinity(0)),
        "load_1min_before": round(os.getloadavg()[0], 2),
    }
    fast = serial.predict_proba(one.X, lengths)
    serial.single_window_path = False
    if not (serial.predict_proba(one.X, lengths) == fast).all():
        print("the one-window search and the distance matrix disagree")
        return 1
    for choice in ("one_window", "serial", "parallel", "auto", "one_window", "serial"):
        # The parallel option only changes how the matrix is computed; the search is serial.
        serial.single_window_path = choice == "one_window"
        serial.parallel = "serial" if choice == "one_window" else choice
        wall, cpu = per_query_ms(serial, one.X, lengths, args.repeats)
        key = choice if choice not in results else f"{choice}_again"
        results[key] = {"wall_ms": round(wall, 3), "cpu_ms": round(cpu, 3)}
    results["load_1min_after"] = round(os.getloadavg()[0], 2)
    results["parallel_over_serial"] = round(results["parallel"]["wall_ms"] / results["serial"]["wall_ms"], 2)
    results["one_window_over_serial_cpu"] = round(
        results["one_window"]["cpu_ms"] / results["serial"]["cpu_ms"], 2
    )
    results["auto_ok"] = results["auto"]["wall_ms"] < TARGET_MS
    text = json.dumps(results, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0 if args.quick or results["auto_ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
