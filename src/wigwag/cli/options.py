"""The options several commands share (``train``, ``eval``, ``record``, ``spot``, ``macro``,
``run``...), each declared once as an ``Annotated`` type: a command's parameter
``mirrored: Mirrored = False`` is the ``--mirrored`` flag with its one help text.

The pipeline's own options are not here: they are the spec's fields (:mod:`wigwag.cli.flags`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from wigwag.recognizers.static_hand import DEFAULT_NOVELTY, StaticHandClassifier
from wigwag.spec import field_help

__all__ = [
    "DEFAULT_NOVELTY",
    "HAND_FEATURES",
    "JsonSummary",
    "Labels",
    "Mirrored",
    "Negatives",
    "NoNegatives",
    "Novelty",
    "RecognizerOptions",
    "Split",
]

#: ``--json``: for programs, so it also turns the progress bars off (see ``command``).
JsonSummary = Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")]

Mirrored = Annotated[bool, typer.Option("--mirrored", help=field_help("estimator", "mirrored"))]

Labels = Annotated[Path | None, typer.Option(help="Label-name file for id-labelled CSVs.")]

Split = Annotated[
    str,
    typer.Option(
        help="blocked (the default), random, or all: train on every row (train), score every row (eval)."
    ),
]

RecognizerOptions = Annotated[
    Path | None, typer.Option("--options", help="YAML of recognizer options, e.g. n_states: 9.")
]

Negatives = Annotated[
    Path | None,
    typer.Option(
        help="Negatives library (wigwag negatives build); default: the one it writes by default, "
        "else the shipped one (hand_negatives). eval: with --open-set."
    ),
]

NoNegatives = Annotated[
    bool, typer.Option("--no-negatives", help="Train without a none class of negatives (eval: --open-set).")
]

Novelty = Annotated[
    float,
    typer.Option(
        help="Nothing for a hand farther from its class than this share of the class's held-out "
        "frames (0: off; eval: --open-set)."
    ),
]

#: Every feature set a static hand model knows, for --features' help (made, so it cannot go stale).
HAND_FEATURES = ", ".join(StaticHandClassifier.FEATURE_NAMES)
