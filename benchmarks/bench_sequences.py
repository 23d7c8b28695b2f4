"""Speed of the sequence recognizers on one sequence, as a live system calls them.

- HMM: the forward log-likelihood of one 60-frame sequence against the 6 class models of
  NATOPS (seed 004's discrete configuration) — target under 1 ms;
- DTW: 1-NN of one 51x24 NATOPS sequence against all 180 training templates — target
  under 10 ms.

Each figure is the median of 5 repeats of 20 calls. Exits 1 if a target fails and 0 with
"skipped" when the shared data folder is absent.

    .venv/bin/python benchmarks/bench_sequences.py [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import timeit
from collections.abc import Callable
from pathlib import Path

from rich.console import Console
from rich.table import Table

from wigwag.learn.sequences import read_sequence_dataset
from wigwag.recognizers.sequence import create_sequence_recognizer

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
NATOPS = DATA / "sequences" / "natops" / "NATOPS_TRAIN.ts"
TARGETS_MS = {"hmm": 1.0, "dtw": 10.0, "mlp": 1.0}
console = Console()


def per_call_ms(call: Callable[[], object], calls: int = 20) -> float:
    return statistics.median(timeit.repeat(call, number=calls, repeat=5)) / calls * 1e3


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    if not NATOPS.exists():
        print(f"skipped: {NATOPS} absent (the shared data folder sits beside the repository)")
        return 0
    data = read_sequence_dataset(NATOPS)
    one = data.subset([0])
    results: dict[str, float] = {}
    for name, options in (("hmm", {"emission": "discrete"}), ("dtw", {}), ("mlp", {})):
        model = create_sequence_recognizer(name, **options)
        model.fit(data.X, data.labels.tolist(), data.lengths.tolist())
        results[name] = per_call_ms(lambda m=model: m.predict_proba(one.X, one.lengths.tolist()))
    table = Table(title="one NATOPS sequence (51 frames x 24 channels), ms per call, median")
    for column in ("recognizer", "ms", "target"):
        table.add_column(column, justify="left" if column == "recognizer" else "right")
    labels = {"hmm": "HMM, 6 class models (resampled to 60 frames)", "dtw": "1-NN DTW, 180 templates",
              "mlp": "history MLP"}  # fmt: skip
    ok = True
    for name, ms in results.items():
        passed = ms < TARGETS_MS[name]
        ok &= passed
        table.add_row(labels[name], f"{ms:.3f}", f"< {TARGETS_MS[name]:g} {'PASS' if passed else 'FAIL'}")
    console.print(table)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
