"""``wigwag eval`` and ``spot``: score a model on data, and find the gestures in a long
recording; the scoring is :mod:`wigwag.learn.evaluation`'s, the spotting the recognizers'."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from wigwag.app import arm_recognizer
from wigwag.cli.options import JsonSummary, Labels, Negatives, NoNegatives, Novelty, Split
from wigwag.cli.program import command, console
from wigwag.errors import WigwagError
from wigwag.learn.recording import read_recording, spot_recording
from wigwag.models import resolve_model
from wigwag.recognizers.static_hand import DEFAULT_NOVELTY

if TYPE_CHECKING:
    from wigwag.learn.evaluation import OpenSetScore
    from wigwag.learn.metrics import Evaluation
    from wigwag.recognizers.spotting.detector import Detection

__all__ = ["eval_", "print_evaluation", "print_spotting", "spot"]


# eval's own options (the shared ones are in wigwag.cli.options).
_EvalData = Annotated[Path, typer.Argument(help="Landmark or sequence dataset, or a recorded session (bag).")]
_EvalModel = Annotated[
    Path | None, typer.Option(help="A model written by wigwag train (.npz); not with --open-set.")
]
_ReportFolder = Annotated[
    Path | None, typer.Option(help="Folder for report.html, confusion.png, report.json.")
]
_OpenSet = Annotated[
    bool,
    typer.Option(
        "--open-set",
        help="Leave classes out of training in turn; report their false accepts and known accuracy.",
    ),
]
_GroupSize = Annotated[int, typer.Option(help="--open-set: classes left out per model.")]


@command
def eval_(
    data: _EvalData,
    model: _EvalModel = None,
    labels: Labels = None,
    split: Split = "blocked",
    report: _ReportFolder = None,
    json_output: JsonSummary = False,
    open_set: _OpenSet = False,
    group_size: _GroupSize = 1,
    negatives: Negatives = None,
    no_negatives: NoNegatives = False,
    novelty: Novelty = DEFAULT_NOVELTY,
) -> int:
    """Score a model on a dataset: per-class precision/recall, confusion, false accepts.

    On a recorded session (a bag) the model's gesture per frame is compared with the one the
    recording recognised: agreement with that run, not accuracy against ground truth.
    With --open-set no model is given: classes are left out of training in turn, and each
    model (blocked split, negatives from other sources only) is scored on the left-out rows."""
    from wigwag.learn import evaluation as scoring

    if open_set:
        if model is not None:
            raise WigwagError("--open-set trains its own models; leave out --model")
        found = scoring.score_open_set(
            data, labels=labels, group_size=group_size, negatives=negatives, no_negatives=no_negatives,
            novelty=novelty,
        )  # fmt: skip
        return _print_open_set(found, data, group_size, json_output)
    if model is None:
        raise WigwagError("give --model (a model written by wigwag train), or --open-set")
    return _score_model(data, Path(resolve_model(model)), labels, split, report, json_output)


def _score_model(
    data: Path, model: Path, labels: Path | None, split: str, report: Path | None, as_json: bool
) -> int:
    """``eval --model``: score ``model`` on ``data`` (an arm model on body poses, a frame
    spotter on recordings, any other model on its dataset), print, and write the report."""
    from wigwag.learn import evaluation as scoring
    from wigwag.recognizers.spotting.frames import is_frame_spotter
    from wigwag.sources.datasets import is_body_pose_csv, is_pose_folder

    arm_stage = arm_recognizer(model) if is_body_pose_csv(data) or is_pose_folder(data) else None
    if arm_stage is None and is_frame_spotter(model):
        return _print_spotter_scores(scoring.score_spotter(data, model), model, as_json)
    score = scoring.score_model(data, model, split=split, labels=labels, arm_stage=arm_stage)
    if report is not None:
        # The report says how to make it again.
        again = f"wigwag eval {data} --model {model} --split {split}"
        again += (f" --labels {labels}" if labels is not None else "") + f" --report {report}"
        scoring.write_model_report(score, report, data=data, model=model, command=again)
    if as_json:
        console.print_json(
            json.dumps({**score.evaluation.as_dict(), "top1_accuracy": score.top1, "split": score.scored})
        )
        return 0
    print_evaluation(score.evaluation, title=f"{model.name} on {data.name} ({score.scored})")
    if score.top1 is not None:
        console.print(f"top-1 accuracy without the open-set threshold: {score.top1:.4f}")
    if report is not None:
        console.print(f"wrote {report}/report.html", highlight=False)
    return 0


def _print_spotter_scores(scores: dict[str, Any], model: Path, as_json: bool) -> int:
    if as_json:
        console.print_json(json.dumps(scores))
        return 0
    for part in ("all", "dynamic", "static"):
        print_spotting(scores[part], title=f"{part} gestures, SFINGE3D rule")
    for part in ("all", "dynamic", "static"):
        print_spotting(scores["shrec2022"][part], title=f"{part} gestures, SHREC 2022 rule")
    seen = scores["recordings_seen_in_training"]
    if seen:
        console.print(
            f"[yellow]{len(seen)} of these recordings were used to train {model.name}[/yellow]: "
            "their figures are not on unseen data",
            highlight=False,
        )
    return 0


def _print_open_set(found: OpenSetScore, data: Path, group_size: int, as_json: bool) -> int:
    result = found.result
    if as_json:
        console.print_json(json.dumps(result))
        return 0
    table = Table(title=f"{data.name}: classes left out {group_size} at a time")
    for column in ("left out", "rows", "false accepts", "known accuracy", "shape of (code / confusion)"):
        table.add_column(
            column, justify="left" if column in ("left out", "shape of (code / confusion)") else "right"
        )
    for name, row in result["per_class"].items():
        dup = row["shape_duplicate_of"]
        shape = f"{','.join(dup['same_finger_code']) or '-'} / {','.join(dup['closed_set_confusion']) or '-'}"
        table.add_row(
            name, str(row["rows"]), f"{row['false_accept_rate']:.3f}", f"{row['known_accuracy']:.3f}", shape
        )
    console.print(table)
    summary = result["summary"]
    distinct = summary["false_accept_rate_distinct_by_code"]
    console.print(
        f"false accepts: {summary['false_accept_rate_all']:.3f} over every left-out row, "
        + ("n/a" if distinct is None else f"{distinct:.3f}")
        + " over classes whose finger code no kept class has; "
        f"known-class accuracy {summary['known_accuracy_mean']:.3f} "
        f"(min {summary['known_accuracy_min']:.3f})",
        highlight=False,
    )
    if not found.used_negatives:
        console.print("no negatives library was used (see wigwag negatives build)", highlight=False)
    return 0


@command
def spot(
    recording: Annotated[
        Path, typer.Argument(help="SFINGE3D sequence (.txt) or a CSV of one feature row per frame.")
    ],
    model: Annotated[
        Path, typer.Option(help="Detector: a sequence model with a static class (wigwag train, .npz).")
    ],
    labeller: Annotated[
        Path | None,
        typer.Option(help="A model of whole gestures that names each performance (default: --model)."),
    ] = None,
    windows: Annotated[str, typer.Option(help="Comma-separated window lengths in frames.")] = "16",
    step: Annotated[int, typer.Option(help="Classify every n-th frame.")] = 2,
    threshold: Annotated[float, typer.Option(help="Least probability for a detection.")] = 0.6,
    json_output: Annotated[bool, typer.Option("--json", help="Print a JSON list of detections.")] = False,
) -> int:
    """List the gestures performed in a long recording: name, start, end, score.

    With a frame spotter (train ... --recordings) every gesture it knows, static ones
    included; with a detector of motion (train --spotting-window), the dynamic ones."""
    frames = read_recording(recording)
    model = Path(resolve_model(model))
    labeller = None if labeller is None else Path(resolve_model(labeller))
    found = spot_recording(
        frames,
        model,
        labeller=labeller,
        windows=windows,
        step=step,
        threshold=threshold,
        where=str(recording),
    )
    return _print_detections(found, recording, len(frames), json_output)


def _print_detections(detections: list[Detection], recording: Path, frames: int, as_json: bool) -> int:
    if as_json:
        console.print_json(json.dumps([d.as_dict() for d in detections]))
        return 0
    table = Table(title=f"{len(detections)} gestures in {recording.name} ({frames} frames)")
    for column in ("gesture", "start", "end", "score"):
        table.add_column(column, justify="left" if column == "gesture" else "right")
    for d in detections:
        table.add_row(d.name, str(d.start), str(d.end), f"{d.score:.2f}")
    console.print(table)
    return 0


def print_evaluation(evaluation: Evaluation, *, title: str) -> None:
    from wigwag.learn.report import shown_classes

    table = Table(title=title)
    for column in ("class", "precision", "recall", "support"):
        table.add_column(column, justify="left" if column == "class" else "right")
    for name in shown_classes(evaluation):  # not a class with no rows that nothing was given
        row = evaluation.per_class[name]
        recall = f"{row['recall']:.3f}" if row["support"] else "n/a"
        table.add_row(name, f"{row['precision']:.3f}", recall, str(int(row["support"])))
    console.print(table)
    far = evaluation.false_accept_rate
    far_text = "n/a (no unknown rows)" if far is None else f"{far:.3f} of {evaluation.open_set_rows} rows"
    console.print(f"accuracy {evaluation.accuracy:.4f} on {evaluation.n} rows; false accepts {far_text}")


def print_spotting(score: dict[str, Any], *, title: str) -> None:
    rate, false = score["detection_rate"], score["false_per_gesture"]
    console.print(
        f"{title}: {score['detected']} of {score['gestures']} gestures detected "
        f"({0.0 if rate is None else rate:.3f}), {score['false_detections']} false detections "
        f"({0.0 if false is None else false:.3f} per true gesture)",
        highlight=False,
    )
