"""The shipped models as a user meets them (issue 24): ``wigwag run`` by name, from a
folder with nothing but the installed package, on real photos and videos of people the
models never trained on.

    .venv/bin/python benchmarks/eval_shipped_models.py [--quick] [--json out.json] [--markdown out.md]

Each case runs ``wigwag run --source S <model flags> --robot log --log L`` in a fresh
temporary folder (no ``../shared`` beside it, ``WIGWAG_DATA`` unset: the model comes from
the package by name) and scores the log:

- a gesture case: of the frames where MediaPipe Hands found a hand, the share named as
  expected (``nothing`` expected for shapes the model does not have: then the rest are
  false accepts);
- a motion case: the robot must get no moving command (the street video, where nobody
  gestures at the robot; a hand held still, for the dynamic spotter).

The sources (``../shared/data/media``) are all unseen by every shipped model: none trains
on HaGRID's photos or the MediaPipe sample videos. ``--quick`` runs the first 20 frames of
each case. Exits 0 with "skipped" when the shared data is absent.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
MEDIA = DATA / "media"
WIGWAG = Path(sys.executable).with_name("wigwag")


@dataclass(frozen=True)
class Case:
    """One ``wigwag run`` of a shipped model on one source, and what it should say."""

    model: str
    flags: tuple[str, ...]
    source: str
    expected: str | None  # a gesture name, "nothing", or None: no moving command

    @property
    def label(self) -> str:
        return f"{self.model} on {self.source}"


def _hagrid(model: str, flags: tuple[str, ...], named: dict[str, str]) -> list[Case]:
    return [
        Case(model, flags, f"hagrid_photos/{kind}", named.get(kind, "nothing"))
        for kind in ("call", "four", "rock", "none")
    ]


CANNED = ("--hands", "canned")
OCP = ("--hands", "open_close_pointer")
CASES = [
    Case("canned", CANNED, "videos/thumbs_up.mp4", "thumb_up"),
    Case("canned", CANNED, "videos/open_hand.mp4", "open_palm"),
    *_hagrid("canned", CANNED, {"four": "four"}),
    Case("open_close_pointer", OCP, "videos/open_hand.mp4", "Open"),
    *_hagrid("open_close_pointer", OCP, {}),
    Case(
        "fingertip_paths",
        (*OCP, "--dynamic", "fingertip_paths"),
        "videos/open_hand.mp4",
        None,
    ),
    Case("traffic", ("--gestures", "traffic"), "videos/street_multi_person.avi", None),
]


def run_case(case: Case, quick: bool) -> dict[str, Any]:
    """Run one case in a bare temporary folder and score its log."""
    source = MEDIA / case.source
    with tempfile.TemporaryDirectory(prefix="wigwag-user-") as folder:
        log = Path(folder) / "run.jsonl"
        command = [
            str(WIGWAG),
            "run",
            "--source",
            str(source),
            *case.flags,
            "--robot",
            "log",
            "--log",
            str(log),
        ]
        if source.is_dir():
            command += ["--fps", "1"]
        if quick:
            command += ["--max-frames", "20"]
        env = {
            key: value for key, value in os.environ.items() if key not in ("WIGWAG_DATA", "WIGWAG_NEGATIVES")
        }
        done = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            return {"case": case.label, "error": done.stderr.strip()[-800:], "exit": done.returncode}
        records = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    frames = [r for r in records if r.get("frame") is not None]
    said = [r["gestures"][0]["name"] if r["gestures"] else None for r in frames]
    with_hand = [name for name in said if name is not None]
    moving = [command for r in records for command in r.get("commands", []) if _moves(command)]
    result: dict[str, Any] = {
        "case": case.label,
        "model": case.model,
        "source": case.source,
        "expected": case.expected or "no motion",
        "frames": len(frames),
        "frames_with_hand": len(with_hand),
        "answers": dict(Counter(with_hand).most_common()),
        "moving_commands": len(moving),
    }
    if case.expected is not None:
        right = sum(name == case.expected for name in with_hand)
        result["named_right"] = round(right / len(with_hand), 3) if with_hand else None
    return result


def _moves(command: dict[str, Any]) -> bool:
    """A command that moves the robot: a velocity other than zero, a goal, a message."""
    if command.get("type") == "velocity":
        return bool(command.get("linear") or command.get("angular"))
    return command.get("type") not in ("stop", "cancel", None)


def markdown(results: list[dict[str, Any]]) -> str:
    lines = [
        "| model | source (unseen) | expected | frames with a hand | named as expected | answers "
        "| moving commands |",
        "|---|---|---|---:|---:|---|---:|",
    ]
    for r in results:
        if "error" in r:
            lines.append(f"| {r['case']} | error | | | | {r['error'][:80]} | |")
            continue
        answers = ", ".join(f"{name} {count}" for name, count in r["answers"].items()) or "—"
        right = r.get("named_right")
        shown = "—" if right is None else f"{right:.3f}"
        lines.append(
            f"| `{r['model']}` | `{r['source']}` | {r['expected']} | {r['frames_with_hand']} / {r['frames']} "
            f"| {shown} | {answers} | {r['moving_commands']} |"
        )
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="20 frames a case: does it run?")
    parser.add_argument("--json", type=Path, help="write every figure here")
    parser.add_argument("--markdown", type=Path, help="write the table here")
    parser.add_argument("--only", nargs="*", default=None, help="models to run (default: all)")
    args = parser.parse_args()
    if not MEDIA.is_dir():
        print(f"skipped: {MEDIA} absent")
        return 0
    cases = [c for c in CASES if args.only is None or c.model in args.only]
    results = []
    for case in cases:
        result = run_case(case, args.quick)
        results.append(result)
        print(json.dumps(result), flush=True)
    table = markdown(results)
    print(table)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1), encoding="utf-8")
    if args.markdown:
        args.markdown.write_text(table, encoding="utf-8")
    return 1 if any("error" in r for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
