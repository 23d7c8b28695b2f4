"""Speed of the angle-template rule: compiled (numba), numpy reference, and seed 000's loop.

Three measurements, each the median of interleaved repeats (the forms take turns, so load
from other processes hits them alike):

- real rows: every row of the BODY_25 pose dataset (pose-classification-kit) through
  seed 000's own gestures.yaml and the shipped marshalling set: ``predict`` (compiled),
  the numpy reference and the literal Figure 20 loop, which must all agree on every row
  whose four angles are known (compiled and numpy on every row, scores bit for bit);
- one frame: ``decision`` of one (1, 4) row, as the live recognizer calls it per frame,
  which takes the scalar Python path (no numba), against the compiled kernel called on
  that row and the numpy reference; then the crossover: the scalar path against the
  kernel call at 1 to 64 rows (``jit.BATCH_ROWS`` is where ``decision`` switches);
- many templates: random angles against 10, 100 and 1000 random templates; ``predict``
  against the bare compiled kernel (no names) and the numpy reference.

Goals (issue 15), checked in full mode only: one frame within 5 µs (scalar path), and ``predict`` within
2x of the bare kernel at 10 to 1000 templates. ``--quick`` uses fewer rows and 3 repeats
and checks only that the forms agree. Exits 1 on a disagreement or (full mode) a missed
goal; the real-row part is skipped when the shared data folder is absent::

    .venv/bin/python benchmarks/bench_templates.py [--quick] [--json out.json]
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
from wigwag.app import load_gestures
from wigwag.features.arm_angles import ARM_JOINT_NAMES, arm_angles_from_joints
from wigwag.recognizers import AngleTemplates, literal_figure20_classify
from wigwag.recognizers.angle_templates import _TEMPLATE_RULE
from wigwag.skeletons import joints
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.types import NOTHING

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
POSES_CSV = DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
SEED_GESTURES = DATA / "body_poses" / "openpose_gesture_control" / "gestures.yaml"
ONE_FRAME_GOAL_US = 5.0
BATCH_GOAL_RATIO = 2.0

console = Console(width=100)


def load_angles(path: Path) -> np.ndarray:
    """Arm angles (N, 4) of every row of the dataset."""
    data = read_body_pose_csv(path)
    return arm_angles_from_joints(joints(data.layout, data.points, ARM_JOINT_NAMES))


def interleaved(runs: dict[str, Callable[[], object]], repeats: int, number: int = 1) -> dict[str, float]:
    """Median seconds per call of each run over ``repeats`` turns of ``number`` calls."""
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            started = time.perf_counter()
            for _ in range(number):
                run()
            times[name].append((time.perf_counter() - started) / number)
    return {name: statistics.median(values) for name, values in times.items()}


def reference(templates: AngleTemplates, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    with jit.disabled():
        return templates.decision(angles)


def real_rows(templates: AngleTemplates, angles: np.ndarray, repeats: int) -> dict[str, Any]:
    names, values, errors = templates.names, templates.angles.tolist(), templates.errors.tolist()
    rows = angles.tolist()

    def literal() -> list[str]:
        return [literal_figure20_classify(names, values, errors, row) for row in rows]

    seconds = interleaved(
        {
            "compiled": lambda: templates.predict(angles),
            "numpy": lambda: reference(templates, angles),
            "literal": literal,
        },
        repeats,
    )
    compiled_names, compiled_scores = templates.decision(angles)
    numpy_names, numpy_scores = reference(templates, angles)
    complete = ~np.isnan(angles).any(axis=1)
    loop = np.array(literal(), dtype=object)
    return {
        "templates": len(names),
        "rows": len(angles),
        **{f"{name}_rows_per_s": len(angles) / s for name, s in seconds.items()},
        "compiled_vs_numpy": seconds["numpy"] / seconds["compiled"],
        "compiled_vs_literal": seconds["literal"] / seconds["compiled"],
        "complete_rows": int(complete.sum()),
        "literal_agrees": int((compiled_names[complete] == loop[complete]).sum()),
        "numpy_agrees": bool(
            (compiled_names == numpy_names).all() and np.array_equal(compiled_scores, numpy_scores)
        ),
        "matched_a_gesture": int((loop[complete] != NOTHING).sum()),
    }


def one_frame(templates: AngleTemplates, repeats: int, calls: int) -> dict[str, Any]:
    row = np.array([[85.0, 95.0, 270.0, 180.0]])
    seconds = interleaved(
        {
            "scalar": lambda: templates.decision(row),
            "kernel": lambda: _TEMPLATE_RULE.compiled(row, templates.angles, templates.errors),
            "numpy": lambda: templates._reference_decision(row),  # decision() of one row is scalar
        },
        repeats,
        calls,
    )
    rng = np.random.default_rng(0)
    crossover = {}
    for n in (1, 2, 8, 32, 64):
        rows = rng.uniform(0, 360, (n, 4))
        batch = interleaved(
            {
                "scalar": lambda rows=rows: templates._scalar_decision(rows.tolist()),
                "kernel": lambda rows=rows: templates._answers[
                    _TEMPLATE_RULE.compiled(rows, templates.angles, templates.errors)[0]
                ],
            },
            repeats,
            max(calls // n, 20),
        )
        crossover[n] = {f"{name}_us": s * 1e6 for name, s in batch.items()}
    return {
        **{f"{name}_us": s * 1e6 for name, s in seconds.items()},
        "agree": bool(
            templates.decision(row)[0].tolist() == templates._reference_decision(row)[0].tolist()
            and np.array_equal(templates.decision(row)[1], templates._reference_decision(row)[1])
        ),
        "crossover": crossover,
    }


def many_templates(count: int, rows: int, repeats: int) -> dict[str, Any]:
    rng = np.random.default_rng(count)
    errors = rng.choice([15.0, 30.0, 60.0, 360.0], (count, 4))
    errors[:, 0] = 45.0
    templates = AngleTemplates([f"g{i}" for i in range(count)], rng.uniform(0, 360, (count, 4)), errors)
    angles = rng.uniform(0, 360, (rows, 4))
    seconds = interleaved(
        {
            "predict": lambda: templates.predict(angles),
            "kernel": lambda: _TEMPLATE_RULE.compiled(angles, templates.angles, templates.errors),
            "numpy": lambda: reference(templates, angles),
        },
        repeats,
    )
    names, scores = templates.decision(angles)
    numpy_names, numpy_scores = reference(templates, angles)
    return {
        "templates": count,
        **{f"{name}_rows_per_s": rows / s for name, s in seconds.items()},
        "predict_over_kernel": seconds["predict"] / seconds["kernel"],
        "numpy_over_predict": seconds["numpy"] / seconds["predict"],
        "agree": bool((names == numpy_names).all() and np.array_equal(scores, numpy_scores)),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rows, 3 repeats; no goal check")
    parser.add_argument("--json", type=Path, default=None, help="Write every figure to this file.")
    args = parser.parse_args()
    if not jit.ENABLED:
        console.print("WIGWAG_NO_JIT is set: nothing compiled to compare", highlight=False)
        return 1
    repeats = 3 if args.quick else 7
    marshalling = load_gestures("marshalling")
    started = time.perf_counter()
    _TEMPLATE_RULE.compiled(np.zeros((1, 4)), marshalling.angles, marshalling.errors)  # load numba first
    results: dict[str, Any] = {"numba_load_s": time.perf_counter() - started}
    agree = True

    if POSES_CSV.exists() and SEED_GESTURES.exists():
        angles = load_angles(POSES_CSV)
        if args.quick:
            angles = angles[::10]
        sets = {"seed 000 gestures.yaml": AngleTemplates.load(SEED_GESTURES), "marshalling": marshalling}
        real = {name: real_rows(templates, angles, repeats) for name, templates in sets.items()}
        results["real_rows"] = real
        table = Table(title=f"angle templates on {len(angles)} BODY_25 rows (median of {repeats})")
        table.add_column("")
        for name in real:
            table.add_column(name, justify="right")
        cells = {
            "templates": lambda r: str(r["templates"]),
            "compiled predict, rows/s": lambda r: f"{r['compiled_rows_per_s']:,.0f}",
            "numpy reference, rows/s": lambda r: f"{r['numpy_rows_per_s']:,.0f}",
            "Figure 20 loop, rows/s": lambda r: f"{r['literal_rows_per_s']:,.0f}",
            "compiled vs numpy": lambda r: f"{r['compiled_vs_numpy']:.1f}x",
            "compiled vs Figure 20 loop": lambda r: f"{r['compiled_vs_literal']:.1f}x",
            "rows with all 4 angles": lambda r: str(r["complete_rows"]),
            "  of which a gesture (not nothing)": lambda r: str(r["matched_a_gesture"]),
            "  agreement with the loop": lambda r: f"{r['literal_agrees']} / {r['complete_rows']}",
            "compiled == numpy (names, scores)": lambda r: str(r["numpy_agrees"]),
        }
        for label, cell in cells.items():
            table.add_row(label, *(cell(r) for r in real.values()))
        console.print(table)
        agree &= all(r["literal_agrees"] == r["complete_rows"] and r["numpy_agrees"] for r in real.values())
    else:
        console.print(f"real rows skipped: {POSES_CSV} or {SEED_GESTURES} absent", highlight=False)

    frame = one_frame(marshalling, repeats, 500 if args.quick else 5000)
    results["one_frame"] = frame
    counts = (10, 100, 1000)
    many = [many_templates(count, 2000 if args.quick else 20000, repeats) for count in counts]
    results["many_templates"] = many
    table = Table(title=f"one frame and many templates (median of {repeats})")
    table.add_column("")
    table.add_column("one frame", justify="right")
    for count in counts:
        table.add_column(f"{count} templates", justify="right")
    table.add_row("decision (scalar Python), µs", f"{frame['scalar_us']:.2f}", "", "", "")
    table.add_row("compiled kernel on the row, µs", f"{frame['kernel_us']:.2f}", "", "", "")
    table.add_row("numpy reference, µs", f"{frame['numpy_us']:.1f}", "", "", "")
    table.add_row("predict, rows/s", "", *(f"{m['predict_rows_per_s']:,.0f}" for m in many))
    table.add_row("bare compiled kernel, rows/s", "", *(f"{m['kernel_rows_per_s']:,.0f}" for m in many))
    table.add_row("numpy reference, rows/s", "", *(f"{m['numpy_rows_per_s']:,.0f}" for m in many))
    table.add_row("predict time / kernel time", "", *(f"{m['predict_over_kernel']:.2f}" for m in many))
    table.add_row("numpy time / predict time", "", *(f"{m['numpy_over_predict']:.1f}x" for m in many))
    table.add_row("compiled == numpy", "", *(str(m["agree"]) for m in many))
    console.print(table)
    table = Table(
        title=f"marshalling, scalar path against the kernel call, by rows (BATCH_ROWS = {jit.BATCH_ROWS})"
    )
    for column in ("rows", "scalar, µs", "kernel call, µs", "scalar / kernel"):
        table.add_column(column, justify="right")
    for n, c in frame["crossover"].items():
        table.add_row(
            str(n), f"{c['scalar_us']:.1f}", f"{c['kernel_us']:.1f}", f"{c['scalar_us'] / c['kernel_us']:.1f}"
        )
    console.print(table)
    agree &= all(m["agree"] for m in many) and frame["agree"]
    console.print(
        f"scalar, compiled, numpy and Figure 20 loop agree: {'PASS' if agree else 'FAIL'}", highlight=False
    )
    ok = agree
    if not args.quick:
        goals = {
            f"one frame <= {ONE_FRAME_GOAL_US:g} µs (scalar path)": frame["scalar_us"] <= ONE_FRAME_GOAL_US,
            f"predict within {BATCH_GOAL_RATIO:g}x of the kernel": all(
                m["predict_over_kernel"] <= BATCH_GOAL_RATIO for m in many
            ),
        }
        for goal, met in goals.items():
            console.print(f"goal: {goal}: {'PASS' if met else 'FAIL'}", highlight=False)
        ok &= all(goals.values())
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
