"""Speed of the sequence recognizers on one sequence, as a live system calls them.

- HMM: the forward log-likelihood of one 60-frame sequence against the 6 class models of
  NATOPS (seed 004's discrete configuration) — target under 1 ms;
- DTW: 1-NN of one 51x24 NATOPS sequence against all 180 training templates — target
  under 10 ms.

Then the HMM forward pass alone (one resampled 60-frame sequence, 6 classes) in its
forms: compiled (numba, the default), the numpy reference (``WIGWAG_NO_JIT=1``), hmmlearn's
``score`` per class, and the bare compiled kernel; and the Gaussian HMM (diag and tied
covariances) compiled against hmmlearn's ``score``. Goal (issue 15): the forward pass as
the recognizer calls it within 2x of the bare kernel. The forms must agree (allclose).

Each figure is the median of 5 interleaved repeats of 20 calls (``--quick``: 3 repeats of
5 calls, and no target or goal checked, only that the forms agree). Exits 1 if a target
or goal fails (full mode) or the forms disagree, and 0 with "skipped" when the shared data
folder is absent.

    .venv/bin/python benchmarks/bench_sequences.py [--quick] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from wigwag import jit
from wigwag.learn.sequences import read_sequence_dataset
from wigwag.recognizers.sequence import create_sequence_recognizer
from wigwag.recognizers.sequence.base import split_sequences
from wigwag.recognizers.sequence.hmm import HMMSequenceClassifier
from wigwag.recognizers.sequence.hmm_forward import SCALED_FORWARD

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
NATOPS = DATA / "sequences" / "natops" / "NATOPS_TRAIN.ts"
TARGETS_MS = {"hmm": 1.0, "dtw": 10.0, "mlp": 1.0}
FORWARD_GOAL_RATIO = 2.0
console = Console(width=100)
REPEATS, CALLS = 5, 20


def interleaved_ms(runs: dict[str, Callable[[], object]]) -> dict[str, float]:
    """Median ms per call of each run, the runs taking turns so load hits all alike."""
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(REPEATS):
        for name, run in runs.items():
            started = time.perf_counter()
            for _ in range(CALLS):
                run()
            times[name].append((time.perf_counter() - started) / CALLS * 1e3)
    return {name: statistics.median(values) for name, values in times.items()}


def reference(call: Callable[[], Any]) -> Any:
    with jit.disabled():
        return call()


def forward_forms(model: HMMSequenceClassifier, sequence: np.ndarray) -> dict[str, Any]:
    """The discrete forward pass of one sequence in every form, timed; and whether they agree."""
    symbols = model._observations([sequence])[0].ravel()
    model.warm_up()
    start, transmat, emission = model._stacked or (None, None, None)
    ms = interleaved_ms(
        {
            "compiled": lambda: model._discrete_forward(symbols),
            "numpy": lambda: reference(lambda: model._discrete_forward(symbols)),
            "hmmlearn": lambda: [m.score(symbols[:, None]) for m in model.models_],
            "kernel": lambda: SCALED_FORWARD.compiled(start, transmat, emission, symbols),
        }
    )
    compiled = model._discrete_forward(symbols)
    agree = np.allclose(
        compiled, reference(lambda: model._discrete_forward(symbols)), rtol=1e-10
    ) and np.allclose(compiled, [m.score(symbols[:, None]) for m in model.models_], rtol=1e-9)
    return {
        "frames": len(symbols),
        "ms": ms,
        "over_kernel": ms["compiled"] / ms["kernel"],
        "agree": bool(agree),
    }


def gaussian_forms(data: Any, covariance_type: str) -> dict[str, Any]:
    model = create_sequence_recognizer(
        "hmm", emission="gaussian", covariance_type=covariance_type, center=True
    )
    model.fit(data.X, data.labels.tolist(), data.lengths.tolist())
    model.warm_up()
    one = data.subset([0])
    lengths = one.lengths.tolist()
    ms = interleaved_ms(
        {
            "compiled": lambda: model.log_likelihood(one.X, lengths),
            "hmmlearn": lambda: reference(lambda: model.log_likelihood(one.X, lengths)),
        }
    )
    sequences = split_sequences(data.X, data.lengths.tolist())[:20]
    compiled = model._log_likelihood(sequences)
    agree = np.allclose(compiled, reference(lambda: model._log_likelihood(sequences)), rtol=1e-10, atol=1e-8)
    return {"ms": ms, "speed_up": ms["hmmlearn"] / ms["compiled"], "agree": bool(agree)}


def main() -> int:
    global REPEATS, CALLS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 repeats of 5 calls; no target checked")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    args = parser.parse_args()
    if not NATOPS.exists():
        print(f"skipped: {NATOPS} absent (the shared data folder sits beside the repository)")
        return 0
    if args.quick:
        REPEATS, CALLS = 3, 5
    data = read_sequence_dataset(NATOPS)
    one = data.subset([0])
    results: dict[str, Any] = {}
    hmm_model: Any = None
    for name, options in (("hmm", {"emission": "discrete"}), ("dtw", {}), ("mlp", {})):
        model = create_sequence_recognizer(name, **options)
        model.fit(data.X, data.labels.tolist(), data.lengths.tolist())
        jit.warm_up(model)
        hmm_model = model if name == "hmm" else hmm_model
        results[name] = interleaved_ms({name: lambda m=model: m.predict_proba(one.X, one.lengths.tolist())})[
            name
        ]
    table = Table(title="one NATOPS sequence (51 frames x 24 channels), ms per call, median")
    for column in ("recognizer", "ms", "target"):
        table.add_column(column, justify="left" if column == "recognizer" else "right")
    labels = {"hmm": "HMM, 6 class models (resampled to 60 frames)", "dtw": "1-NN DTW, 180 templates",
              "mlp": "history MLP"}  # fmt: skip
    ok = True
    for name in TARGETS_MS:
        ms = results[name]
        passed = ms < TARGETS_MS[name]
        ok &= passed or args.quick
        table.add_row(labels[name], f"{ms:.3f}", f"< {TARGETS_MS[name]:g} {'PASS' if passed else 'FAIL'}")
    console.print(table)

    forward = forward_forms(hmm_model, data.sequences()[0])
    results["hmm_forward"] = forward
    gaussian = {cov: gaussian_forms(data, cov) for cov in ("diag", "tied")}
    results["gaussian_hmm"] = gaussian
    table = Table(title=f"HMM forward pass, one sequence, 6 classes, ms per call (median of {REPEATS})")
    table.add_column("form")
    table.add_column("ms", justify="right")
    table.add_column("vs compiled", justify="right")
    fms = forward["ms"]
    for form, label in (
        ("compiled", f"discrete, compiled (T = {forward['frames']})"),
        ("kernel", "discrete, the bare compiled kernel"),
        ("numpy", "discrete, numpy reference (WIGWAG_NO_JIT=1)"),
        ("hmmlearn", "discrete, hmmlearn score per class"),
    ):
        table.add_row(label, f"{fms[form]:.4f}", f"{fms[form] / fms['compiled']:.2f}")
    for cov, g in gaussian.items():
        table.add_row(f"gaussian {cov}, log_likelihood compiled", f"{g['ms']['compiled']:.3f}", "1.00")
        table.add_row(f"gaussian {cov}, hmmlearn score", f"{g['ms']['hmmlearn']:.3f}", f"{g['speed_up']:.2f}")
    console.print(table)
    agree = forward["agree"] and all(g["agree"] for g in gaussian.values())
    console.print(f"compiled, numpy and hmmlearn agree: {'PASS' if agree else 'FAIL'}", highlight=False)
    ok &= agree
    if not args.quick:
        met = forward["over_kernel"] <= FORWARD_GOAL_RATIO
        console.print(
            f"goal: forward within {FORWARD_GOAL_RATIO:g}x of the bare kernel "
            f"({forward['over_kernel']:.2f}x): {'PASS' if met else 'FAIL'}",
            highlight=False,
        )
        ok &= met
    if args.json:
        args.json.write_text(json.dumps(results, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
