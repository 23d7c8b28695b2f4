"""``wigwag macro record`` and ``macro run``: gesture sequences in a text file."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from wigwag.app import build_pipeline, build_robot_from_spec
from wigwag.cli.flags import spec_command
from wigwag.cli.options import JsonSummary, Mirrored
from wigwag.cli.program import app, check_outputs, command, console
from wigwag.errors import WigwagError
from wigwag.macro_run import run_macro
from wigwag.robots.base import RendersTrajectory
from wigwag.robots.kinds import robot_capabilities
from wigwag.sources import open_source
from wigwag.spec import PipelineSpec, field_help

__all__ = ["macro_app", "macro_record", "macro_run"]

macro_app = typer.Typer(no_args_is_help=True, help="Record and run macros: gesture sequences in a text file.")
app.add_typer(macro_app, name="macro")


def _macro_command(func: Callable[..., int]) -> Callable[..., int]:
    return command(func, on=macro_app, name=func.__name__.removeprefix("macro_"))


@_macro_command
def macro_record(
    source: Annotated[str, typer.Option(help="Camera index, video file, image or OpenPose JSON folder.")],
    out: Annotated[Path, typer.Option(help="Macro file to write: one symbol per line.")],
    hands: Annotated[
        str | None, typer.Option(help="Hand gestures: a finger-code table or a model (.npz).")
    ] = None,
    gestures: Annotated[str, typer.Option(help="Arm gesture set (without --hands).")] = "marshalling",
    automaton: Annotated[str, typer.Option(help="The automaton the macro is for.")] = "warehouse",
    mirrored: Mirrored = False,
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
    json_output: JsonSummary = False,
) -> int:
    """Check a macro against the automaton as a whole, then execute it on the robot."""
    check_outputs(spec)
    robot = spec.robot.robot
    # The world is the simulator's; the other back ends drive robots in the real one.
    backend = build_robot_from_spec(
        spec.robot if robot_capabilities(robot).has_world else spec.robot.model_copy(update={"world": None})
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
