"""The shipped models as a user meets them (issue 24): ``wigwag run`` by name, from a
folder with nothing but the installed package, on real photos and videos of people the
models never trained on.

    .venv/bin/python benchmarks/eval_shipped_models.py [--quick] [--json out.json] [--markdown out.md]
        [--hands-model lite]

Each case runs ``wigwag run --source S <model flags> --robot log --log L`` in a fresh
temporary folder (no ``../shared`` beside it, ``WIGWAG_DATA`` unset: the model comes from
the package by name) and scores the log:

- a hand model: each frame where MediaPipe Hands found a hand is scored against what the
  frame shows, labelled by eye in ``labels/shipped_media.yaml`` (a fist rising into a thumbs
  up, a hand opening, HaGRID's photos), in each model's names (:data:`ANSWERS`): a gesture
  frame is named right or not; a frame of a shape the model does not have is a false
  accept unless it answers ``nothing``;
- a motion case: the robot must get no moving command (the street video, where nobody
  gestures at the robot; a hand held out, for the dynamic spotter).

The sources (``../shared/data/media``) are all unseen by every shipped model: none trains
on HaGRID's photos or the MediaPipe sample videos. ``--quick`` runs the first 20 frames of
a few cases. Exits 0 with "skipped" when the shared data is absent.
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

import yaml

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
MEDIA = DATA / "media"
WIGWAG = Path(sys.executable).with_name("wigwag")


LABELS = Path(__file__).with_name("labels") / "shipped_media.yaml"

#: Each hand model's names for what the media show (labels/shipped_media.yaml, in the canned
#: set's names): a set of right answers; () for "nothing" (a shape it does not have); None
#: for "not scored" (a shape it may or may not take for one of its own).
ANSWERS: dict[str, dict[str, tuple[str, ...] | None]] = {
    "canned": {
        **{name: (name,) for name in ("closed_fist", "open_palm", "pointing_up", "thumb_up", "thumb_down")},
        "four": ("open_palm",),  # by design: four fingers answer open_palm (its card)
        "nothing": (),
    },
    "open_close_pointer": {
        "closed_fist": ("Close",),
        "open_palm": ("Open",),
        "pointing_up": ("Pointer",),
        "thumb_up": None,
        "thumb_down": None,
        "four": (),
        "nothing": (),
    },
    "hand27": {
        "closed_fist": ("Fight_Fist", "Power_Fist"),
        "open_palm": ("5", "Stop"),
        "pointing_up": ("1",),
        "thumb_up": ("Super",),
        "thumb_down": ("Dislike",),
        "four": ("4",),
        "nothing": None,  # call and rock are among its 27 (Phone, Shaka, Horns, Metal)
    },
}
HAND_SOURCES = (
    "videos/thumbs_up.mp4",
    "videos/open_hand.mp4",
    "hagrid_photos/call",
    "hagrid_photos/rock",
    "hagrid_photos/four",
    "hagrid_photos/none",
)


@dataclass(frozen=True)
class Case:
    """One ``wigwag run`` of a shipped model on one source; ``hands`` scores its answers
    against the labels, else the run must send no moving command."""

    model: str
    flags: tuple[str, ...]
    source: str
    hands: bool = True

    @property
    def label(self) -> str:
        return f"{self.model} on {self.source}"


CASES = [
    *(Case(model, ("--hands", model), source) for model in ANSWERS for source in HAND_SOURCES),
    Case(
        "fingertip_paths",
        ("--hands", "open_close_pointer", "--dynamic", "fingertip_paths"),
        "videos/open_hand.mp4",
        hands=False,
    ),
    Case("traffic", ("--gestures", "traffic"), "videos/street_multi_person.avi", hands=False),
]


def frame_labels(source: str, frames: int) -> list[str | None]:
    """The by-eye label of each frame of ``source`` (labels/shipped_media.yaml)."""
    spans = yaml.safe_load(LABELS.read_text(encoding="utf-8"))[source]
    labels: list[str | None] = [None] * frames
    for span in spans:
        for index in range(span["from"], min(frames, span.get("to", frames - 1) + 1)):
            labels[index] = span["label"]
    return labels


def run_case(case: Case, quick: bool, estimator: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run one case in a bare temporary folder, with ``estimator``'s flags, and score its log."""
    source = MEDIA / case.source
    with tempfile.TemporaryDirectory(prefix="wigwag-user-") as folder:
        log = Path(folder) / "run.jsonl"
        command = [str(WIGWAG), "run", "--source", str(source), *case.flags]
        command += [*estimator, "--robot", "log", "--log", str(log)]
        if source.is_dir():
            command += ["--fps", "1"]
        if quick:
            command += ["--max-frames", "20"]
        env = {key: value for key, value in os.environ.items() if key != "WIGWAG_DATA"}
        done = subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            return {"case": case.label, "error": done.stderr.strip()[-800:], "exit": done.returncode}
        records = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    frames = [r for r in records if r.get("frame") is not None]
    said = [r["gestures"][0]["name"] if r["gestures"] else None for r in frames]
    moving = [command for r in records for command in r.get("commands", []) if _moves(command)]
    result: dict[str, Any] = {
        "case": case.label,
        "model": case.model,
        "source": case.source,
        "frames": len(frames),
        "frames_with_hand": sum(name is not None for name in said),
        "answers": dict(Counter(name for name in said if name is not None).most_common()),
        "moving_commands": len(moving),
    }
    if case.hands:
        right = wrong = accepted = others = 0
        for name, label in zip(said, frame_labels(case.source, len(said)), strict=True):
            expected = None if label is None else ANSWERS[case.model][label]
            if name is None or expected is None:
                continue  # no hand found, or a frame not scored for this model
            if expected:
                right += name in expected
                wrong += name not in expected
            else:
                others += 1
                accepted += name != "nothing"
        result |= {
            "gesture_frames": right + wrong,
            "named_right": right,
            "other_frames": others,
            "accepted": accepted,
        }
    return result


def _moves(command: dict[str, Any]) -> bool:
    """A command that moves the robot: a velocity other than zero, a goal, a message."""
    if command.get("type") == "velocity":
        return bool(command.get("linear") or command.get("angular"))
    return command.get("type") not in ("stop", "cancel", None)


def pooled(results: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per hand model: gesture frames named right and other shapes accepted, over all sources."""
    out: dict[str, dict[str, Any]] = {}
    for r in results:
        if "gesture_frames" not in r:
            continue
        mine = out.setdefault(
            r["model"], {"gesture_frames": 0, "named_right": 0, "other_frames": 0, "accepted": 0}
        )
        for key in mine:
            mine[key] += r[key]
    for mine in out.values():
        mine["named_right_share"] = (
            round(mine["named_right"] / mine["gesture_frames"], 3) if mine["gesture_frames"] else None
        )
        mine["accepted_share"] = (
            round(mine["accepted"] / mine["other_frames"], 3) if mine["other_frames"] else None
        )
    return out


def markdown(results: list[dict[str, Any]]) -> str:
    """The README's table: per run, what was found and how it was named, then per model."""
    lines = [
        "| model | source (unseen) | frames with a hand | gesture frames named right | other shapes "
        "accepted | answers | moving commands |",
        "|---|---|---:|---:|---:|---|---:|",
    ]
    for r in results:
        if "error" in r:
            lines.append(f"| `{r['model']}` | `{r['source']}` | error | | | {r['error'][:80]} | |")
            continue
        answers = ", ".join(f"{name} {count}" for name, count in r["answers"].items()) or "—"
        right = f"{r['named_right']} / {r['gesture_frames']}" if r.get("gesture_frames") else "—"
        other = f"{r['accepted']} / {r['other_frames']}" if r.get("other_frames") else "—"
        found = f"{r['frames_with_hand']} / {r['frames']}"
        moved = r["moving_commands"]
        where = f"`{r['model']}` | `{r['source']}`"
        lines.append(f"| {where} | {found} | {right} | {other} | {answers} | {moved} |")
    lines += ["", "| model | gesture frames named right | other shapes accepted |", "|---|---:|---:|"]
    for model, mine in pooled(results).items():
        right = _share(mine["named_right_share"], mine["named_right"], mine["gesture_frames"])
        other = _share(mine["accepted_share"], mine["accepted"], mine["other_frames"])
        lines.append(f"| `{model}` | {right} | {other} |")
    return "\n".join(lines) + "\n"


def _share(share: float | None, count: int, total: int) -> str:
    return "—" if share is None else f"{share:.3f} ({count} / {total})"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="20 frames a case: does it run?")
    parser.add_argument("--json", type=Path, help="write every figure here")
    parser.add_argument("--markdown", type=Path, help="write the table here")
    parser.add_argument("--only", nargs="*", default=None, help="models to run (default: all)")
    parser.add_argument("--hands-model", default="full", help="MediaPipe Hands' landmark model: full or lite")
    args = parser.parse_args()
    if not MEDIA.is_dir():
        print(f"skipped: {MEDIA} absent")
        return 0
    cases = [c for c in CASES if args.only is None or c.model in args.only]
    if args.quick:  # one hand model on two sources, and each motion case
        cases = [c for c in cases if c.model == "canned"][:2] + [c for c in cases if not c.hands]
    results = []
    for case in cases:
        # The street's case runs MediaPipe Pose, which the option is refused with.
        estimator = ("--hands-model", args.hands_model) if "--hands" in case.flags else ()
        result = run_case(case, args.quick, estimator)
        results.append(result)
        print(json.dumps(result), flush=True)
    table = markdown(results)
    print(table)
    if args.json:
        args.json.write_text(
            json.dumps({"runs": results, "pooled": pooled(results)}, indent=1), encoding="utf-8"
        )
    if args.markdown:
        args.markdown.write_text(table, encoding="utf-8")
    return 1 if any("error" in r for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
