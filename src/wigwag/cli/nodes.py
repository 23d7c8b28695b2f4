"""``wigwag node <stage>`` and ``wigwag launch``: the split pipeline from the command line.

Thin, as the rest of the CLI: each command's flags are the pipeline spec's fields
(:mod:`wigwag.spec`; ``--config`` reads a spec, ``--print-config`` shows it); it calls
the node function with the spec (see :mod:`wigwag.nodes`) and exits with its code; a
WigwagError (a bad option, a missing file, an unknown gesture set) is a message on stderr
and exit code 2.

- ``node_app``: ``estimator``, ``recognizer``, ``controller``, ``guard``; mounted as
  ``wigwag node``.
- :func:`launch`: the four as child processes for one source (``wigwag launch``);
  ``--dry-run`` prints the four equivalent commands instead.

Until they are mounted, ``python -m wigwag.nodes <stage|launch> ...`` runs the
same commands.
"""

from __future__ import annotations

import functools
import logging
import shlex
import signal
from collections.abc import Callable
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from wigwag.cli.flags import spec_command
from wigwag.cli.program import app
from wigwag.errors import WigwagError
from wigwag.spec import PipelineSpec

if TYPE_CHECKING:
    from wigwag.nodes.launch import LaunchResult

__all__ = ["controller", "estimator", "guard", "launch", "main", "node_app", "recognizer", "standalone_app"]

errors = Console(stderr=True)
console = Console()

node_app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Run one pipeline stage as a ROS 2 node over DDS (no ROS install needed).",
)

#: ``node_app``'s commands plus ``launch``, for ``python -m wigwag.nodes``.
standalone_app = typer.Typer(
    add_completion=False, no_args_is_help=True, help="wigwag's split pipeline: ROS 2 nodes over DDS."
)


def _exit(run: Callable[[], int]) -> None:
    """Run a node and exit with its code; WigwagError → message on stderr, exit 2; Ctrl-C
    while starting: 130."""
    try:
        code = run()
    except WigwagError as err:
        code = _report(err)
    except KeyboardInterrupt:
        # Only before a node has its signal handlers (while it starts); a controller has
        # already sent its robot a stop on the way out.
        code = 130
    raise typer.Exit(code)


def _report(err: WigwagError) -> int:
    errors.print(f"[red]error:[/red] {err}", highlight=False, soft_wrap=True)
    return 2


def _reported(command: Callable[..., None]) -> Callable[..., None]:
    """``command`` (a :func:`spec_command`) with a WigwagError raised while its spec is
    read (a bad flag value, a bad --config: the spec validates the nodes' options) reported
    as :func:`_exit` reports the node's own: a message on stderr and exit code 2."""

    # functools.wraps keeps the generated signature (``__signature__``) Typer reads.
    @functools.wraps(command)
    def reported(*args: Any, **kwargs: Any) -> None:
        try:
            command(*args, **kwargs)
        except WigwagError as err:
            raise typer.Exit(_report(err)) from None

    return reported


@_reported
@spec_command("node estimator")
def estimator(*, spec: PipelineSpec) -> None:
    """Read a source, estimate keypoints, publish skeletons, keypoints and markers per frame."""
    from wigwag.nodes.estimator import estimator_main

    _exit(lambda: estimator_main(spec))


@_reported
@spec_command("node recognizer")
def recognizer(*, spec: PipelineSpec) -> None:
    """Track the operator, recognize gestures, filter them: skeletons in, gestures and events out."""
    from wigwag.nodes.recognizer import recognizer_main

    _exit(lambda: recognizer_main(spec))


@_reported
@spec_command("node controller")
def controller(*, spec: PipelineSpec) -> None:
    """Turn events into robot commands (teleop or automaton) and drive the robot; always leaves it stopped."""
    from wigwag.nodes.controller import controller_main

    _exit(lambda: controller_main(spec))


@_reported
@spec_command("node guard")
def guard(*, spec: PipelineSpec) -> None:
    """Relay Twists to the robot; one zero Twist when the input goes silent, and on exit."""
    from wigwag.nodes.guard import guard_main

    _exit(lambda: guard_main(spec))


@_reported
@spec_command("launch")
def launch(
    *,
    spec: PipelineSpec,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Print the four equivalent commands and exit.")
    ] = False,
) -> None:
    """Run the pipeline split into ROS 2 nodes (estimator, recognizer, controller, guard) on one source."""
    from wigwag.nodes.launch import launch_commands, launch_nodes

    def run() -> int:
        if spec.source.source is None:
            raise WigwagError("launch: --source is required (or source.source in --config)")
        if dry_run:
            for argv in launch_commands(spec, program=("wigwag", "node")).values():
                typer.echo(shlex.join(argv))
            return 0
        result = launch_nodes(spec)
        _print_launch_summary(result, spec)
        return result.code

    _exit(run)


def _print_launch_summary(result: LaunchResult, spec: PipelineSpec) -> None:
    """What ran, how it ended and what was written, as ``run``'s summary says it."""
    from wigwag.latency import summary_rows
    from wigwag.nodes.launch import LogSummary

    table = Table(title=f"wigwag launch: {spec.source.source}", show_header=False)
    codes = ", ".join(f"{name} {_exit_code(code)}" for name, code in result.exit_codes.items())
    table.add_row("nodes (exit code)", codes)
    if "guard" in result.commands:
        table.add_row("guard restarts", str(result.guard_restarts))
    table.add_row("ended", f"{result.ended or 'starting the nodes failed'} after {result.seconds:.1f} s")
    log = spec.sinks.log
    if log is None or not log.is_file() or log.stat().st_mtime < result.started:
        console.print(table)
        why = "--log FILE keeps the controller's per-frame log" if log is None else f"no {log} was written"
        console.print(f"wrote nothing ({why})", highlight=False, soft_wrap=True)
        return
    seen = LogSummary.read(log)
    table.add_row("frames", str(seen.frames))
    table.add_row("events", " → ".join(f"{name}@{t:.1f}s" for t, name in seen.events) or "none")
    table.add_row("commands sent", ", ".join(f"{k} {v}" for k, v in sorted(seen.commands.items())) or "none")
    for label, said in summary_rows(seen.delays.as_dict()):
        table.add_row(label, said)
    console.print(table)
    ending = (
        "ends with the exit stop" if seen.exit_line else "has no exit line: the controller did not finish"
    )
    console.print(f"wrote {log} ({seen.lines} lines; {ending})", highlight=False, soft_wrap=True)


def _exit_code(code: int | None) -> str:
    if code is None:
        return "still running"
    return f"killed by {signal.Signals(-code).name}" if code < 0 else str(code)


for _app in (node_app, standalone_app):
    for _command in (estimator, recognizer, controller, guard):
        _app.command(_command.__name__)(_command)
standalone_app.command("launch")(launch)


def main() -> None:
    """``python -m wigwag.nodes``: the node commands and ``launch``."""
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    standalone_app()


if __name__ == "__main__":
    main()


# Mounted on the program: each stage as its own ROS 2 node, and a split pipeline started at
# once (cyclonedds loads only when a node runs).
app.add_typer(node_app, name="node")
app.command("launch")(launch)
