"""The ``wigwag`` command. Thin: each command parses options, calls the library, prints,
and returns an exit code; tests call them directly.

Exit codes: 0 fine, 1 a failed check, 2 bad input (the message names the file), 3 a bug in
wigwag (one line; ``WIGWAG_DEBUG=1`` shows the traceback), 128 + N ended by signal N
(130 Ctrl-C, 143 SIGTERM, 129 SIGHUP), the robot stopped first in every case."""

from __future__ import annotations

import contextlib
import difflib
import functools
import inspect
import itertools
import json
import logging
import os
import sys
import tempfile
import time
from collections import Counter, deque
from collections.abc import Callable, Iterator, Mapping, Sequence, Sized
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table
from rich.text import Text

from wigwag import __version__, progress
from wigwag.app import (
    CONFIG_KINDS,
    arm_recognizer,
    automaton_complexity,
    build_pipeline,
    build_robot,
    build_robot_from_spec,
    check_file,
    event_contact_sheet,
    foxglove_view,
    gesture_vocabulary,
    guard_beside,
    robot_options_schema,
    run_macro,
    run_needs,
    shipped_named,
)
from wigwag.cli_flags import print_spec, spec_command
from wigwag.cli_progress import terminal_progress
from wigwag.cli_stderr import native_chatter_filtered
from wigwag.config import load_options, shipped_configs
from wigwag.errors import ConfigError, MalformedConfigError, WigwagError
from wigwag.learn.recording import check_record_target, record_label_file
from wigwag.models import (
    NEGATIVES_LIBRARY,
    is_model,
    model_card,
    resolve_model,
    shipped_models,
    shipped_negatives,
)
from wigwag.nodes.cli import launch, node_app
from wigwag.output_paths import prepare_output
from wigwag.pipeline import FrameSink, RunSummary, StageTap
from wigwag.recognizers.static_hand import DEFAULT_NOVELTY, StaticHandClassifier  # in train's help
from wigwag.robots.base import ROBOTS, Described, RendersTrajectory
from wigwag.shutdown import TerminationRequest, stop_on_signals
from wigwag.sources import PacedSource, Source, open_source
from wigwag.spec import PipelineSpec, apply_flags, field_help, replay_spec
from wigwag.types import Skeleton
from wigwag.user_files import MAX_DATASET_BYTES, read_user_text
from wigwag.video import VideoSink
from wigwag.viz import OverlayInfo, WindowSink, display_problem, draw_overlay

# Each command imports what only it needs inside its body, so that `wigwag --help` and
# `wigwag run` do not pay for training, evaluation, spotting, exploration or bag writing
# (scikit-learn, SciPy, matplotlib, Cyclone DDS): tests/test_imports.py checks it.
if TYPE_CHECKING:
    from wigwag.learn.arms import ArmScores
    from wigwag.learn.datasets import LandmarkDataset
    from wigwag.learn.metrics import Evaluation
    from wigwag.learn.negatives import NegativeLibrary
    from wigwag.learn.photos import PhotoDataset
    from wigwag.recognizers.frame_spotting import FrameSpotter
    from wigwag.recognizers.spotting import Detection
    from wigwag.robots import Robot
    from wigwag.ros.bag.writer import BagRecorder
    from wigwag.ros.guard_process import GuardProcess
    from wigwag.stages import Perception

__all__ = ["app", "check", "demo", "eval_", "main", "read_recording", "record", "run", "spot", "train"]

logger = logging.getLogger(__name__)
console = Console()
# Messages are not broken at the console's width: a path in an error stays whole, to copy
# or to grep for in a log (a terminal still wraps long lines for the eye).
errors = Console(stderr=True, soft_wrap=True)
app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Command a robot with hand and arm gestures.",
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _print_version(asked: bool) -> None:
    if asked:
        console.print(f"wigwag {__version__}", highlight=False)
        raise typer.Exit(0)


@app.callback()
def _options(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_print_version, is_eager=True, help="Print wigwag's version and exit."
        ),
    ] = False,
    verbose: Annotated[
        bool,
        typer.Option(
            "--verbose",
            "-v",
            help="Show what MediaPipe, TensorFlow Lite and OpenCV print on their own, and wigwag's "
            "info log (WIGWAG_DEBUG=1 shows them too, and tracebacks).",
        ),
    ] = False,
) -> None:
    """Command a robot with hand and arm gestures."""
    if verbose:  # main has left stderr unfiltered already (_verbose)
        logging.getLogger("wigwag").setLevel(logging.INFO)


macro_app = typer.Typer(no_args_is_help=True, help="Record and run macros: gesture sequences in a text file.")
app.add_typer(macro_app, name="macro")
# Each stage as its own ROS 2 node, and a split pipeline started at once (cyclonedds loads
# only when a node runs).
app.add_typer(node_app, name="node")
app.command("launch")(launch)


def _command(func: Callable[..., int], *, on: typer.Typer | None = None) -> Callable[..., int]:
    """Register ``func`` as a command (of ``on``, else of the top level); the returned
    function turns WigwagError into a message on stderr and exit code 2, for the CLI and
    for tests alike."""

    @functools.wraps(func)
    def safe(*args: Any, **kwargs: Any) -> int:
        # Progress goes to stderr on a terminal; JSON output is for programs: no bars.
        quiet = bool(kwargs.get("json_summary") or kwargs.get("json_output"))
        try:
            with terminal_progress(errors, quiet=quiet):
                return func(*args, **kwargs)
        except WigwagError as err:
            errors.print(f"[red]error:[/red] {err}", highlight=False)
            return 2
        except TerminationRequest as err:
            # SIGTERM or SIGHUP: the pipeline has sent its final zero command on the way out.
            errors.print(f"{err}; the robot was sent a stop", highlight=False)
            return err.exit_code
        except KeyboardInterrupt:
            errors.print("interrupted; the robot was sent a stop", highlight=False)
            return 130
        except Exception as err:
            # Not bad input but a bug: one line for the user, the traceback when asked for.
            if os.environ.get("WIGWAG_DEBUG"):
                raise
            logger.debug("internal error", exc_info=True)
            errors.print(
                f"[red]internal error:[/red] {type(err).__name__}: {err} (a bug in wigwag; "
                "WIGWAG_DEBUG=1 shows the traceback)",
                highlight=False,
            )
            return 3

    @functools.wraps(func)
    def entry(*args: Any, **kwargs: Any) -> None:
        raise typer.Exit(safe(*args, **kwargs))

    name = func.__name__.rstrip("_")
    command = name.removeprefix("macro_") if on is macro_app else name
    (on or app).command(command, help=_help_text(func.__doc__))(entry)
    return safe


def _help_text(doc: str | None) -> str:
    """A command's docstring as its help, each paragraph on one line: typer's help keeps a
    docstring's line breaks, which then fell mid-sentence in `wigwag -h` and `spot -h`."""
    paragraphs = inspect.cleandoc(doc or "").split("\n\n")
    return "\n\n".join(" ".join(paragraph.split()) for paragraph in paragraphs)


def _macro_command(func: Callable[..., int]) -> Callable[..., int]:
    return _command(func, on=macro_app)


def _print_summary(summary: RunSummary, *, title: str, wrote: str = "") -> None:
    data = summary.as_dict()
    table = Table(title=title, show_header=False)
    seconds = data["media_seconds"]
    # The input's own rate (frame times run from 0 to the last frame's), then how fast
    # wigwag got through it.
    rate = f" at {(data['frames'] - 1) / seconds:.1f} fps" if seconds > 0 and data["frames"] > 1 else ""
    table.add_row(
        "frames", f"{data['frames']} ({seconds:.1f} s of input{rate}; processed at {data['fps']:.1f} fps)"
    )
    table.add_row("operator seen", f"{data['operator_frames']} frames")
    table.add_row(
        "gestures (frames)", ", ".join(f"{k} {v}" for k, v in sorted(data["gesture_frames"].items()))
    )
    table.add_row("events", " → ".join(f"{e['name']}@{e['t']:.1f}s" for e in data["events"]) or "none")
    table.add_row(
        "commands sent", ", ".join(f"{k} {v}" for k, v in sorted(data["commands"].items())) or "none"
    )
    automaton = data["automaton"]
    if automaton is not None:
        waiting = automaton["pending"]
        table.add_row(
            "automaton at the end",
            automaton["state"] + (f", still waiting for {waiting}" if waiting else ""),
        )
        refusals = data["refusals"]
        reasons = "; ".join(f"{r['count']}× {r['reason']}" for r in refusals["reasons"])
        table.add_row("refused inputs", f"{refusals['count']}: {reasons}" if refusals["count"] else "none")
    pose = data["final_pose"]
    if data["pose_known"]:
        table.add_row("final pose", f"x={pose['x']:.2f} m  y={pose['y']:.2f} m  yaw={pose['yaw']:.2f} rad")
        table.add_row("distance", f"{data['distance_m']:.2f} m")
    else:
        table.add_row("final pose", "not known: this robot reports no pose to wigwag")
    stages = data["stages_ms"]
    table.add_row(
        "stage p50/p95 ms", "  ".join(f"{k} {v['p50']:.2f}/{v['p95']:.2f}" for k, v in stages.items())
    )
    if wrote:
        table.add_row("wrote", Text(wrote, overflow="fold"))  # a long path folds, never "…"
    console.print(table)


def _outputs(spec: PipelineSpec, recorder: BagRecorder | None) -> dict[str, Any]:
    """What a run wrote: what → path, and the recording's files and messages."""
    sinks = spec.sinks
    wrote: dict[str, Any] = {
        what: str(path) for what, path in (("video", sinks.save), ("log", sinks.log)) if path is not None
    }
    if sinks.trajectory is not None and sinks.trajectory.is_file():
        wrote["trajectory"] = str(sinks.trajectory)
    if recorder is not None and recorder.files:
        wrote["recording"] = str(recorder.path)
        wrote["recording_files"] = [str(f) for f in recorder.files]
        wrote["recording_messages"] = recorder.message_count
    return wrote


def _wrote_row(wrote: Mapping[str, Any], recorder: BagRecorder | None) -> str:
    """The summary's line for :func:`_outputs`: the recording first, said as it was written."""
    said = []
    if recorder is not None and not recorder.files:
        said.append(f"no recording: no frame came ({recorder.path} not written)")
    elif recorder is not None:
        messages = f"{recorder.message_count} messages"
        if recorder.files == (recorder.path,):
            said.append(f"{recorder.path} (recording: one MCAP file, {messages})")
        else:
            inside = " and ".join(f.name for f in recorder.files)
            said.append(f"{recorder.path}{os.sep} (recording: a rosbag2 folder of {inside}, {messages})")
    said += [f"{wrote[what]} ({what})" for what in ("video", "log", "trajectory") if what in wrote]
    return "; ".join(said)


@_command
@spec_command("run")
def run(
    *,
    spec: PipelineSpec,
    json_summary: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> int:
    """Recognise gestures in SOURCE and drive a robot with them."""
    source, sinks_spec = spec.source, spec.sinks
    if source.source is None:
        raise WigwagError("--source is required (or source.source in --config)")
    if sinks_spec.show:
        _need_display("run without --show, and write the annotated video with --save run.mp4 to watch it")
    _check_outputs(spec)
    # Made first, so that an existing bag or a port in use is refused before anything runs.
    taps: list[StageTap] = []
    recorder = None
    if sinks_spec.record is not None:
        from wigwag.ros.bag import BagRecorder  # Cyclone DDS messages: only when recording

        recorded_spec = spec.model_dump(mode="json")
        recorder = BagRecorder(sinks_spec.record, images=sinks_spec.record_images, spec=recorded_spec)
        taps.append(recorder)
    view = foxglove_view(spec)  # the pipeline closes it with its taps
    if view is not None:
        taps.append(view)
        errors.print(f"Foxglove live view: {view.url}", highlight=False)
    handed_over = False  # from then on the pipeline closes the taps, however it ends
    try:
        opened = open_source(source.source, fps=source.fps, image_size=source.image_size)
        paced: Source = PacedSource(opened) if source.realtime and not opened.live else opened
        with paced as frames, guard_beside(spec) as (driven, guard):
            sinks: list[FrameSink] = []
            if sinks_spec.save is not None:
                sinks.append(VideoSink(sinks_spec.save, fps=frames.fps or 25.0))
            if sinks_spec.show:
                sinks.append(WindowSink())
            pipeline = build_pipeline(frames, driven, sinks=sinks, taps=taps)
            _wait_for_guard(guard, pipeline.robot)
            handed_over = True
            try:
                summary = pipeline.run(max_frames=source.max_frames)
            finally:
                for sink in sinks:
                    sink.close()
            _write_trajectory(pipeline.robot, sinks_spec.trajectory, summary)
    finally:
        if not handed_over:  # the source or the pipeline failed to open: no bag or server left open
            for tap in taps:
                tap.close()
    wrote = _outputs(spec, recorder)
    if json_summary:
        console.print_json(json.dumps({**summary.as_dict(), "wrote": wrote}))
    else:
        _print_summary(summary, title=f"wigwag run: {source.source}", wrote=_wrote_row(wrote, recorder))
    return 0


def _wait_for_guard(guard: GuardProcess | None, robot: Robot) -> None:
    """Wait until the guard beside the run hears the robot's Twists, and say so; a guard
    that cannot start is an error before the first frame, and the robot is let go."""
    if guard is None:
        return
    try:
        guard.wait_relaying(robot)
    except WigwagError:
        robot.close(0.0)
        raise
    errors.print(f"ROS 2 guard: {guard.describe()}; it stops the robot if this run dies", highlight=False)


@contextlib.contextmanager
def _naming(flag: str) -> Iterator[None]:
    """Prefix the WigwagError raised inside with the flag that gave the bad value."""
    try:
        yield
    except WigwagError as err:
        raise WigwagError(f"{flag}: {err}") from err


def _check_outputs(spec: PipelineSpec) -> None:
    """Refuse, before the source opens, a --save, --log or --trajectory path that cannot be
    written (their missing folders are made): not after a run, and not as a traceback."""
    sinks = spec.sinks
    for flag, path, what in (
        ("--save", sinks.save, "video"),
        ("--log", sinks.log, "log"),
        ("--trajectory", sinks.trajectory, "trajectory"),
    ):
        if path is not None:
            with _naming(flag):
                prepare_output(path, what=what)


def _need_display(instead: str) -> None:
    """Refuse ``--show`` where no window can open, before anything runs: OpenCV's Qt back
    end would abort the process at the first frame, losing the log and the samples."""
    problem = display_problem()
    if problem is not None:
        raise WigwagError(f"--show cannot open a window: {problem}; {instead}")


def _write_trajectory(robot: object, path: Path | None, summary: RunSummary) -> bool:
    """Draw the robot's trajectory into ``path`` if it has one to draw; whether it did."""
    if path is None or not isinstance(robot, RendersTrajectory):
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    robot.render_trajectory_png(path, title="robot trajectory", events=summary.events)
    return True


@_command
def check(
    files: Annotated[
        list[Path] | None,
        typer.Argument(help="Gesture sets, teleop profiles, finger-code tables, automata, worlds, macros."),
    ] = None,
    schema: Annotated[
        str | None, typer.Option(help=f"Print the JSON Schema of one kind: {', '.join(CONFIG_KINDS)}.")
    ] = None,
    gestures: Annotated[
        str | None,
        typer.Option(
            help="Automata: the recognizer's gestures (a set, code table or .npz) the symbols must be."
        ),
    ] = None,
    robot: Annotated[
        str | None, typer.Option(help="Check the files as this robot's --robot-options (sim, log, ros2).")
    ] = None,
    automaton: Annotated[
        str | None,
        typer.Option(help="Macros (.txt): the automaton (name or file) that must take each one whole."),
    ] = None,
) -> int:
    """Validate configuration files, trained .npz models (loaded as run loads them) and
    macros (.txt); errors name file, line and field. Exit 1 when one is invalid, 2 when one
    cannot be read as YAML or JSON at all."""
    if schema is not None:
        console.print_json(json.dumps(_schema(schema)))
        return 0
    if not files:
        raise WigwagError(f"give the files to check, or --schema {'|'.join(_schema_names())}")
    failed = malformed = 0
    vocabulary = None if gestures is None else gesture_vocabulary(gestures)
    for path in _shipped_or_paths(files):
        try:
            kind = check_file(path, vocabulary=vocabulary, robot=robot, automaton=automaton)
        except WigwagError as err:
            failed += 1
            # A file that is no document at all (unreadable, not YAML) is bad input: 2.
            malformed += isinstance(err, MalformedConfigError)
            errors.print(f"[red]✗[/red] {err}", highlight=False)
        else:
            score = automaton_complexity(path) if kind == "automata" else None
            extra = "" if score is None else f" (seed 001 JSON complexity {score:.2f})"
            what = kind if path.suffix.lower() in (".npz", ".txt") else f"{kind} file"
            console.print(f"[green]✓[/green] {path}: valid {what}{extra}", highlight=False)
    return 2 if malformed else 1 if failed else 0


def _schema_names() -> list[str]:
    return [*CONFIG_KINDS, *(f"robot:{name}" for name in ROBOTS.names())]


def _schema(name: str) -> dict[str, Any]:
    """The JSON Schema ``check --schema`` prints: a config kind's, or a robot's options."""
    if name.startswith("robot:"):
        robot = name.removeprefix("robot:")
        ROBOTS.get(robot)  # an unknown robot: the registry's error, with its names
        return robot_options_schema(robot)
    if name not in CONFIG_KINDS:
        raise WigwagError(f"--schema must be one of {', '.join(_schema_names())}, got {name!r}")
    return CONFIG_KINDS.get(name).model().model_json_schema()


def _shipped_or_paths(files: list[Path]) -> list[Path]:
    """Each file as given, or the shipped files of that name (``check marshalling``: the
    gesture set and its teleop profile; ``check canned``: the model and its profile)."""
    found: list[Path] = []
    library = shipped_negatives()
    for path in files:
        if path.exists() or path.suffix:
            found.append(path)
            continue
        shipped = [p for _, p in shipped_named(str(path))]
        if is_model(path):
            shipped.append(Path(resolve_model(path)))
        elif str(path) == NEGATIVES_LIBRARY and library is not None:
            shipped.append(library)
        found += shipped or [path]
    return found


#: ``wigwag list`` kinds: the shipped configuration kinds, then the registries.
_LISTED = (
    "gestures",
    "teleop",
    "finger-codes",
    "automata",
    "worlds",
    "pipeline",
    "robot-options",
    "models",
    "negatives",
    "robots",
    "estimators",
)
#: What ``wigwag list`` says of the models wigwag cannot ship.
_NOT_SHIPPED = (
    "not shipped (their data has no licence file; train them yourself, docs/models.md): "
    "ASL letters (asl_jjocram), SFINGE3D gestures and spotter"
)


@_command
def list_(
    kind: Annotated[
        str | None, typer.Argument(help=f"What to list: {', '.join(_LISTED)} (default: all).")
    ] = None,
) -> int:
    """List the shipped configurations by name (and the robot back ends and estimators);
    `wigwag show NAME` prints one, to copy into a file of your own."""
    from wigwag.estimators import ESTIMATORS

    if kind is not None and kind not in _LISTED:
        close = difflib.get_close_matches(kind, _LISTED, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise WigwagError(f"cannot list {kind!r}{hint}; choose from {', '.join(_LISTED)}")
    table = Table(show_header=True)
    table.add_column("kind")
    table.add_column("names")
    for listed in [kind] if kind else _LISTED:
        if listed == "robots":
            names = ROBOTS.names()
        elif listed == "estimators":
            names = ["auto", *ESTIMATORS.names()]
        elif listed == "negatives":
            names = [] if shipped_negatives() is None else [f"{NEGATIVES_LIBRARY} (train's default)"]
        elif listed == "models":
            cards = {name: model_card(path) for name, path in shipped_models().items()}
            names = [f"{name} ({card.get('use', '').split(' ')[0]})" for name, card in cards.items()]
        else:
            names = list(shipped_configs(listed.replace("-", "_")))
        table.add_row(listed, ", ".join(names))
    console.print(table)
    if kind in (None, "models"):
        console.print(f"models: `wigwag show NAME` prints a model's card; {_NOT_SHIPPED}", highlight=False)
    return 0


@_command
def show(
    name: Annotated[
        str,
        typer.Argument(help="A shipped configuration (marshalling, teleop/marshalling) or model (canned)."),
    ],
) -> int:
    """Print a shipped configuration, e.g. `wigwag show gestures/marshalling > mine.yaml`, or
    a shipped model's card (`wigwag show canned`)."""
    bare = name.removeprefix("models/")
    library = shipped_negatives()
    models = shipped_models() | ({} if library is None else {NEGATIVES_LIBRARY: library})
    if bare in models and "/" not in name.removeprefix("models/"):
        from wigwag.learn.shipped import card_markdown

        path = models[bare]
        sys.stdout.write(card_markdown(model_card(path), size=path.stat().st_size))
        # A model's teleop profile carries its name: say how to see that too.
        also = [f"{kind}/{bare}" for kind, _ in shipped_named(bare)]
        if also:
            sys.stdout.write(f"\nAlso shipped under this name: {', '.join(also)} (wigwag show {also[0]}).\n")
        return 0
    found = shipped_named(name.removeprefix("models/"))
    if not found:
        every = sorted({n for k in CONFIG_KINDS for n in shipped_configs(k)} | set(models))
        close = difflib.get_close_matches(name.rpartition("/")[2], every, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise WigwagError(f"no shipped configuration {name!r}{hint}; `wigwag list` shows them")
    if len(found) > 1:
        kinds = ", ".join(f"{kind}/{name}" for kind, _ in found)
        raise WigwagError(f"{name!r} names {len(found)} shipped files; say which: {kinds}")
    ((_, path),) = found
    sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0


@_macro_command
def macro_record(
    source: Annotated[str, typer.Option(help="Camera index, video file, image or OpenPose JSON folder.")],
    out: Annotated[Path, typer.Option(help="Macro file to write: one symbol per line.")],
    hands: Annotated[
        str | None, typer.Option(help="Hand gestures: a finger-code table or a model (.npz).")
    ] = None,
    gestures: Annotated[str, typer.Option(help="Arm gesture set (without --hands).")] = "marshalling",
    automaton: Annotated[str, typer.Option(help="The automaton the macro is for.")] = "warehouse",
    mirrored: Annotated[bool, typer.Option("--mirrored", help=field_help("estimator", "mirrored"))] = False,
    fps: Annotated[float | None, typer.Option(help=field_help("source", "fps"))] = None,
    max_frames: Annotated[int | None, typer.Option(help=field_help("source", "max_frames"))] = None,
) -> int:
    """Save the gesture sequence the automaton accepts in SOURCE as a macro; nothing moves."""
    from wigwag.control.macros import MacroRecorder

    recorder = MacroRecorder()
    with open_source(source, fps=fps) as frames:
        pipeline = build_pipeline(
            frames, gestures=gestures, hands=hands, mirrored=mirrored, robot="log",
            automaton=automaton, recorder=recorder,
        )  # fmt: skip
        pipeline.run(max_frames=max_frames)
    if not recorder.symbols:
        raise WigwagError(f"the automaton accepted no gesture in {source}; nothing written")
    out.parent.mkdir(parents=True, exist_ok=True)
    recorder.save(out, header=f"recorded by wigwag macro record from {source} for {automaton}")
    console.print(f"wrote {out}: {' '.join(recorder.symbols)}", highlight=False)
    return 0


@_macro_command
@spec_command("macro run")
def macro_run(
    macro: Annotated[Path, typer.Argument(help="Macro file: one symbol per line (# comments).")],
    *,
    spec: PipelineSpec,
    json_output: Annotated[bool, typer.Option("--json", help="Print the run as JSON.")] = False,
) -> int:
    """Check a macro against the automaton as a whole, then execute it on the robot."""
    _check_outputs(spec)
    robot = spec.robot.robot
    # The world is the simulator's; the other back ends drive robots in the real one.
    backend = build_robot_from_spec(
        spec.robot if robot == "sim" else spec.robot.model_copy(update={"world": None})
    )
    assert spec.controller.automaton is not None  # the command's default: warehouse
    result = run_macro(macro, automaton=spec.controller.automaton, robot=backend)
    trajectory = spec.sinks.trajectory
    if trajectory is not None and isinstance(backend, RendersTrajectory):
        trajectory.parent.mkdir(parents=True, exist_ok=True)
        backend.render_trajectory_png(
            trajectory,
            title=f"macro {macro.name}: {' '.join(result['symbols'])}",
            status_text=f"state {result['state']}",
        )
    if json_output:
        console.print_json(json.dumps(result))
    else:
        outcome = "completed" if result["completed"] else "failed"
        table = Table(title=f"macro {macro.name} on {robot}: {outcome}")
        for column in ("t [s]", "what"):
            table.add_column(column, justify="right" if column.startswith("t") else "left")
        for entry in result["log"]:
            what = entry.get("command") or entry.get("result")
            table.add_row(f"{entry['t']:.1f}", json.dumps(what))
        console.print(table)
        console.print(f"final state {result['state']} after {result['seconds']:.1f} s", highlight=False)
    return 0 if result["completed"] else 1


@_command
@spec_command("replay")
def replay(
    bag: Annotated[Path, typer.Argument(help="A session recorded with wigwag run --record.")],
    *,
    spec: PipelineSpec,
    flags_given: dict[str, Any],
    from_config: bool,
    print_config: bool,
    check: Annotated[
        bool,
        typer.Option("--check", help="Compare the commands with the recorded ones; exit 1 on a difference."),
    ] = False,
    json_summary: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> int:
    """Re-run recognition and control on a recorded session's keypoints, with the pipeline
    spec it was recorded with (unless --config gives another) and the options given."""
    from wigwag.ros.bag import BagSource, commands_from_log, compare_commands, read_session

    session = read_session(bag)
    recorded = session.header.get("spec")
    if isinstance(recorded, dict) and not from_config:
        spec = apply_flags(replay_spec(recorded, where=str(bag)), "replay", flags_given)
    if print_config:
        print_spec(spec)
        return 0
    _check_outputs(spec)
    with tempfile.TemporaryDirectory() as scratch:
        log_path = spec.sinks.log or Path(scratch) / "replay.jsonl"
        pipeline = build_pipeline(BagSource(session), spec, estimator="passthrough", log=log_path)
        summary = pipeline.run()
        replayed = commands_from_log(log_path)
    differences = compare_commands(session.commands, replayed)
    if json_summary:
        counts = {"recorded_commands": len(session.commands), "replayed_commands": len(replayed)}
        console.print_json(json.dumps({**summary.as_dict(), **counts, "differences": differences}))
    else:
        _print_summary(summary, title=f"wigwag replay: {bag}")
        if differences:
            console.print(f"[yellow]{len(differences)} differences from the recording:[/yellow]")
            for line in differences:
                console.print(f"  {line}", highlight=False)
        else:
            console.print(f"the {len(replayed)} commands equal the {len(session.commands)} recorded ones")
    return 1 if check and differences else 0


@_command
def explore(
    world: Annotated[
        str, typer.Option(help="An unknown world: name (explore_rooms) or YAML.")
    ] = "explore_rooms",
    script: Annotated[
        str,
        typer.Option(help="The operator's pointings, repeated: left, right, ahead, back or radians."),
    ] = "left,ahead,right,ahead",
    max_time: Annotated[float, typer.Option(help="Simulated seconds at most.")] = 900.0,
    out: Annotated[Path | None, typer.Option(help="Write the map with the robot's path here (PNG).")] = None,
    gif: Annotated[Path | None, typer.Option(help="Write an animation of the run here (.gif).")] = None,
    json_output: Annotated[bool, typer.Option("--json", help="Print the run as JSON.")] = False,
) -> int:
    """Seed 003's demo in the simulator: the operator points, the robot explores that way.

    The robot asks, the operator points, the robot explores the frontier that pointing
    picks, until the map has no frontier left."""
    from wigwag.robots.sim import SimRobot, write_frames
    from wigwag.scenarios.explore import SessionFrame, run_exploration

    robot = build_robot("sim", world=world)
    if not isinstance(robot, SimRobot):
        raise WigwagError("explore runs in the simulator")
    steps: list[Any] = []
    for item in (part.strip() for part in script.split(",")):
        try:
            steps.append(float(item))
        except ValueError:
            steps.append(item)
    if gif is not None:
        with _naming("--gif"):  # before the run, not after minutes of it
            prepare_output(gif, what="animation")
    frames: list[np.ndarray] = []

    def keep(frame: SessionFrame) -> None:
        if gif is not None and round(frame.t * 10) % 20 == 0:  # one picture per 2 simulated s
            frames.append(frame.robot.map_image(360))

    try:
        result = run_exploration(robot, itertools.cycle(steps), max_time=max_time, on_frame=keep)
    except ValueError as err:
        raise WigwagError(f"explore: {err}") from err
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        from wigwag.scenarios.explore_render import render_exploration_png  # loads matplotlib

        render_exploration_png(
            robot, result, out, title=f"explore {world}: {100 * result.final_coverage:.0f}% known"
        )
    if gif is not None and frames:
        with _naming("--gif"):
            write_frames(frames, gif, fps=10)
    summary = result.as_dict()
    if json_output:
        console.print_json(json.dumps(summary))
    else:
        console.print(
            f"{world}: {100 * result.final_coverage:.1f}% of the reachable floor known after "
            f"{result.duration:.0f} s, {result.distance:.1f} m, "
            f"{result.pointing_requests} pointing requests; {result.reason}",
            highlight=False,
        )
    return 0 if result.finished else 1


@_command
@spec_command("demo")
def demo(
    *,
    spec: PipelineSpec,
    out: Annotated[Path, typer.Option(help="Folder for the video, trajectory and log.")] = Path("out/demo"),
) -> int:
    """The embedded default: a synthetic operator signals, wigwag drives the simulator.

    With --robot ros2 it drives a ROS 2 robot instead, at the operator's 15 frames a
    second, through a guard (--no-guard: straight to its cmd_vel)."""
    from wigwag.sources.synthetic import SyntheticOperator

    operator = SyntheticOperator()
    with _naming("--out"):  # also makes the folder, or says why it cannot
        video = VideoSink(out / "demo.mp4", fps=operator.fps or 15.0)
    # The simulator's clock is the frames', so it takes them as fast as they come; a real
    # robot obeys each Twist in wall time, so it gets them at the operator's pace.
    frames: Source = PacedSource(operator) if spec.robot.robot == "ros2" else operator
    with guard_beside(spec) as (driven_spec, guard):
        pipeline = build_pipeline(
            frames, driven_spec, sinks=[video], log=out / "commands.jsonl",
            banner="SYNTHETIC OPERATOR - embedded demo",
        )  # fmt: skip
        try:
            _wait_for_guard(guard, pipeline.robot)
            summary = pipeline.run()
        finally:
            video.close()
    written = ["demo.mp4", "events.png", "commands.jsonl", "summary.json"]
    if _write_trajectory(pipeline.robot, out / "trajectory.png", summary):
        written.insert(2, "trajectory.png")
    event_contact_sheet(out / "demo.mp4", out / "commands.jsonl", out / "events.png")
    (out / "summary.json").write_text(json.dumps(summary.as_dict(), indent=2) + "\n", encoding="utf-8")
    robot = pipeline.robot
    driven = robot.describe() if isinstance(robot, Described) else robot.name
    if guard is not None:
        driven = f"{driven}, relayed to {guard.output} by a guard"
    _print_summary(summary, title=f"wigwag demo (synthetic operator, marshalling signals; {driven})")
    console.print(f"wrote {out}/: {', '.join(written)}", highlight=False)
    return 0


@_command
def record(
    label: Annotated[str, typer.Option(help="Name of the gesture being shown.")],
    source: Annotated[str, typer.Option(help="Camera index, video file or image folder.")],
    out: Annotated[
        Path,
        typer.Option(
            help=f"Dataset CSV to create or extend (static and dynamic samples keep their label "
            f"names in {record_label_file()}); it must hold samples of the same --kind."
        ),
    ],
    kind: Annotated[
        str,
        typer.Option(
            help="static (one hand pose per sample), dynamic (the index tip's last frames) or arm "
            "(one body pose per sample, into a pose-kit body CSV that train learns templates from)."
        ),
    ] = "static",
    history: Annotated[int, typer.Option(help="Frames per dynamic sample (seed 001 uses 16).")] = 16,
    max_samples: Annotated[int | None, typer.Option(help="Stop after this many samples.")] = None,
    every: Annotated[
        int, typer.Option(help="Keep every n-th frame (consecutive frames are near-copies).")
    ] = 1,
    side: Annotated[str, typer.Option(help="Which hand to record: any, left or right.")] = "any",
    mirrored: Annotated[bool, typer.Option("--mirrored", help=field_help("estimator", "mirrored"))] = False,
    show: Annotated[bool, typer.Option("--show", help="Show what is being recorded (q stops).")] = False,
) -> int:
    """Learning mode: capture samples of one gesture and append them to a dataset.

    Static samples are Takahashi's 42 landmark values; dynamic ones are seed 001's point
    history (the index fingertip over the last --history frames, relative to the first);
    arm samples are the largest person's BODY_25 keypoints (MediaPipe Pose, converted).
    """
    from wigwag.estimators import create_estimator
    from wigwag.stages import Perception

    if kind not in ("static", "dynamic", "arm"):
        raise WigwagError(f"--kind must be static, dynamic or arm, got {kind!r}")
    if side not in ("any", "left", "right") or every < 1 or history < 2:
        raise WigwagError("--side must be any, left or right, --every at least 1 and --history at least 2")
    if kind == "arm" and (mirrored or side != "any"):
        raise WigwagError("--mirrored and --side apply to hands; arm templates assume an unmirrored camera")
    check_record_target(out, kind, history=history)  # before the user performs, not after
    if show:
        _need_display("record without --show (the samples are recorded all the same)")
    estimator = create_estimator("pose") if kind == "arm" else create_estimator("hands", mirrored=mirrored)
    perception = Perception(estimator=estimator, tracker=_LargestOnSide(side))
    what = "person" if kind == "arm" else "hand"
    window = WindowSink() if show else None
    samples = _Samples(label=label, kind=kind, history=history, every=every, what=what)
    try:
        with open_source(source) as frames:
            _capture(frames, perception, samples, max_samples=max_samples, window=window)
    finally:
        perception.close()
        if window is not None:
            window.close()
    if not samples.rows:
        raise WigwagError(
            f"no {what} found in {samples.frames_seen} frames of {source}; nothing was recorded"
        )
    console.print(f"{_write_samples(out, samples)} into {out}", highlight=False)
    return 0


class _LargestOnSide:
    """``record``'s operator: the largest hand on the wanted side (or the largest person)."""

    def __init__(self, side: str) -> None:
        self.side = side

    def update(self, skeletons: Sequence[Skeleton], t: float) -> Skeleton | None:
        return _largest(list(skeletons), self.side)


@dataclass
class _Samples:
    """What ``record`` has captured so far, and how it samples (see :func:`_sample`)."""

    label: str
    kind: str
    history: int
    every: int
    what: str
    rows: list[np.ndarray] = field(default_factory=list)
    frames_seen: int = 0
    tips: deque[np.ndarray] = field(init=False)

    def __post_init__(self) -> None:
        self.tips = deque(maxlen=self.history)

    def add(self, hand: Skeleton | None) -> bool:
        """Take one frame's operator; True when it gave a sample that was kept."""
        self.frames_seen += 1
        sample = None if hand is None else _sample(hand, self.kind, self.tips)
        if hand is None:
            self.tips.clear()  # a gap breaks the motion
        if sample is not None and self.frames_seen % self.every == 0:
            self.rows.append(sample)
            return True
        return False


def _capture(
    frames: Source,
    perception: Perception,
    samples: _Samples,
    *,
    max_samples: int | None,
    window: WindowSink | None,
) -> None:
    """Read frames into ``samples`` until the source ends, ``max_samples`` are kept or the
    window is closed."""
    with progress.task(f"{samples.label}: samples", total=max_samples) as bar:
        for frame in frames:
            hand = perception.step(frame).operator
            if samples.add(hand):
                bar.advance(frames=samples.frames_seen)
            if (
                window is not None
                and frame.image is not None
                and not _show(window, frame.image, hand, samples)
            ):
                break
            if max_samples is not None and len(samples.rows) >= max_samples:
                break


def _show(window: WindowSink, image: np.ndarray, hand: Skeleton | None, samples: _Samples) -> bool:
    """Draw what is being recorded; False when the viewer closed the window."""
    status = f"recording {samples.label}: {len(samples.rows)} samples" + (
        "" if hand else f" (no {samples.what})"
    )
    info = OverlayInfo(skeleton=hand, banner="LEARNING MODE", status=status)
    return window.write(draw_overlay(image, info)) is not False


def _write_samples(out: Path, samples: _Samples) -> str:
    """Append the samples to the dataset at ``out``; returns what was recorded, for the user."""
    from wigwag.learn.datasets import append_labelled_rows
    from wigwag.sources.datasets import append_body_pose_rows

    rows, label, seen = np.stack(samples.rows), samples.label, samples.frames_seen
    if samples.kind == "arm":
        append_body_pose_rows(out, label, rows)
        return f"recorded {len(rows)} poses of {label!r} from {seen} frames"
    label_id = append_labelled_rows(out, label, rows)
    return f"recorded {len(rows)} samples of {label!r} (label id {label_id}) from {seen} frames"


def _sample(hand: Skeleton, kind: str, tips: deque[np.ndarray]) -> np.ndarray | None:
    """One learning-mode sample, or None while a dynamic history is still filling (or, for
    an arm sample, while no arm joint is seen)."""
    from wigwag.features.arm_angles import ARM_JOINT_NAMES
    from wigwag.features.hand import takahashi_features
    from wigwag.features.sequence import history_features
    from wigwag.recognizers.hands import canonical_hand_points
    from wigwag.skeletons import BODY25, MP_HAND21, convert

    if kind == "arm":
        body = convert(hand, BODY25)
        xy = body.points[:, :2] * body.pixel_scale()  # one scale on both axes, as angles need
        arm = [BODY25.index(name) for name in ARM_JOINT_NAMES]
        return xy if np.isfinite(xy[arm]).all(axis=1).any() else None
    if kind == "static":
        return takahashi_features(canonical_hand_points(hand))
    tips.append(hand.points[MP_HAND21.index("index_finger_tip"), :2])
    if len(tips) < (tips.maxlen or 0):
        return None
    return history_features(np.stack(tips)[:, None, :]).reshape(-1)


def read_recording(path: Path) -> np.ndarray:
    """Frames (T, D) of a recording: an SFINGE3D sequence file, or a CSV with one row of
    feature values per frame (a header line is skipped)."""
    from wigwag.learn.sequences import read_sfinge3d_sequence

    if path.suffix.lower() == ".txt":
        return read_sfinge3d_sequence(path)
    text = read_user_text(path, what="recording", max_bytes=MAX_DATASET_BYTES)
    lines = [(number, line.split(",")) for number, line in enumerate(text.splitlines(), 1) if line.strip()]
    if lines and not _is_number(lines[0][1][0]):
        lines = lines[1:]
    rows: list[list[float]] = []
    for number, cells in lines:
        if rows and len(cells) != len(rows[0]):
            raise WigwagError(
                f"{path}:{number}: {len(cells)} values, where the first frame has {len(rows[0])}"
            )
        try:
            rows.append([float(cell) for cell in cells])
        except ValueError as err:
            raise WigwagError(f"{path}:{number}: a value is not a number: {err}") from err
    frames = np.array(rows, dtype=float)
    if frames.ndim != 2 or not len(frames):
        raise WigwagError(f"{path}: no frames (expected one row of numbers per frame)")
    return frames


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _largest(hands: list[Skeleton], side: str) -> Skeleton | None:
    """The largest hand on the wanted side (or the largest person: side "any")."""
    candidates = [h for h in hands if side == "any" or h.handedness == side]

    def area(hand: Skeleton) -> float:
        box = hand.bbox()
        return 0.0 if box is None else (box[2] - box[0]) * (box[3] - box[1])

    return max(candidates, key=area, default=None)


@_command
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
    from wigwag.recognizers.frame_spotting import FrameSpotter, is_frame_spotter
    from wigwag.recognizers.sequence import load_sequence_model
    from wigwag.recognizers.spotting import GestureSpotter

    frames = read_recording(recording)
    model = Path(resolve_model(model))
    labeller = None if labeller is None else Path(resolve_model(labeller))
    if is_frame_spotter(model):
        if labeller is not None:
            raise WigwagError(f"{model} is a frame spotter: it names gestures itself; drop --labeller")
        frame_spotter = FrameSpotter.load(model)
        if frame_spotter.n_features_in_ != frames.shape[1]:
            raise WigwagError(
                f"{recording}: {frames.shape[1]} values per frame, but {model} was trained on "
                f"{frame_spotter.n_features_in_}"
            )
        return _print_detections(frame_spotter.spot(frames), recording, len(frames), json_output)
    try:
        sizes = [int(w) for w in windows.split(",") if w.strip()]
    except ValueError:
        raise WigwagError(f"--windows must be comma-separated frame counts, got {windows!r}") from None
    lost = np.flatnonzero(~np.isfinite(frames).all(axis=1))
    if len(lost):  # a frame spotter takes lost frames; a sequence model cannot
        raise WigwagError(
            f"{recording}: frame {lost[0] + 1} holds a missing or infinite value, which the sequence "
            f"model {model.name} cannot take (a frame spotter, wigwag train ... --recordings, can)"
        )
    detector = load_sequence_model(model)
    named = None if labeller is None else load_sequence_model(labeller)
    for path, loaded in ((model, detector), (labeller, named)):
        wanted = getattr(loaded, "n_features_in_", None)
        if path is not None and wanted is not None and wanted != frames.shape[1]:
            raise WigwagError(
                f"{recording}: {frames.shape[1]} values per frame, but {path} was trained on {wanted}"
            )
    spotter = GestureSpotter(
        detector,
        labeller=named,
        windows=sizes,
        step=step,
        threshold=threshold,
    )
    return _print_detections(spotter.spot(frames), recording, len(frames), json_output)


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


def _print_evaluation(evaluation: Evaluation, *, title: str) -> None:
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


#: Every feature set a static hand model knows, for --features' help (made, so it cannot go stale).
_HAND_FEATURES = ", ".join(StaticHandClassifier.FEATURE_NAMES)


@_command
def train(
    data: Annotated[
        Path,
        typer.Argument(
            help="Landmark CSV (Takahashi, pose-kit) or sequences (.ts, SFINGE3D folder, history CSV)."
        ),
    ],
    out: Annotated[Path, typer.Option(help="Where to write the model (.npz).")],
    labels: Annotated[Path | None, typer.Option(help="Label-name file for id-labelled CSVs.")] = None,
    recognizer: Annotated[
        str,
        typer.Option(
            help="Static: mlp or knn. Sequences: hmm, fused_hmm, dtw, mlp, lstm, minirocket or ensemble."
        ),
    ] = "mlp",
    options: Annotated[
        Path | None, typer.Option(help="YAML of recognizer options, e.g. n_states: 9.")
    ] = None,
    features: Annotated[
        str,
        typer.Option(help=f"Hand poses: comma-separated feature sets ({_HAND_FEATURES})."),
    ] = "shape",
    split: Annotated[
        str, typer.Option(help="blocked (default), random, or all (train on every row).")
    ] = "blocked",
    threshold: Annotated[float, typer.Option(help="Below this top probability the answer is nothing.")] = 0.5,
    undersample: Annotated[
        bool, typer.Option("--undersample", help="Trim every class to the smallest.")
    ] = False,
    negatives: Annotated[
        Path | None,
        typer.Option(
            help="Negatives library (wigwag negatives build); default: the one it writes by default, "
            "else the shipped one (hand_negatives)."
        ),
    ] = None,
    no_negatives: Annotated[
        bool, typer.Option("--no-negatives", help="Train without a none class of negatives.")
    ] = False,
    keep_out: Annotated[
        list[str] | None,
        typer.Option(help="A negative class to leave out, by label or source:label (repeatable)."),
    ] = None,
    novelty: Annotated[
        float,
        typer.Option(
            help="Nothing for a hand farther from its class than this share of the class's "
            "held-out frames (0: off)."
        ),
    ] = DEFAULT_NOVELTY,
    spotting_window: Annotated[
        int,
        typer.Option(help="Sequences: train a spotting detector on windows of this many frames (0: off)."),
    ] = 0,
    recordings: Annotated[
        Path | None,
        typer.Option(
            help="Continuous recordings with ground truth (SFINGE3D Sequences_dev): train a frame "
            "spotter on them and on DATA's gestures. With a point-history CSV: a spotter of "
            "fingertip paths for run --dynamic, with the recordings' non-gesture motion between them."
        ),
    ] = None,
    still_label: Annotated[
        str,
        typer.Option(help="With --recordings and a point-history CSV: its still classes (Stop)."),
    ] = "",
    gestures: Annotated[
        str,
        typer.Option(
            help="Body poses: the classes to learn as gestures (comma-separated, Traffic_* patterns); "
            "default: every class not in --none."
        ),
    ] = "",
    none: Annotated[
        str,
        typer.Option(
            help="Body poses: classes that are no signal (Stand,Seated,Yoga_*) and must give nothing; "
            "default: every class not in --gestures."
        ),
    ] = "",
    json_summary: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
    save_keypoints: Annotated[
        Path | None,
        typer.Option(
            help="Photo folders: also write the hands found as a new keypoint CSV, to re-train "
            "without MediaPipe."
        ),
    ] = None,
) -> int:
    """Train a gesture model (hand poses, sequences or a spotter) or learn arm templates from
    body poses (a pose-kit body CSV or OpenPose JSON class folders, --out set.yaml); report
    held-out accuracy. A folder of photos, one sub-folder per gesture (photos/open/1.jpg),
    is run through MediaPipe Hands and trains a hand model as a keypoint CSV does."""
    from wigwag.learn.datasets import read_landmark_dataset
    from wigwag.learn.photos import is_photo_folder
    from wigwag.learn.sequence_training import is_sequence_dataset
    from wigwag.learn.sequences import is_sfinge3d_dictionary
    from wigwag.sources.datasets import is_body_pose_csv, is_pose_folder

    if is_body_pose_csv(data) or is_pose_folder(data):
        return _train_arms(data, out, options, split, gestures, none, json_summary, novelty)
    if gestures or none:
        raise WigwagError("--gestures and --none choose classes of body poses; DATA is not a body-pose file")
    static = _StaticOptions(
        recognizer, features, split, threshold, undersample, negatives, no_negatives, keep_out or [], novelty,
        json_summary,
    )  # fmt: skip
    if is_photo_folder(data) or (data.is_dir() and not is_sfinge3d_dictionary(data)):
        if recordings is not None:
            raise WigwagError(f"{data} is a photo folder; --recordings trains a spotter of sequences")
        if labels is not None:
            raise WigwagError(f"{data} is a photo folder: its folders name the labels; drop --labels")
        return _train_photos(data, out, static, save_keypoints)
    if save_keypoints is not None:
        raise WigwagError("--save-keypoints keeps the hands found in photos; DATA is not a photo folder")
    if recordings is not None and data.suffix.lower() == ".csv" and is_sequence_dataset(data):
        still = [label.strip() for label in still_label.split(",") if label.strip()]
        return _train_path_spotter(data, recordings, out, options, split, json_summary, still)
    if recordings is not None:
        return _train_spotter(data, recordings, out, options, split, json_summary)
    if is_sequence_dataset(data):
        return _train_sequences(data, out, labels, recognizer, options, split, json_summary, spotting_window)
    return _train_static(read_landmark_dataset(data, labels), out, static)


def _train_photos(data: Path, out: Path, static: _StaticOptions, save_keypoints: Path | None) -> int:
    from wigwag.learn.photos import check_new_keypoint_files, read_photo_dataset

    if save_keypoints is not None:
        check_new_keypoint_files(save_keypoints)  # before MediaPipe runs, not after
    photos = read_photo_dataset(data)
    if not static.json_summary:
        _print_photos(photos)
    if save_keypoints is not None:
        photos.save_keypoints(save_keypoints)
        if not static.json_summary:
            console.print(f"wrote the keypoints to {save_keypoints}", highlight=False)
    return _train_static(photos.dataset, out, static, photos=photos)


@dataclass(frozen=True)
class _StaticOptions:
    """``train``'s options for a static hand model (the same for a keypoint CSV and photos)."""

    recognizer: str
    features: str
    split: str
    threshold: float
    undersample: bool
    negatives: Path | None
    no_negatives: bool
    keep_out: list[str]
    novelty: float
    json_summary: bool


def _train_static(
    dataset: LandmarkDataset, out: Path, o: _StaticOptions, *, photos: PhotoDataset | None = None
) -> int:
    from wigwag.learn.negatives import file_digest
    from wigwag.learn.training import train_model

    library, library_path = _negatives_library(o.negatives, o.no_negatives)
    # A photo folder copied from a library source is that source: its rows must not be negatives.
    own = [file_digest(Path(dataset.source))] if photos is not None and library is not None else []
    result = train_model(
        dataset,
        split=o.split,
        recognizer=o.recognizer,
        features=[f.strip() for f in o.features.split(",") if f.strip()],
        threshold=o.threshold,
        undersample=o.undersample,
        negatives=library,
        keep_out=o.keep_out,
        exclude_sources=own,
        library_name=None if library_path is None else str(library_path),
        novelty=o.novelty or None,
    )
    split = o.split
    summary = result.summary(dataset, split)
    if photos is not None:
        summary["photos"] = photos.summary()
    path = result.model.save(out, trained_on=summary)
    if o.json_summary:
        console.print_json(json.dumps({**summary, "model": str(path)}))
        return 0
    counts = ", ".join(f"{k} {v}" for k, v in summary["train_counts"].items())
    known = [c for c in summary["classes"] if c not in result.model.none_labels]
    extra = " and 'none'" if len(known) < len(summary["classes"]) else ""
    console.print(f"[bold]{len(known)} classes[/bold]{extra} (training rows: {counts})", highlight=False)
    _print_negatives(result.negatives, library_path, o.no_negatives)
    console.print(f"split {split}: {summary['train_rows']} train / {summary['test_rows']} test rows; "
                  f"fit in {summary['fit_seconds']:.2f} s", highlight=False)  # fmt: skip
    if result.evaluation is not None and result.top1 is not None:
        _print_evaluation(result.evaluation, title=f"held-out rows ({split} split)")
        console.print(f"top-1 accuracy without the open-set threshold: {result.top1.accuracy:.4f}")
    console.print(f"wrote {path}", highlight=False)
    return 0


def _print_photos(photos: PhotoDataset, shown: int = 3) -> None:
    table = Table(title=f"photos in {Path(photos.dataset.source).name}/")
    for column in ("label", "photos", "hands found"):
        table.add_column(column, justify="left" if column == "label" else "right")
    for label, count in photos.photos.items():
        table.add_row(label, str(count), str(photos.hands[label]))
    console.print(table)
    total = photos.total_photos
    if not photos.no_hand:
        console.print(f"a hand was found in each of the {total} photos", highlight=False)
    else:
        more = ", the first:" if len(photos.no_hand) > shown else ":"
        console.print(f"no hand found in {len(photos.no_hand)} of {total} photos{more}", highlight=False)
        for path in photos.no_hand[:shown]:
            console.print(f"  {path}", highlight=False, soft_wrap=True)
    if photos.unreadable:
        more = ", the first:" if len(photos.unreadable) > shown else ":"
        console.print(f"{len(photos.unreadable)} files could not be read{more}", highlight=False)
        for path, why in photos.unreadable[:shown]:
            console.print(f"  {path}: {why}", highlight=False, soft_wrap=True)


def _negatives_library(path: Path | None, off: bool) -> tuple[NegativeLibrary | None, Path | None]:
    """The library ``train`` uses: none with --no-negatives, the given one, or the default:
    the user's own when built, else the shipped one (a checkout without either trains
    without: no error)."""
    from wigwag.learn.negatives import NegativeLibrary, default_library

    if off:
        if path is not None:
            raise WigwagError("--negatives and --no-negatives contradict each other")
        return None, None
    if path is not None and str(path) == NEGATIVES_LIBRARY and not path.exists():
        path = shipped_negatives() or path
    if path is not None:
        return NegativeLibrary.load(path), path
    found = default_library()
    return (None, None) if found is None else found


def _print_negatives(selection: Any, path: Path | None, off: bool) -> None:
    from wigwag.learn.negatives import default_library_path

    if selection is None:
        why = (
            "--no-negatives" if off else f"no library at {default_library_path()}; see wigwag negatives build"
        )
        console.print(
            f"negatives: none ({why}); unknown hand shapes rely on the threshold alone", highlight=False
        )
        return
    shipped = path is not None and path == shipped_negatives()
    library = f"the shipped library ({default_library_path()} is not built)" if shipped else str(path)
    console.print(
        f"negatives: {len(selection.points)} rows of {len(selection.classes)} classes as 'none', "
        f"from {library} ({selection.library_rows} rows)",
        highlight=False,
    )
    if selection.dropped_sources:
        console.print(f"  left out as the training data's own file: {', '.join(selection.dropped_sources)}")
    if selection.dropped_own:
        own = ", ".join(f"{name} (~{'/'.join(c)})" for name, c in selection.dropped_own.items())
        console.print(f"  dropped as the model's own shapes: {own}", highlight=False)
    if selection.kept_out:
        console.print(f"  kept out by name: {', '.join(selection.kept_out)}", highlight=False)


def _train_sequences(
    data: Path,
    out: Path,
    labels: Path | None,
    recognizer: str,
    options: Path | None,
    split: str,
    as_json: bool,
    spotting_window: int = 0,
) -> int:
    from wigwag.learn.sequence_training import load_recognizer_options, train_sequences
    from wigwag.learn.sequences import read_sequence_dataset

    dataset = read_sequence_dataset(data, labels)
    result = train_sequences(
        dataset,
        recognizer=recognizer,
        split=split,
        spotting_window=spotting_window,
        **load_recognizer_options(options, recognizer),
    )
    summary = result.summary(dataset, split)
    path = result.model.save(out)
    if as_json:
        console.print_json(json.dumps({**summary, "model": str(path)}))
        return 0
    counts = ", ".join(f"{k} {v}" for k, v in summary["train_counts"].items())
    console.print(
        f"[bold]{len(summary['classes'])} classes[/bold] (training sequences: {counts})", highlight=False
    )
    console.print(
        f"{recognizer}, split {split}: {summary['train_rows']} train / {summary['test_rows']} "
        f"test sequences; fit in {summary['fit_seconds']:.2f} s",
        highlight=False,
    )
    if result.evaluation is not None:
        _print_evaluation(result.evaluation, title=f"held-out sequences ({split} split)")
    console.print(f"wrote {path}", highlight=False)
    return 0


def _patterns(text: str) -> list[str]:
    return [p.strip() for p in text.split(",") if p.strip()]


def _train_arms(
    data: Path,
    out: Path,
    options: Path | None,
    split: str,
    gestures: str,
    none: str,
    json_summary: bool,
    novelty: float,
) -> int:
    """Arm gestures from labelled body poses: seed 000 templates (``--out set.yaml``) or a
    trained arm classifier with an open set (``--out model.npz``)."""
    from wigwag.features.arm_angles import pose_arm_angles, pose_arm_points
    from wigwag.learn.arms import train_arm_classifier
    from wigwag.learn.templates import TemplateOptions, gesture_set_yaml, train_templates
    from wigwag.learn.training import split_labels
    from wigwag.recognizers.arm_classifier import ArmPoseClassifier
    from wigwag.sources.datasets import read_body_poses

    suffix = out.suffix.lower()
    if suffix not in (".yaml", ".yml", ".npz"):
        raise WigwagError(
            f"body poses train a gesture set (--out set.yaml) or an arm classifier (--out model.npz), "
            f"not {out.name}"
        )
    dataset = read_body_poses(data)
    train_rows, test_rows = split_labels(dataset.labels, split)
    if split == "all":
        test_rows = np.zeros(0, dtype=int)
    patterns = {"gestures": _patterns(gestures), "none": _patterns(none)}
    result: ArmScores
    if suffix == ".npz":
        settings = load_options(options, ArmPoseClassifier, name="arm classifier options") if options else {}
        settings.setdefault("novelty", novelty or None)
        ArmPoseClassifier(**settings).validate()  # bad options are a clear error before any work
        convention = str(settings.get("angles", "image"))
        points = pose_arm_points(dataset.layout, dataset.points, convention, dataset.world)
        trained = train_arm_classifier(points, dataset.labels, train_rows, test_rows, **patterns, **settings)
        assert trained.model is not None
        trained.model.save(out, trained_on={**trained.summary(), "source": str(data), "split": split})
        result, counts = trained, {}
    else:
        template_settings = TemplateOptions(
            **(load_options(options, TemplateOptions, name="template options") if options else {})
        )
        learnt = train_templates(
            pose_arm_angles(dataset.layout, dataset.points, template_settings.angles, dataset.world),
            dataset.labels, train_rows, test_rows, **patterns,
            options=template_settings,
        )  # fmt: skip
        header = [
            f"Learnt by wigwag train from {data.name} ({split} split: {learnt.train_rows} training rows).",
            f"Gestures: {', '.join(learnt.gestures)}.",
            f"No signal (must give nothing): {', '.join(learnt.none_classes) or 'none given'}.",
        ]
        text = gesture_set_yaml(
            learnt.templates,
            description=f"Arm templates learnt from {data.name}",
            header=header,
            margin=template_settings.margin,
            angles=template_settings.angles,
        )
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
        result, counts = learnt, dict(Counter(t.name for t in learnt.templates))
    # What run would refuse or ignore, asked of the function run asks (with its defaults).
    needs = run_needs(PipelineSpec.of(gestures=str(out)))
    if json_summary:
        console.print_json(
            json.dumps({**result.summary(), "split": split, "out": str(out), "run_needs": needs})
        )
        return 0
    _print_arm_scores(result, split, counts)
    if result.dropped_rows:
        console.print(
            f"{result.dropped_rows} training rows miss an arm joint and were left out", highlight=False
        )
    what = f"{sum(counts.values())} templates" if counts else "an arm classifier"
    console.print(
        f"wrote {out}: {what} for {len(result.gestures)} gestures (use it with wigwag run --gestures {out})",
        highlight=False,
    )
    if needs:
        # Not broken at the console's width, as errors are not: the paths stay whole.
        console.print(f"to run it, wigwag run --gestures {out} still needs:", highlight=False, soft_wrap=True)
        for need in needs:
            console.print(f"  - {need}", highlight=False, soft_wrap=True)
    return 0


def _print_arm_scores(result: ArmScores, split: str, templates: dict[str, int]) -> None:
    if not result.test_rows:
        return
    table = Table(title=f"held-out rows ({split} split)")
    columns = ("class", "kind", *(["templates"] if templates else []), "test rows", "right", "answers")
    for column in columns:
        table.add_column(column, justify="right" if column in ("templates", "test rows", "right") else "left")
    for name, row in result.per_class.items():
        right = "" if row["accuracy"] is None else f"{row['accuracy']:.3f}"
        answers = ", ".join(f"{k} {v}" for k, v in row["answers"].items())
        kind = "gesture" if name in result.gestures else "none"
        modes = [str(templates.get(name, ""))] if templates else []
        table.add_row(name, kind, *modes, str(row["rows"]), right, answers)
    console.print(table)
    nothing = f"; none classes answered nothing: {result.none_accuracy:.3f}" if result.none_classes else ""
    console.print(
        f"gestures named right: {result.gesture_accuracy:.3f} (mean over classes){nothing}", highlight=False
    )


def _train_spotter(
    data: Path, recordings: Path, out: Path, options: Path | None, split: str, as_json: bool
) -> int:
    from wigwag.learn.sequences import read_sequence_dataset, read_sfinge3d_recordings
    from wigwag.learn.spotting import held_apart_recordings, score_recordings, spotter_training_streams

    spotter = _frame_spotter({}, options)  # a bad option is refused before the data is read
    dictionary = read_sequence_dataset(data)
    train_on, test_on = held_apart_recordings(read_sfinge3d_recordings(recordings), split)
    streams, labels = spotter_training_streams(dictionary, train_on, none_label=spotter.none_label)
    started = time.perf_counter()
    spotter.fit(streams, labels)
    seconds = time.perf_counter() - started
    summary: dict[str, Any] = {
        "classes": [str(c) for c in spotter.classes_],
        "recordings_folder": str(recordings.resolve()),
        "train_recordings": [r.name for r in train_on],
        "test_recordings": [r.name for r in test_on],
        "dictionary_gestures": len(dictionary.labels),
        "fit_seconds": round(seconds, 2),
    }
    if test_on:
        found = [spotter.spot(r.frames) for r in progress.track(test_on, "held-apart recordings")]
        summary["held_apart"] = score_recordings(found, test_on)
    headline = (
        f"[bold]frame spotter[/bold]: {len(spotter.classes_) - 1} gestures and {spotter.none_label}, "
        f"{len(train_on)} recordings + {len(dictionary.labels)} isolated gestures; fit in {seconds:.1f} s"
    )
    return _save_spotter(spotter, summary, out, as_json, headline, f"{len(test_on)} held-apart recordings")


def _frame_spotter(defaults: dict[str, Any], options: Path | None) -> FrameSpotter:
    """A frame spotter of ``defaults`` overridden by an options file; errors name the file."""
    from wigwag.recognizers.frame_spotting import FrameSpotter

    chosen = defaults | (
        {} if options is None else load_options(options, FrameSpotter, name="frame spotter options")
    )
    spotter = FrameSpotter(**chosen)
    try:
        spotter.validate()
    except ConfigError as err:
        raise ConfigError(f"{options or 'frame spotter options'}: {err}") from err
    return spotter


def _save_spotter(
    spotter: FrameSpotter, summary: dict[str, Any], out: Path, as_json: bool, headline: str, held_apart: str
) -> int:
    """Write a trained spotter with its summary, and say what was trained and how it scored."""
    path = spotter.save(out, trained_on=summary)
    if as_json:
        console.print_json(json.dumps({**summary, "model": str(path)}))
        return 0
    console.print(headline, highlight=False)
    if "held_apart" in summary:
        _print_spotting(summary["held_apart"], title=held_apart)
    console.print(f"wrote {path}", highlight=False)
    return 0


#: Point-history rows slide one frame at a time: every 4th row keeps the paths (the rest
#: come back as chained continuations) and quarters the training time.
_PATH_ROW_STEP = 4


def _train_path_spotter(
    data: Path,
    recordings: Path,
    out: Path,
    options: Path | None,
    split: str,
    as_json: bool,
    still_labels: list[str],
) -> int:
    """A frame spotter of fingertip paths: DATA's gestures between real non-gesture motion
    (see :mod:`wigwag.learn.path_spotting`), scored on held-out rows and held-apart recordings."""
    from wigwag.learn.path_spotting import non_gesture_motion, path_spotter_recordings, sfinge3d_tip_scale
    from wigwag.learn.sequences import read_point_history_csv, read_sfinge3d_recordings
    from wigwag.learn.spotting import held_apart_recordings, score_recordings, spotter_training_streams
    from wigwag.learn.training import split_labels

    # Kazuhito's gestures last 16 frames: a run of 12 (the Leap default) misses many.
    spotter = _frame_spotter({"features": "path", "min_frames": 8}, options)
    history = read_point_history_csv(data)
    train_rows, test_rows = split_labels(history.labels, split)
    train_on, test_on = held_apart_recordings(read_sfinge3d_recordings(recordings), split)
    unknown = sorted(set(still_labels) - {str(n) for n in history.labels})
    if unknown:
        raise WigwagError(f"--still-label {', '.join(unknown)}: not a class of {data}")
    scale = sfinge3d_tip_scale(train_on, history.subset(train_rows), still_labels=still_labels)
    motion = non_gesture_motion(train_on, scale=scale)
    rng = np.random.default_rng(0 if spotter.random_state is None else spotter.random_state)
    streams, labels = spotter_training_streams(
        None, path_spotter_recordings(history, train_rows[::_PATH_ROW_STEP], motion, rng=rng),
        none_label=spotter.none_label,
    )  # fmt: skip
    started = time.perf_counter()
    spotter.fit(streams, labels)
    seconds = time.perf_counter() - started
    dynamic = [str(c) for c in spotter.classes_ if c != spotter.none_label and c not in still_labels]
    summary: dict[str, Any] = {
        "classes": [str(c) for c in spotter.classes_],
        "still_labels": still_labels,
        "recordings_folder": str(recordings.resolve()),
        "train_recordings": [r.name for r in train_on],
        "test_recordings": [r.name for r in test_on],
        "leap_to_image_scale": round(scale, 6),
        "train_rows": len(train_rows),
        "fit_seconds": round(seconds, 2),
    }
    if test_on and split != "all":
        tests = path_spotter_recordings(
            history, test_rows, non_gesture_motion(test_on, scale=scale),
            rng=np.random.default_rng(1), chain=1, name="held-out stream",
        )  # fmt: skip
        spotted = [spotter.spot(r.frames) for r in progress.track(tests, "held-out streams")]
        summary["held_apart"] = score_recordings(spotted, tests, only=dynamic)
    headline = (
        f"[bold]fingertip-path spotter[/bold]: {', '.join(dynamic)}; {len(train_rows)} rows between the "
        f"non-gesture motion of {len(train_on)} recordings (scale {scale:.3g}); fit in {seconds:.1f} s"
    )
    return _save_spotter(
        spotter, summary, out, as_json, headline, "held-out rows between held-apart recordings' motion"
    )


def _print_spotting(score: dict[str, Any], *, title: str) -> None:
    rate, false = score["detection_rate"], score["false_per_gesture"]
    console.print(
        f"{title}: {score['detected']} of {score['gestures']} gestures detected "
        f"({0.0 if rate is None else rate:.3f}), {score['false_detections']} false detections "
        f"({0.0 if false is None else false:.3f} per true gesture)",
        highlight=False,
    )


@_command
def eval_(
    data: Annotated[Path, typer.Argument(help="Landmark or sequence dataset, or a recorded session (bag).")],
    model: Annotated[
        Path | None, typer.Option(help="A model written by wigwag train (.npz); not with --open-set.")
    ] = None,
    labels: Annotated[Path | None, typer.Option(help="Label-name file for id-labelled CSVs.")] = None,
    split: Annotated[
        str, typer.Option(help="blocked: score the test rows; random; all: every row.")
    ] = "blocked",
    report: Annotated[
        Path | None, typer.Option(help="Folder for report.html, confusion.png, report.json.")
    ] = None,
    json_output: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    open_set: Annotated[
        bool,
        typer.Option(
            "--open-set",
            help="Leave classes out of training in turn; report their false accepts and known accuracy.",
        ),
    ] = False,
    group_size: Annotated[int, typer.Option(help="--open-set: classes left out per model.")] = 1,
    negatives: Annotated[
        Path | None, typer.Option(help="--open-set: negatives library (default: as for train).")
    ] = None,
    no_negatives: Annotated[
        bool, typer.Option("--no-negatives", help="--open-set: train without negatives.")
    ] = False,
    novelty: Annotated[float, typer.Option(help="--open-set: as for train (0: off).")] = DEFAULT_NOVELTY,
) -> int:
    """Score a model on a dataset: per-class precision/recall, confusion, false accepts.

    On a recorded session (a bag) the model's gesture per frame is compared with the one the
    recording recognised: agreement with that run, not accuracy against ground truth.
    With --open-set no model is given: classes are left out of training in turn, and each
    model (blocked split, negatives from other sources only) is scored on the left-out rows."""
    from wigwag.learn.datasets import read_landmark_dataset
    from wigwag.learn.metrics import evaluate
    from wigwag.learn.report import Example, misclassified, report_meta, write_report
    from wigwag.learn.sequence_training import evaluate_sequences, is_sequence_dataset
    from wigwag.learn.sequences import read_sequence_dataset
    from wigwag.learn.training import evaluate_model, hand_examples, split_labels, split_rows
    from wigwag.recognizers.frame_spotting import is_frame_spotter
    from wigwag.recognizers.hands import HandGestureRecognizer
    from wigwag.recognizers.oriented_hand import OrientedHandClassifier
    from wigwag.recognizers.sequence import load_sequence_model
    from wigwag.ros.bag import is_bag, read_session, score_session
    from wigwag.sources.datasets import is_body_pose_csv, is_pose_folder, read_body_poses

    if open_set:
        if model is not None:
            raise WigwagError("--open-set trains its own models; leave out --model")
        return _eval_open_set(data, labels, group_size, negatives, no_negatives, novelty or None, json_output)
    if model is None:
        raise WigwagError("give --model (a model written by wigwag train), or --open-set")
    model = Path(resolve_model(model))
    top1: float | None = None
    rows: Sized
    examples: Callable[[], list[Example]]
    scored = split
    if is_body_pose_csv(data) or is_pose_folder(data):
        stage = arm_recognizer(model)
        poses = read_body_poses(data)
        _, rows = split_labels(poses.labels, split)
        world = None if poses.world is None else poses.world[rows]
        said, scores = stage.decision(poses.layout, poses.points[rows], world)
        # Classes the model does not know (its none classes among them) must say nothing.
        evaluation = evaluate(poses.labels[rows].tolist(), said.tolist(), known=stage.classes_)
        examples = functools.partial(
            misclassified, evaluation, rows, where=lambda row: f"{data.name} row {row}", confidence=scores
        )
    elif is_frame_spotter(model):
        return _eval_spotter(data, model, json_output)
    elif is_bag(data):
        if split == "random":
            raise WigwagError(f"{data}: --split random does not apply to a recording: every frame is scored")
        session = read_session(data)
        recognizer = HandGestureRecognizer.from_spec(str(model))
        evaluation = score_session(session, recognizer, known=recognizer.classes_)
        rows = range(len(session.frames))
        # Against the recorded run, not a training set: no rows are held out.
        scored = f"all {len(rows)} recorded frames"
        examples = functools.partial(misclassified, evaluation, rows, where=lambda row: f"frame {row}")
    elif is_sequence_dataset(data):
        sequences = read_sequence_dataset(data, labels)
        _, rows = split_labels(sequences.labels, split)
        sequence_model = load_sequence_model(model)
        per_frame = sequences.sequences()[0].shape[1] if len(sequences.labels) else None
        trained_on = getattr(sequence_model, "n_features_in_", None)
        if per_frame is not None and trained_on is not None and per_frame != trained_on:
            raise WigwagError(
                f"{data}: {per_frame} value{'' if per_frame == 1 else 's'} per frame, but {model} "
                f"was trained on {trained_on}"
            )
        evaluation = evaluate_sequences(sequence_model, sequences, rows=rows)
        examples = functools.partial(misclassified, evaluation, rows, where=lambda row: f"sequence {row}")
    else:
        # Either hand model format (a plain one, or the canned set's oriented one), as run loads it.
        classifier = HandGestureRecognizer.from_spec(model).classifier
        if not isinstance(classifier, StaticHandClassifier | OrientedHandClassifier):
            raise WigwagError(f"{model}: not a hand model")
        dataset = read_landmark_dataset(data, labels)
        _, rows = split_rows(dataset, split)
        evaluation = evaluate_model(classifier, dataset, rows=rows)
        top1 = evaluate_model(classifier, dataset, rows=rows, open_set=False).accuracy
        examples = functools.partial(hand_examples, classifier, dataset, rows=rows, evaluation=evaluation)
    if report is not None:
        command = f"wigwag eval {data} --model {model} --split {split}"
        command += f" --labels {labels}" if labels is not None else ""
        meta = report_meta(
            command=f"{command} --report {report}",
            dataset=data,
            model=model,
            split=scored,
            rows=len(rows),
            when=datetime.now().astimezone(),
        )
        write_report(evaluation, report, title=f"{model.name} on {data.name}", meta=meta, examples=examples())
    if json_output:
        console.print_json(json.dumps({**evaluation.as_dict(), "top1_accuracy": top1, "split": scored}))
    else:
        _print_evaluation(evaluation, title=f"{model.name} on {data.name} ({scored})")
        if top1 is not None:
            console.print(f"top-1 accuracy without the open-set threshold: {top1:.4f}")
        if report is not None:
            console.print(f"wrote {report}/report.html", highlight=False)
    return 0


def _eval_spotter(data: Path, model: Path, as_json: bool) -> int:
    """Score a frame spotter on recordings by the SFINGE3D rule: all, static and dynamic."""
    from wigwag.learn.sequences import SFINGE3D_DYNAMIC, read_sfinge3d_recordings
    from wigwag.learn.spotting import score_recordings
    from wigwag.recognizers.frame_spotting import FrameSpotter

    spotter = FrameSpotter.load(model)
    recordings = read_sfinge3d_recordings(data)
    trained_on = spotter.meta_.get("trained_on")
    trained_on = trained_on if isinstance(trained_on, dict) else {}
    same_folder = trained_on.get("recordings_folder") == str(data.resolve())
    seen = [r.name for r in recordings if same_folder and r.name in trained_on.get("train_recordings", [])]
    found = [spotter.spot(r.frames) for r in progress.track(recordings, "recordings spotted")]
    dynamic = [g for g in spotter.classes_ if g in SFINGE3D_DYNAMIC]
    static = [g for g in spotter.classes_ if g != spotter.none_label and g not in SFINGE3D_DYNAMIC]
    scores: dict[str, Any] = {
        "all": score_recordings(found, recordings),
        "dynamic": score_recordings(found, recordings, only=dynamic),
        "static": score_recordings(found, recordings, only=static),
        "recordings": len(recordings),
        "recordings_seen_in_training": seen,
    }
    if as_json:
        console.print_json(json.dumps(scores))
        return 0
    for part in ("all", "dynamic", "static"):
        _print_spotting(scores[part], title=f"{part} gestures")
    if seen:
        console.print(
            f"[yellow]{len(seen)} of these recordings were used to train {model.name}[/yellow]: "
            "their figures are not on unseen data",
            highlight=False,
        )
    return 0


def _eval_open_set(
    data: Path,
    labels: Path | None,
    group_size: int,
    negatives: Path | None,
    off: bool,
    novelty: float | None,
    as_json: bool,
) -> int:
    from wigwag.learn.datasets import read_landmark_dataset
    from wigwag.learn.open_set import open_set_protocol

    if group_size < 1:
        raise WigwagError(f"--group-size must be at least 1, got {group_size}")
    dataset = read_landmark_dataset(data, labels)
    library, library_path = _negatives_library(negatives, off)
    classes = len(set(dataset.labels.tolist()))
    models = -(-classes // group_size) + 1  # the groups, and the closed-set model of every class
    with progress.task("open-set models", total=models) as bar:
        started: list[str] = []

        def step(description: str) -> None:
            # Called as each model starts: the one before it is done.
            bar.advance(1 if started else 0, model=description)
            started.append(description)

        result = open_set_protocol(dataset, library, group_size=group_size, progress=step, novelty=novelty)
        bar.advance(1)
    result["negatives_library"] = None if library_path is None else str(library_path)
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
    if library is None:
        console.print("no negatives library was used (see wigwag negatives build)", highlight=False)
    return 0


negatives_app = typer.Typer(
    no_args_is_help=True, help="Negatives: hand shapes that are none of a model's gestures."
)
app.add_typer(negatives_app, name="negatives")


@functools.partial(_command, on=negatives_app)
def build(
    out: Annotated[
        Path | None, typer.Option(help="Library to write (.npz); default: where wigwag train looks.")
    ] = None,
    sources: Annotated[
        list[Path] | None,
        typer.Option(
            "--from",
            help="A landmark CSV or a folder of photo class folders (repeatable); "
            "default: the hand datasets of ../shared/data.",
        ),
    ] = None,
    json_output: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> int:
    """Build a negatives library: labelled hands from other datasets, for a 'none' class."""
    from wigwag.learn.negatives import build_negatives, default_library_path, default_negative_sources

    paths = list(sources or default_negative_sources())
    if not paths:
        raise WigwagError("no shared data folder found (set WIGWAG_DATA); give the sources with --from")
    library = build_negatives(paths)
    path = library.save(out or default_library_path())
    summary = {
        "library": str(path),
        "rows": len(library),
        "sources": [s.as_dict() for s in library.sources],
        "classes": len(set(library.class_names().tolist())),
    }
    if json_output:
        console.print_json(json.dumps(summary))
        return 0
    for s_ in library.sources:
        console.print(f"  {s_.name}: {s_.rows} hands ({s_.kind}, {s_.path})", highlight=False)
    console.print(f"wrote {path}: {len(library)} hands of {summary['classes']} classes", highlight=False)
    return 0


bag_app = typer.Typer(no_args_is_help=True, help="Recorded sessions (ROS 2 bags): repair.")
app.add_typer(bag_app, name="bag")


def _bag_command(func: Callable[..., int]) -> Callable[..., int]:
    return _command(func, on=bag_app)


@_bag_command
def reindex(
    bag: Annotated[Path, typer.Argument(help="A bag folder (or .mcap file), e.g. one left by a killed run.")],
) -> int:
    """Repair a bag in place (one left by a killed run, say) so that every tool opens it.

    Rewrites its MCAP complete (summary, footer) and its metadata.yaml, keeping every
    complete record; a bag that needs nothing is left alone."""
    from wigwag.ros import bagdir

    repair = bagdir.reindex(bag)
    if not repair.rewritten:
        console.print(f"{bag} is complete ({repair.messages} messages); nothing to repair", highlight=False)
        return 0
    for problem in repair.problems:
        console.print(f"  repaired: {problem}", highlight=False)
    lost = f"; {repair.lost_bytes} unreadable bytes dropped" if repair.lost_bytes else ""
    console.print(f"reindexed {bag}: {repair.messages} messages kept{lost}", highlight=False)
    return 0


def _verbose(argv: Sequence[str]) -> bool:
    """``--verbose`` (or ``-v``) before the command, or ``WIGWAG_DEBUG`` set. The program's
    own options take no value, so they are the arguments before the first that is not one."""
    own = itertools.takewhile(lambda argument: argument.startswith("-"), argv)
    return bool(os.environ.get("WIGWAG_DEBUG")) or any(a in ("--verbose", "-v") for a in own)


class _StderrNow(logging.Handler):
    """Writes each message to ``sys.stderr`` as it is then: while progress bars are drawn,
    rich's stand-in for it, which prints the message above the bars instead of into them
    (a handler holding the stream it was made with wrote into the bar's line)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            sys.stderr.write(self.format(record) + "\n")
            sys.stderr.flush()
        except Exception:
            self.handleError(record)


def main() -> None:
    # The libraries' own lines on stderr stay off the terminal unless asked for (decided
    # before the command line is parsed, before anything loads them).
    with native_chatter_filtered(enabled=not _verbose(sys.argv[1:])):
        logging.basicConfig(
            level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s", handlers=[_StderrNow()]
        )
        # SIGTERM and SIGHUP (systemd, docker stop, kill, a closed terminal) end a command as
        # Ctrl-C does, through the code that stops the robot.
        with stop_on_signals():
            app()
