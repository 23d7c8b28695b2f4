"""``wigwag negatives build``: hand shapes that are none of a model's gestures."""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Annotated

import typer

from wigwag.cli.options import JsonSummary
from wigwag.cli.program import app, command, console
from wigwag.errors import WigwagError

__all__ = ["build", "negatives_app"]

negatives_app = typer.Typer(
    no_args_is_help=True, help="Negatives: hand shapes that are none of a model's gestures."
)
app.add_typer(negatives_app, name="negatives")


@functools.partial(command, on=negatives_app)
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
    json_output: JsonSummary = False,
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
