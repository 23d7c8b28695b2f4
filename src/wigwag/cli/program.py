"""The program: the Typer app, its own options (``--version``, ``--verbose``), the
:func:`command` wrapper that gives every command its exit code, the checks commands make
before they start, and :func:`main`.

Exit codes: 0 fine, 1 a failed check, 2 bad input (the message names the file), 3 a bug in
wigwag (one line; ``WIGWAG_DEBUG=1`` shows the traceback), 128 + N ended by signal N
(130 Ctrl-C, 143 SIGTERM, 129 SIGHUP), the robot stopped first in every case."""

from __future__ import annotations

import contextlib
import functools
import inspect
import itertools
import logging
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console

from wigwag import __version__
from wigwag.cli.progress import terminal_progress
from wigwag.cli.stderr import native_chatter_filtered
from wigwag.errors import WigwagError
from wigwag.output_paths import prepare_output
from wigwag.shutdown import TerminationRequest, stop_on_signals
from wigwag.viz import display_problem

if TYPE_CHECKING:
    from wigwag.spec import PipelineSpec

__all__ = ["app", "check_outputs", "command", "console", "errors", "main", "naming", "need_display"]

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


def command(
    func: Callable[..., int], *, on: typer.Typer | None = None, name: str | None = None
) -> Callable[..., int]:
    """Register ``func`` as a command (of ``on``, else of the top level; named ``name``,
    else its own name without a trailing ``_``); the returned function turns WigwagError
    into a message on stderr and exit code 2, for the CLI and for tests alike."""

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

    (on or app).command(name or func.__name__.rstrip("_"), help=_help_text(func.__doc__))(entry)
    return safe


def _help_text(doc: str | None) -> str:
    """A command's docstring as its help, each paragraph on one line: typer's help keeps a
    docstring's line breaks, which then fell mid-sentence in `wigwag -h` and `spot -h`."""
    paragraphs = inspect.cleandoc(doc or "").split("\n\n")
    return "\n\n".join(" ".join(paragraph.split()) for paragraph in paragraphs)


@contextlib.contextmanager
def naming(flag: str) -> Iterator[None]:
    """Prefix the WigwagError raised inside with the flag that gave the bad value."""
    try:
        yield
    except WigwagError as err:
        raise WigwagError(f"{flag}: {err}") from err


def check_outputs(spec: PipelineSpec) -> None:
    """Refuse, before the source opens, a --save, --log or --trajectory path that cannot be
    written (their missing folders are made): not after a run, and not as a traceback."""
    sinks = spec.sinks
    for flag, path, what in (
        ("--save", sinks.save, "video"),
        ("--log", sinks.log, "log"),
        ("--trajectory", sinks.trajectory, "trajectory"),
    ):
        if path is not None:
            with naming(flag):
                prepare_output(path, what=what)


def need_display(instead: str) -> None:
    """Refuse ``--show`` where no window can open, before anything runs: OpenCV's Qt back
    end would abort the process at the first frame, losing the log and the samples."""
    problem = display_problem()
    if problem is not None:
        raise WigwagError(f"--show cannot open a window: {problem}; {instead}")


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
