"""``wigwag run``, ``replay``, ``demo`` and ``explore``: a pipeline (or the exploration
scenario) driving a robot, and the summary of what it did."""

from __future__ import annotations

import itertools
import json
import os
import tempfile
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
import typer
from rich.table import Table
from rich.text import Text

from wigwag.app import build_pipeline, recognizer_vocabulary
from wigwag.cli.flags import print_spec, spec_command
from wigwag.cli.options import JsonSummary
from wigwag.cli.program import check_outputs, command, console, errors, naming, need_display
from wigwag.errors import WigwagError
from wigwag.latency import LabelledOnset, load_onsets, summary_rows
from wigwag.output_paths import prepare_output
from wigwag.pipeline import FrameSink, RunSummary, StageTap
from wigwag.robots.base import Described, RendersTrajectory
from wigwag.robots.kinds import robot_capabilities
from wigwag.robots.options import build_robot
from wigwag.sidecars import foxglove_view, guard_beside
from wigwag.sources import PacedSource, Source, open_source
from wigwag.spec import PipelineSpec, apply_flags, flag_fields, replay_spec
from wigwag.video import VideoSink
from wigwag.viz import WindowSink, event_contact_sheet

if TYPE_CHECKING:
    from wigwag.bags.writer import BagRecorder
    from wigwag.nodes.guard_process import GuardProcess
    from wigwag.robots import Robot

__all__ = ["demo", "explore", "replay", "run"]

Onsets = Annotated[
    Path | None,
    # One line of help: the whole format is in docs/latency.md (benchmarks/labels/onsets.yaml's).
    typer.Option(help="Time events from labelled onsets (YAML)."),
]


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
    for label, said in summary_rows(data["latency"]):
        table.add_row(label, said)
    if wrote:
        table.add_row("wrote", Text(wrote, overflow="fold"))  # a long path folds, never "…"
    console.print(table)


def _labelled_onsets(path: Path | None, spec: PipelineSpec) -> tuple[LabelledOnset, ...]:
    """``--onsets``' labels of the run's source, checked against its recognizer's gestures."""
    if path is None or spec.source.source is None:
        return ()
    recognizer = spec.recognizer
    named = recognizer.hands if recognizer.hands is not None else recognizer.gestures
    return load_onsets(path, spec.source.source, gesture_set=named, classes=recognizer_vocabulary(spec))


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


@command
@spec_command("run")
def run(
    *,
    spec: PipelineSpec,
    json_summary: JsonSummary = False,
    onsets: Onsets = None,
) -> int:
    """Recognise gestures in SOURCE and drive a robot with them."""
    source, sinks_spec = spec.source, spec.sinks
    if source.source is None:
        raise WigwagError("--source is required (or source.source in --config)")
    if sinks_spec.show:
        need_display("run without --show, and write the annotated video with --save run.mp4 to watch it")
    check_outputs(spec)
    labelled = _labelled_onsets(onsets, spec)
    # Made first, so that an existing bag or a port in use is refused before anything runs.
    taps: list[StageTap] = []
    recorder = None
    if sinks_spec.record is not None:
        from wigwag.bags import BagRecorder  # Cyclone DDS messages: only when recording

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
            pipeline.outputs = replace(pipeline.outputs, onsets=labelled)
            _wait_for_guard(guard, pipeline.actuation.robot)
            handed_over = True
            try:
                summary = pipeline.run(max_frames=source.max_frames)
            finally:
                for sink in sinks:
                    sink.close()
            _write_trajectory(pipeline.actuation.robot, sinks_spec.trajectory, summary)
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


def _write_trajectory(robot: object, path: Path | None, summary: RunSummary) -> bool:
    """Draw the robot's trajectory into ``path`` if it has one to draw; whether it did."""
    if path is None or not isinstance(robot, RendersTrajectory):
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    robot.render_trajectory_png(path, title="robot trajectory", events=summary.events)
    return True


@command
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
    json_summary: JsonSummary = False,
) -> int:
    """Re-run recognition and control on a recorded session's keypoints, with the pipeline
    spec it was recorded with (unless --config gives another) and the options given."""
    from wigwag.bags import read_session
    from wigwag.learn.agreement import commands_from_log, compare_commands
    from wigwag.recorded_files import confine_recorded_files
    from wigwag.sources.bag import BagSource

    session = read_session(bag)
    recorded = session.header.get("spec")
    if isinstance(recorded, dict) and not from_config:
        # What the bag names is confined to its folder; what the user names is theirs.
        given = flag_fields("replay", flags_given)
        confined = confine_recorded_files(replay_spec(recorded, where=str(bag)), bag, given=given)
        spec = apply_flags(confined, "replay", flags_given)
    if print_config:
        print_spec(spec)
        return 0
    check_outputs(spec)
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


@command
def explore(
    world: Annotated[
        str, typer.Option("--robot-world", "--world", help="An unknown world: name (explore_rooms) or YAML.")
    ] = "explore_rooms",
    script: Annotated[
        str,
        typer.Option(help="The operator's pointings, repeated: left, right, ahead, back or radians."),
    ] = "left,ahead,right,ahead",
    max_time: Annotated[float, typer.Option(help="Simulated seconds at most.")] = 900.0,
    out: Annotated[Path | None, typer.Option(help="Write the map with the robot's path here (PNG).")] = None,
    gif: Annotated[Path | None, typer.Option(help="Write an animation of the run here (.gif).")] = None,
    json_output: JsonSummary = False,
) -> int:
    """Pointing to explore, in the simulator: the operator points, the robot explores that way.

    The robot asks, the operator points, the robot explores the frontier that pointing
    picks, until the map has no frontier left."""
    from wigwag.robots.sim import SimRobot
    from wigwag.robots.sim_render import write_frames
    from wigwag.scenarios.explore import run_exploration
    from wigwag.scenarios.explore_records import SessionFrame

    robot = build_robot("sim", world=world)
    if not isinstance(robot, SimRobot):
        raise WigwagError("explore runs in the simulator")
    if gif is not None:
        with naming("--gif"):  # before the run, not after minutes of it
            prepare_output(gif, what="animation")
    frames: list[np.ndarray] = []

    def keep(frame: SessionFrame) -> None:
        if gif is not None and round(frame.t * 10) % 20 == 0:  # one picture per 2 simulated s
            frames.append(frame.robot.map_image(360))

    try:
        result = run_exploration(robot, itertools.cycle(_pointings(script)), max_time=max_time, on_frame=keep)
    except ValueError as err:
        raise WigwagError(f"explore: {err}") from err
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        from wigwag.scenarios.explore_render import render_exploration_png  # loads matplotlib

        render_exploration_png(
            robot, result, out, title=f"explore {world}: {100 * result.final_coverage:.0f}% known"
        )
    if gif is not None and frames:
        with naming("--gif"):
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


@command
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
    with naming("--out"):  # also makes the folder, or says why it cannot
        video = VideoSink(out / "demo.mp4", fps=operator.fps or 15.0)
    # The simulator's clock is the frames', so it takes them as fast as they come; a real
    # robot obeys each Twist in wall time, so it gets them at the operator's pace.
    frames: Source = PacedSource(operator) if robot_capabilities(spec.robot.robot).realtime else operator
    with guard_beside(spec) as (driven_spec, guard):
        pipeline = build_pipeline(
            frames, driven_spec, sinks=[video], log=out / "commands.jsonl",
            banner="SYNTHETIC OPERATOR - embedded demo",
        )  # fmt: skip
        try:
            _wait_for_guard(guard, pipeline.actuation.robot)
            summary = pipeline.run()
        finally:
            video.close()
    written = ["demo.mp4", "events.png", "commands.jsonl", "summary.json"]
    if _write_trajectory(pipeline.actuation.robot, out / "trajectory.png", summary):
        written.insert(2, "trajectory.png")
    event_contact_sheet(out / "demo.mp4", out / "commands.jsonl", out / "events.png")
    (out / "summary.json").write_text(json.dumps(summary.as_dict(), indent=2) + "\n", encoding="utf-8")
    robot = pipeline.actuation.robot
    driven = robot.describe() if isinstance(robot, Described) else robot.name
    if guard is not None:
        driven = f"{driven}, relayed to {guard.output} by a guard"
    _print_summary(summary, title=f"wigwag demo (synthetic operator, marshalling signals; {driven})")
    console.print(f"wrote {out}/: {', '.join(written)}", highlight=False)
    return 0


def _pointings(script: str) -> list[Any]:
    """``--script``'s pointings: a direction's name, or radians."""
    steps: list[Any] = []
    for item in (part.strip() for part in script.split(",")):
        try:
            steps.append(float(item))
        except ValueError:
            steps.append(item)
    return steps
