"""How long importing wigwag's packages takes, each in a fresh interpreter.

Prints, for ``wigwag.robots``, ``wigwag.control`` and ``wigwag.cli``, the median of five
runs of ``python -c "import <module>"`` (wall time, interpreter start included) and the
time of the import alone as the interpreter measures it. The goal is ``wigwag.robots``
under 0.3 s: a robot back end must not pay for matplotlib or MediaPipe::

    .venv/bin/python benchmarks/bench_imports.py
    .venv/bin/python benchmarks/bench_imports.py --runs 9 wigwag.robots
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

MODULES = ("wigwag.robots", "wigwag.control", "wigwag.cli")
# Measured inside the child, so interpreter start-up is left out of the second column.
_TIMED = "import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"


def import_times(module: str, runs: int) -> tuple[list[float], list[float]]:
    """Wall times of ``runs`` fresh ``import module`` processes, and the import times they report."""
    walls, inner = [], []
    for _ in range(runs):
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _TIMED.format(module=module)], check=True, capture_output=True, text=True
        )
        walls.append(time.perf_counter() - start)
        inner.append(float(done.stdout.split()[-1]))
    return walls, inner


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", default=list(MODULES), help="modules to import")
    parser.add_argument("--runs", type=int, default=5, help="fresh processes per module")
    args = parser.parse_args()
    print(f"{'module':<18} {'wall p50 [s]':>12} {'import p50 [s]':>15}  ({args.runs} runs)")
    for module in args.modules:
        walls, inner = import_times(module, args.runs)
        print(f"{module:<18} {statistics.median(walls):>12.3f} {statistics.median(inner):>15.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
