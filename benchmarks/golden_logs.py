"""The golden logs: what wigwag decides on five fixed inputs, to show a refactor changed nothing.

Runs, each through the installed ``wigwag`` command in its own process:

- ``demo``: the embedded synthetic operator (``commands.jsonl``);
- ``thumbs_up``: ``run`` on the real thumbs_up.mp4 through MediaPipe Pose;
- ``body25``: ``run`` on real BODY_25 poses from the BodyPose CSV written as OpenPose JSON;
- ``warehouse_macro``: ``macro run docs/warehouse_run.txt --json`` in the simulator;
- ``split_dds``: ``launch`` (guard, estimator, recognizer, controller over DDS on loopback)
  on the synthetic operator written as OpenPose JSON.

Writes each log into ``--out`` and prints its SHA-256; with ``--compare DIR`` (an earlier
``--out``) says which logs differ and exits 1 if any does::

    .venv/bin/python benchmarks/golden_logs.py --out out/golden_before
    .venv/bin/python benchmarks/golden_logs.py --out out/golden_after --compare out/golden_before

The wall-clock fields of an event's ``latency`` object (``processing_ms``, ``ms``,
``onset.ms``: measured, so never the same twice) are compared and hashed as null; the rest
of every line byte for byte. ``--ignore KEY`` (repeatable) leaves a key of the JSON lines
out of the comparison: ``--ignore latency`` compares with logs written before the key was.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from wigwag.latency import without_wall_clock
from wigwag.skeletons import BODY25, convert
from wigwag.sources.datasets import read_body_pose_csv
from wigwag.sources.synthetic import ScriptStep, SyntheticOperator

REPO = Path(__file__).resolve().parent.parent
SHARED_DATA = REPO.parent / "shared" / "data"
VIDEO = SHARED_DATA / "media" / "videos" / "thumbs_up.mp4"
BODY_POSES = SHARED_DATA / "body_poses" / "body25_poses" / "BodyPose_Dataset.csv"
WIGWAG = Path(sys.executable).parent / "wigwag"
LOOPBACK_DDS = (
    '<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces>'
    "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto"
    "</ParticipantIndex><MaxAutoParticipantIndex>19</MaxAutoParticipantIndex><Peers>"
    '<Peer Address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
)


def write_openpose(folder: Path, people: list[np.ndarray | None]) -> Path:
    """One OpenPose ``--write_json`` file per frame: BODY_25 pixel points (NaN: undetected),
    or None for a frame with no person."""
    folder.mkdir(parents=True, exist_ok=True)
    for index, points in enumerate(people):
        persons = []
        if points is not None:
            # An undetected joint is OpenPose's zero with zero confidence.
            found = np.isfinite(points).all(axis=1)
            rows = np.column_stack([np.where(found[:, None], points, 0.0), found * 0.8])
            persons = [{"pose_keypoints_2d": [round(float(v), 3) for v in rows.ravel()]}]
        (folder / f"frame_{index:06d}_keypoints.json").write_text(json.dumps({"people": persons}))
    return folder


def body25_folder(out: Path) -> Path:
    data = read_body_pose_csv(BODY_POSES)
    script = ["Stand", "Traffic_AllStop", "Traffic_BackFrontStop", "Stand", "Traffic_AllStop", "Stand"]
    frames = [p * 250.0 + (640, 360) for label in script for p in data.points[data.labels == label][100:140]]
    return write_openpose(out / "body25_frames", list(frames))


def synthetic_folder(out: Path) -> Path:
    script = tuple(
        ScriptStep(pose, hold)
        for pose, hold in [("rest", 0.5), ("forward", 2.0), ("left", 1.5), ("stop", 0.8), ("rest", 0.5)]
    )
    operator = SyntheticOperator(script)
    people: list[np.ndarray | None] = []
    for frame in operator:
        skeletons = frame.skeletons or ()
        if not skeletons:
            people.append(None)
            continue
        body = convert(skeletons[0], BODY25)
        people.append(body.points[:, :2] * np.array([operator.width, operator.height]))
    return write_openpose(out / "synthetic_frames", people)


def wigwag(*args: str, stdout: Path | None = None) -> None:
    dds = os.environ.get("CYCLONEDDS_URI", LOOPBACK_DDS)
    env = {**os.environ, "CYCLONEDDS_URI": dds, "MPLBACKEND": "Agg"}
    with open(stdout or os.devnull, "w", encoding="utf-8") as sink:
        done = subprocess.run([str(WIGWAG), *args], stdout=sink, stderr=subprocess.PIPE, text=True, env=env)
    if done.returncode != 0:
        raise SystemExit(f"wigwag {' '.join(args)} failed ({done.returncode}):\n{done.stderr}")


def golden_logs(out: Path) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    logs: dict[str, Path] = {}
    wigwag("demo", "--out", str(out / "demo"))
    logs["demo"] = out / "demo" / "commands.jsonl"
    if VIDEO.exists():
        logs["thumbs_up"] = out / "thumbs_up.jsonl"
        wigwag("run", "--source", str(VIDEO), "--robot", "log", "--log", str(logs["thumbs_up"]))
    else:
        print(f"skipped thumbs_up: {VIDEO} not found")
    if BODY_POSES.exists():
        logs["body25"] = out / "body25.jsonl"
        folder = body25_folder(out)
        wigwag("run", "--source", str(folder), "--fps", "10", "--robot", "log", "--log", str(logs["body25"]))
    else:
        print(f"skipped body25: {BODY_POSES} not found")
    logs["warehouse_macro"] = out / "warehouse_macro.json"
    wigwag("macro", "run", str(REPO / "docs" / "warehouse_run.txt"), "--json", stdout=logs["warehouse_macro"])
    logs["split_dds"] = out / "split_dds.jsonl"
    folder = synthetic_folder(out)
    wigwag(
        "launch", "--source", str(folder), "--fps", "15", "--realtime", "--reliable",
        "--namespace", f"/golden_{os.getpid()}", "--robot-namespace", f"/golden_robot_{os.getpid()}",
        "--log", str(logs["split_dds"]),
    )  # fmt: skip
    return logs


def comparable(path: Path, ignore: tuple[str, ...] = ()) -> bytes:
    """A log's bytes as compared: JSON lines with the latency's wall-clock fields as null and
    the ``ignore`` keys left out, written back as wigwag writes them; other files as they are."""
    if path.suffix != ".jsonl":
        return path.read_bytes()
    lines = []
    for text in path.read_text(encoding="utf-8").splitlines():
        line = without_wall_clock(json.loads(text))
        lines.append(json.dumps({k: v for k, v in line.items() if k not in ignore}) + "\n")
    return "".join(lines).encode("utf-8")


def sha256(path: Path, ignore: tuple[str, ...] = ()) -> str:
    return hashlib.sha256(comparable(path, ignore)).hexdigest()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the logs")
    parser.add_argument("--compare", type=Path, help="an earlier --out to compare with")
    parser.add_argument(
        "--ignore", action="append", default=[], metavar="KEY", help="leave this key of the lines out"
    )
    args = parser.parse_args()
    ignore = tuple(args.ignore)
    logs = golden_logs(args.out)
    differ = []
    for name, path in logs.items():
        line = f"{name:16s} {sha256(path, ignore)}  {path.stat().st_size:8d} bytes"
        if args.compare is not None:
            before = args.compare / path.relative_to(args.out)
            same = before.exists() and comparable(before, ignore) == comparable(path, ignore)
            line += "  same" if same else "  DIFFERS"
            if not same:
                differ.append(name)
        print(line)
    if differ:
        print(f"differ from {args.compare}: {', '.join(differ)}")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
