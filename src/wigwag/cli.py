"""The ``wigwag`` command. Thin: each command parses options, calls the library, prints,
and returns an exit code (0 fine, 1 failed check, 2 bad input); tests call them directly."""

from __future__ import annotations

import functools
import json
import logging
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from wigwag.app import CONFIG_KINDS, build_pipeline, check_file, event_contact_sheet
from wigwag.errors import WigwagError
from wigwag.pipeline import FrameSink, RunSummary
from wigwag.sources import open_source
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.viz import VideoSink, WindowSink

__all__ = ["app", "check", "demo", "main", "run"]

console = Console()
errors = Console(stderr=True)
app = typer.Typer(
    add_completion=False, no_args_is_help=True, help="Command a robot with hand and arm gestures."
)


def _command(func: Callable[..., int]) -> Callable[..., int]:
    """Register ``func`` as a command; the returned function turns WigwagError into a
    message on stderr and exit code 2, for the CLI and for tests alike."""

    @functools.wraps(func)
    def safe(*args: Any, **kwargs: Any) -> int:
        try:
            return func(*args, **kwargs)
        except WigwagError as err:
            errors.print(f"[red]error:[/red] {err}", highlight=False)
            return 2
        except KeyboardInterrupt:
            # The pipeline has already sent its final zero command on the way out.
            errors.print("interrupted; the robot was sent a stop", highlight=False)
            return 130

    @functools.wraps(func)
    def entry(*args: Any, **kwargs: Any) -> None:
        raise typer.Exit(safe(*args, **kwargs))

    app.command(func.__name__)(entry)
    return safe


def _print_summary(summary: RunSummary, *, title: str) -> None:
    data = summary.as_dict()
    table = Table(title=title, show_header=False)
    table.add_row(
        "frames", f"{data['frames']} ({data['media_seconds']:.1f} s of input, {data['fps']:.1f} fps)"
    )
    table.add_row("operator seen", f"{data['operator_frames']} frames")
    table.add_row(
        "gestures (frames)", ", ".join(f"{k} {v}" for k, v in sorted(data["gesture_frames"].items()))
    )
    table.add_row("events", " → ".join(f"{e['name']}@{e['t']:.1f}s" for e in data["events"]) or "none")
    table.add_row(
        "commands sent", ", ".join(f"{k} {v}" for k, v in sorted(data["commands"].items())) or "none"
    )
    pose = data["final_pose"]
    table.add_row("final pose", f"x={pose['x']:.2f} m  y={pose['y']:.2f} m  yaw={pose['yaw']:.2f} rad")
    table.add_row("distance", f"{data['distance_m']:.2f} m")
    stages = data["stages_ms"]
    table.add_row(
        "stage p50/p95 ms", "  ".join(f"{k} {v['p50']:.2f}/{v['p95']:.2f}" for k, v in stages.items())
    )
    console.print(table)


def _progress(total: int | None) -> Progress:
    return Progress(
        TextColumn("[bold]frames"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
        transient=True,
        disable=not console.is_terminal,
    )


def _parse_size(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise WigwagError(f"--image-size must look like 1280x720, got {text!r}") from None
    return width, height


@_command
def run(
    source: Annotated[
        str, typer.Option(help="Camera index (0), video file, image folder, GIF or OpenPose JSON folder.")
    ],
    gestures: Annotated[
        str, typer.Option(help="Gesture set: a shipped name or a YAML path.")
    ] = "marshalling",
    teleop: Annotated[
        str | None, typer.Option(help="Teleop profile: name or path (default: the gesture set's own).")
    ] = None,
    robot: Annotated[str, typer.Option(help="Robot back end: sim or log.")] = "sim",
    estimator: Annotated[str, typer.Option(help="auto, pose, hands or passthrough.")] = "auto",
    show: Annotated[
        bool, typer.Option("--show", help="Show the annotated frames in a window (q quits).")
    ] = False,
    save: Annotated[Path | None, typer.Option(help="Write the annotated video here (.mp4).")] = None,
    log: Annotated[Path | None, typer.Option(help="Write one JSON line per frame here.")] = None,
    trajectory: Annotated[
        Path | None, typer.Option(help="Write the robot's trajectory as PNG here (sim).")
    ] = None,
    fps: Annotated[float | None, typer.Option(help="Frame rate for image and JSON folders.")] = None,
    image_size: Annotated[
        str | None, typer.Option(help="WIDTHxHEIGHT: the frames OpenPose saw; resizes images.")
    ] = None,
    max_frames: Annotated[int | None, typer.Option(help="Stop after this many frames.")] = None,
    json_summary: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> int:
    """Recognise arm gestures in SOURCE and drive a robot with them."""
    with open_source(source, fps=fps, image_size=_parse_size(image_size)) as frames:
        sinks: list[FrameSink] = []
        if save is not None:
            sinks.append(VideoSink(save, fps=frames.fps or 25.0))
        if show:
            sinks.append(WindowSink())
        pipeline = build_pipeline(
            frames,
            gestures=gestures,
            teleop=teleop,
            robot=robot,
            estimator=estimator,
            sinks=sinks,
            log_path=log,
        )
        try:
            summary = _run_with_progress(pipeline.run, max_frames)
        finally:
            for sink in sinks:
                sink.close()
        _write_trajectory(pipeline.robot, trajectory, summary)
    if json_summary:
        console.print_json(json.dumps(summary.as_dict()))
    else:
        _print_summary(summary, title=f"wigwag run: {source}")
    return 0


def _run_with_progress(run_pipeline: Callable[..., RunSummary], max_frames: int | None) -> RunSummary:
    with _progress(max_frames) as progress:
        task = progress.add_task("run", total=max_frames)
        return run_pipeline(max_frames=max_frames, on_frame=lambda n: progress.update(task, completed=n))


def _write_trajectory(robot: object, path: Path | None, summary: RunSummary) -> None:
    render = getattr(robot, "render_trajectory_png", None)
    if path is None or not callable(render):
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    render(path, title="robot trajectory", events=summary.events)


@_command
def check(
    files: Annotated[
        list[Path] | None, typer.Argument(help="Gesture-set and teleop files to validate.")
    ] = None,
    schema: Annotated[
        str | None, typer.Option(help="Print the JSON Schema of 'gestures' or 'teleop' files.")
    ] = None,
) -> int:
    """Validate configuration files; errors name file, line and field."""
    if schema is not None:
        if schema not in CONFIG_KINDS:
            raise WigwagError(f"--schema must be one of {', '.join(CONFIG_KINDS)}, got {schema!r}")
        console.print_json(json.dumps(CONFIG_KINDS[schema].model_json_schema()))
        return 0
    if not files:
        raise WigwagError("give the files to check, or --schema gestures|teleop")
    failed = 0
    for path in files:
        try:
            kind = check_file(path)
        except WigwagError as err:
            failed += 1
            errors.print(f"[red]✗[/red] {err}", highlight=False)
        else:
            console.print(f"[green]✓[/green] {path}: valid {kind} file", highlight=False)
    return 1 if failed else 0


@_command
def demo(
    out: Annotated[Path, typer.Option(help="Folder for the video, trajectory and log.")] = Path("out/demo"),
    robot: Annotated[str, typer.Option(help="Robot back end: sim or log.")] = "sim",
) -> int:
    """The embedded default: a synthetic operator signals, wigwag drives the simulator."""
    out.mkdir(parents=True, exist_ok=True)
    operator = SyntheticOperator()
    video = VideoSink(out / "demo.mp4", fps=operator.fps or 15.0)
    pipeline = build_pipeline(
        operator,
        gestures="marshalling",
        robot=robot,
        sinks=[video],
        log_path=out / "commands.jsonl",
        banner="SYNTHETIC OPERATOR - embedded demo",
    )
    try:
        summary = _run_with_progress(pipeline.run, None)
    finally:
        video.close()
    _write_trajectory(pipeline.robot, out / "trajectory.png", summary)
    event_contact_sheet(out / "demo.mp4", out / "commands.jsonl", out / "events.png")
    (out / "summary.json").write_text(json.dumps(summary.as_dict(), indent=2) + "\n", encoding="utf-8")
    _print_summary(summary, title="wigwag demo (synthetic operator, marshalling signals, simulator)")
    console.print(
        f"wrote {out}/: demo.mp4, events.png, trajectory.png, commands.jsonl, summary.json", highlight=False
    )
    return 0


def main() -> None:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    app()
