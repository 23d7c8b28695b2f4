"""Fuzz every kind of input wigwag reads, with thousands of cases per kind.

Runs the suite's fuzz tests (``tests/**/test_fuzz_*.py``: every config kind, OpenPose frames,
model files, bags, datasets, GIFs) with ``WIGWAG_FUZZ_CASES`` cases per kind instead of
CI's 200. Each case is a damaged copy of a valid input, which must be accepted or refused
with a ``WigwagError`` naming the file, within a few seconds (see ``tests/fuzzing.py``);
every reader also gets a FIFO, ``/dev/zero`` and a file one byte over its size limit,
which it must refuse unread (they count as "refused" below). Prints
the cases per input and how many were accepted and refused, and exits with pytest's code:
0 when no case ended in a traceback or a hang.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
console = Console()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000, help="Cases per input kind (CI: 200).")
    parser.add_argument("-k", dest="select", help="Only the fuzz tests matching this pytest -k expression.")
    parser.add_argument("--json", type=Path, help="Write the outcomes here.")
    args = parser.parse_args(argv)
    tests = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").rglob("test_fuzz_*.py"))
    with tempfile.TemporaryDirectory() as scratch:
        report = Path(scratch) / "outcomes.jsonl"
        env = {**os.environ, "WIGWAG_FUZZ_CASES": str(args.cases), "WIGWAG_FUZZ_REPORT": str(report)}
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *tests]
        if args.select:
            command += ["-k", args.select]
        started = time.perf_counter()
        code = subprocess.call(command, cwd=ROOT, env=env)
        seconds = time.perf_counter() - started
        lines = report.read_text(encoding="utf-8").splitlines() if report.exists() else []
    totals: dict[str, dict[str, int]] = defaultdict(lambda: {"accepted": 0, "refused": 0})
    for line in lines:
        entry = json.loads(line)
        kind = entry["test"].removeprefix("test_fuzz_").removesuffix(".py")
        totals[f"{kind}: {entry['input']}"][entry["outcome"]] += 1
    table = Table(title=f"fuzzing: {args.cases} cases per kind, {seconds:.0f} s, pytest exit {code}")
    for column in ("kind: input", "cases", "accepted", "refused"):
        table.add_column(column, justify="left" if column.startswith("kind") else "right")
    for key, counts in sorted(totals.items()):
        table.add_row(key, str(sum(counts.values())), str(counts["accepted"]), str(counts["refused"]))
    cases = sum(sum(c.values()) for c in totals.values())
    table.add_row(
        "all", str(cases), *(str(sum(c[o] for c in totals.values())) for o in ("accepted", "refused"))
    )
    console.print(table)
    if args.json is not None:
        figures = {"cases_per_kind": args.cases, "pytest_exit": code, "seconds": round(seconds, 1)}
        args.json.write_text(json.dumps({**figures, "outcomes": totals}, indent=2) + "\n")
    return code


if __name__ == "__main__":
    sys.exit(main())
