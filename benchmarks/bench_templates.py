"""Throughput of the vectorised angle-template classifier against seed 000's Figure 20 loop.

Angles come from every row of the BODY_25 pose dataset (pose-classification-kit). Both
classifiers run in this process on the same rows, once with seed 000's own gestures.yaml
and once with the shipped marshalling set; each timing is the median of 5 repeats. Exits 1
if the two disagree on any row whose four angles are all known; exits 0 with "skipped"
when the shared data folder is absent.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import timeit
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from wigwag.app import load_gestures
from wigwag.features.arm_angles import ARM_ANGLE_NAMES, ARM_JOINT_NAMES, arm_angles_from_joints
from wigwag.recognizers import AngleTemplates, angle_row, literal_figure20_classify
from wigwag.skeletons import joints
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.types import NOTHING

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
POSES_CSV = DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
SEED_GESTURES = DATA / "body_poses" / "openpose_gesture_control" / "gestures.yaml"
REPEATS = 5

console = Console()


def load_angles(path: Path) -> np.ndarray:
    """Arm angles (N, 4) of every row of the dataset."""
    data = read_body_pose_csv(path)
    return arm_angles_from_joints(joints(data.layout, data.points, ARM_JOINT_NAMES))


def median_seconds(run: Callable[[], object]) -> float:
    return statistics.median(timeit.repeat(run, number=1, repeat=REPEATS))


def bench(templates: AngleTemplates, angles: np.ndarray) -> dict[str, Any]:
    names, values, errors = templates.names, templates.angles.tolist(), templates.errors.tolist()
    rows = angles.tolist()

    def literal() -> list[str]:
        return [literal_figure20_classify(names, values, errors, row) for row in rows]

    batch_s = median_seconds(lambda: templates.predict(angles))
    literal_s = median_seconds(literal)
    complete = ~np.isnan(angles).any(axis=1)
    vectorised = templates.predict(angles)[complete]
    reference = np.array(literal(), dtype=object)[complete]

    named = dict(zip(ARM_ANGLE_NAMES, angles[complete][0].tolist(), strict=True))
    calls = 5_000
    single = timeit.Timer(lambda: templates.predict(angle_row(named))[0]).repeat(repeat=REPEATS, number=calls)
    return {
        "templates": len(names),
        "rows": len(angles),
        "batch_per_s": len(angles) / batch_s,
        "literal_per_s": len(angles) / literal_s,
        "speed_up": literal_s / batch_s,
        "complete_rows": int(complete.sum()),
        "agree": int((vectorised == reference).sum()),
        "matched_a_gesture": int((reference != NOTHING).sum()),
        "classify_ns": statistics.median(single) / calls * 1e9,
        "literal_ns": literal_s / len(angles) * 1e9,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=None, help="Write every figure to this file.")
    args = parser.parse_args()
    missing = [str(p) for p in (POSES_CSV, SEED_GESTURES) if not p.exists()]
    if missing:
        console.print(f"skipped: {', '.join(missing)} absent", highlight=False)
        return 0

    angles = load_angles(POSES_CSV)
    sets = {
        "seed 000 gestures.yaml": AngleTemplates.load(SEED_GESTURES),
        "marshalling": load_gestures("marshalling"),
    }
    results = {name: bench(templates, angles) for name, templates in sets.items()}

    table = Table(title=f"angle templates on {len(angles)} BODY_25 rows (median of {REPEATS})")
    table.add_column("")
    for name in results:
        table.add_column(name, justify="right")
    rows = {
        "templates": lambda r: str(r["templates"]),
        "predict, classifications/s": lambda r: f"{r['batch_per_s']:,.0f}",
        "Figure 20 loop, classifications/s": lambda r: f"{r['literal_per_s']:,.0f}",
        "speed-up": lambda r: f"{r['speed_up']:.1f}x",
        "Figure 20 loop, ns per row": lambda r: f"{r['literal_ns']:,.0f}",
        "predict(angle_row({...})), ns per call": lambda r: f"{r['classify_ns']:,.0f}",
        "rows with all 4 angles": lambda r: str(r["complete_rows"]),
        "  of which a gesture (not nothing)": lambda r: str(r["matched_a_gesture"]),
        "  agreement": lambda r: f"{r['agree']} / {r['complete_rows']}",
    }
    for label, cell in rows.items():
        table.add_row(label, *(cell(r) for r in results.values()))
    console.print(table)
    disagree = {name: r["complete_rows"] - r["agree"] for name, r in results.items()}
    verdict = "PASS" if not any(disagree.values()) else f"FAIL {disagree}"
    console.print(f"vectorised and Figure 20 loop agree on every complete row: {verdict}", highlight=False)
    if args.json is not None:
        args.json.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return 1 if any(disagree.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
