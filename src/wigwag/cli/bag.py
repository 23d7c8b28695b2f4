"""``wigwag bag reindex``: recorded sessions (ROS 2 bags)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from wigwag.cli.program import app, command, console

__all__ = ["bag_app", "reindex"]

bag_app = typer.Typer(no_args_is_help=True, help="Recorded sessions (ROS 2 bags): repair.")
app.add_typer(bag_app, name="bag")


def _bag_command(func: Callable[..., int]) -> Callable[..., int]:
    return command(func, on=bag_app)


@_bag_command
def reindex(
    bag: Annotated[Path, typer.Argument(help="A bag folder (or .mcap file), e.g. one left by a killed run.")],
) -> int:
    """Repair a bag in place (one left by a killed run, say) so that every tool opens it.

    Rewrites its MCAP complete (summary, footer) and its metadata.yaml, keeping every
    complete record; a bag that needs nothing is left alone."""
    from wigwag.bags import bagdir

    repair = bagdir.reindex(bag)
    if not repair.rewritten:
        console.print(f"{bag} is complete ({repair.messages} messages); nothing to repair", highlight=False)
        return 0
    for problem in repair.problems:
        console.print(f"  repaired: {problem}", highlight=False)
    lost = f"; {repair.lost_bytes} unreadable bytes dropped" if repair.lost_bytes else ""
    console.print(f"reindexed {bag}: {repair.messages} messages kept{lost}", highlight=False)
    return 0
