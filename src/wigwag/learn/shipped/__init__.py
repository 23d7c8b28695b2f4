"""The models wigwag ships, and how each is rebuilt from ``../shared/data`` (``make models``).

Each recipe module (:mod:`.recipe` says what one holds) trains one file of
``wigwag/models``; :func:`build` trains it, measures it and writes its card into the file's
metadata; :func:`models_page` writes ``docs/models.md`` from the shipped files' cards.

``python -m wigwag.learn.shipped [NAME ...] [--out DIR] [--data DIR] [--docs PAGE]``
rebuilds the named models (default: all) into ``DIR`` (default: the package's own folder).
"""

from __future__ import annotations

import importlib
import json
import logging
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from wigwag import __version__, progress
from wigwag.errors import WigwagError
from wigwag.learn.negatives import file_digest
from wigwag.learn.shipped.recipe import FIGURE_KINDS, DataInput, Figure, Recipe
from wigwag.modelfile import write_model_file

__all__ = [
    "COMMAND",
    "DataInput",
    "Figure",
    "Recipe",
    "build",
    "card_markdown",
    "models_page",
    "recipes",
]

logger = logging.getLogger(__name__)

#: The recipe modules, in the order ``make models`` builds them: the negatives library
#: first, since the hand models train with it.
_MODULES = ("negatives_library", "open_close_pointer", "canned", "hand27", "fingertip_paths", "traffic")
#: The command that rebuilds every shipped model, as the cards give it.
COMMAND = "make models"


def recipes() -> dict[str, Recipe]:
    """Every shipped model's recipe, by the name it is loaded by."""
    found: dict[str, Recipe] = {}
    for module_name in _MODULES:
        module = importlib.import_module(f"{__name__}.{module_name}")
        for recipe in getattr(module, "RECIPES", None) or (module.RECIPE,):
            found[recipe.name] = recipe
    return found


def build(recipe: Recipe, root: Path, out: Path, *, measure: bool = True) -> Path:
    """Train ``recipe`` from the data under ``root`` into ``out`` (a ``.npz``), and write its
    card (inputs with their SHA-256, the command, and unless ``measure`` is off, the figures)
    into the file's metadata. The file appears whole or not at all."""
    missing = [item.path for item in recipe.inputs if not (root / item.path).exists()]
    if missing:
        raise WigwagError(f"{recipe.name}: the data it trains on is not in {root}: {', '.join(missing)}")
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{recipe.name}.") as scratch:
        trained = recipe.train(root, Path(scratch) / out.name)
        figures = recipe.evaluate(root, trained) if measure else []
        for figure in figures:
            if figure.kind not in FIGURE_KINDS:
                raise ValueError(f"{recipe.name}: figure {figure.what!r} has kind {figure.kind!r}")
        card = _card(recipe, root, trained, figures)
        final = _with_card(trained, card, Path(scratch) / f"carded{out.suffix}")
        os.replace(final, out)
    return out


def _card(recipe: Recipe, root: Path, model: Path, figures: list[Figure]) -> dict[str, Any]:
    from wigwag.checks import gesture_vocabulary

    recognises: list[str] = []
    if recipe.flag != "--negatives":
        recognises = gesture_vocabulary(str(model))
    return {
        "name": recipe.name,
        "use": f"{recipe.flag} {recipe.name}",
        "summary": recipe.summary,
        "recognises": recognises,
        "inputs": [
            {
                "path": item.path,
                "licence": item.licence,
                "origin": item.origin,
                "sha256": file_digest(root / item.path),
            }
            for item in recipe.inputs
        ],
        "command": COMMAND,
        "command_alone": f".venv/bin/python -m wigwag.learn.shipped {recipe.name}",
        "built_by": f"wigwag {__version__}",
        "figures": [figure.as_dict() for figure in figures],
        "notes": list(recipe.notes),
    }


def _with_card(path: Path, card: dict[str, Any], out: Path) -> Path:
    """A copy of the model file ``path`` with ``card`` in its metadata."""
    with np.load(path, allow_pickle=False) as stored:
        arrays = {name: stored[name] for name in stored.files}
    meta = json.loads(arrays.pop("meta").tobytes().decode("utf-8"))
    return write_model_file(out, {**meta, "card": card}, arrays)


# -- the docs page ----------------------------------------------------------------------------


def _value(figure: dict[str, Any]) -> str:
    value = figure["value"]
    unit = figure.get("unit", "")
    text = f"{value:.3f}" if isinstance(value, float) and not unit else f"{value:.3g}"
    return f"{text} {unit}".strip()


def card_markdown(card: dict[str, Any], *, size: int | None = None, heading: str = "##") -> str:
    """A model card as Markdown: what it recognises, its data and licences, the command, the
    figures (each saying in distribution, unseen or synthetic) and its notes."""
    lines = [
        f"{heading} {card.get('name', '?')}",
        "",
        f"`{card.get('use', '')}`: {card.get('summary', '')}",
        "",
    ]
    if card.get("recognises"):
        named = ", ".join(f"`{name}`" for name in card["recognises"])
        lines += [f"- **Recognises**: {named}; any other hand or pose: `nothing`."]
    if size is not None:
        lines += [f"- **Size**: {size / 1024:.0f} KiB."]
    alone = f", or this one alone by `{card['command_alone']}`" if card.get("command_alone") else ""
    lines += [f"- **Rebuilt by**: `{card.get('command', '')}`{alone}, from `../shared/data`.", ""]
    lines += ["| trained on | licence | from | SHA-256 |", "|---|---|---|---|"]
    lines += [
        f"| `{item['path']}` | {item['licence']} | {item['origin']} | `{item['sha256'][:16]}…` |"
        for item in card.get("inputs", [])
    ]
    if card.get("figures"):
        lines += ["", "| figure | value | kind | measured on |", "|---|---:|---|---|"]
        lines += [f"| {f['what']} | {_value(f)} | {f['kind']} | {f['data']} |" for f in card["figures"]]
    if card.get("notes"):
        lines += [""] + [f"- {note}" for note in card["notes"]]
    return "\n".join(lines) + "\n"


_PAGE_HEAD = """# Shipped models

Written by `make models` from the cards inside the shipped files (`wigwag show NAME` prints
one); do not edit by hand. Every model here is trained by wigwag's own code on data whose
licence lets the result ship (their attributions are in `NOTICE`), is rebuilt from
`../shared/data` by `make models`, and loads without pickle. *In distribution* means held-out
rows of the data it trained on (a blocked split); *unseen* means people, sources or classes it
never trained on; *synthetic* means generated data.

Not shipped, because their data has no licence file: an ASL-letter model (asl_jjocram, which
`automata/warehouse_asl` needs) and SFINGE3D's gestures and spotter. Train them yourself from
the data: `wigwag train ../shared/data/hand_landmarks/asl_jjocram/static/keypoint.csv --out
asl.npz`, and see [dynamic gestures](dynamic.md) for SFINGE3D.
"""


def models_page(folder: Path) -> str:
    """``docs/models.md``: the card of every model file in ``folder``, in build order."""
    from wigwag.models import model_card

    order = list(recipes())
    files = sorted(
        folder.glob("*.npz"), key=lambda p: (order.index(p.stem) if p.stem in order else 99, p.stem)
    )
    total = sum(p.stat().st_size for p in files)
    parts = [_PAGE_HEAD, f"Together the {len(files)} files take {total / 2**20:.2f} MiB.\n"]
    parts += [card_markdown(model_card(path), size=path.stat().st_size) for path in files]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    """Rebuild shipped models: ``python -m wigwag.learn.shipped [NAME ...] [--out DIR]
    [--data DIR] [--docs PAGE] [--no-measure]``."""
    import argparse

    from wigwag.learn.negatives import shared_data_root
    from wigwag.models import models_folder

    parser = argparse.ArgumentParser(prog="python -m wigwag.learn.shipped", description=main.__doc__)
    parser.add_argument("names", nargs="*", help=f"models to rebuild (default: all: {', '.join(recipes())})")
    parser.add_argument(
        "--out", type=Path, default=models_folder(), help="folder to write into (default: the package's)"
    )
    parser.add_argument(
        "--data", type=Path, default=None, help="the shared data folder (default: ../shared/data)"
    )
    parser.add_argument("--docs", type=Path, default=None, help="also write the models page here")
    parser.add_argument("--no-measure", action="store_true", help="skip the figures (a faster rebuild)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    root = args.data or shared_data_root()
    if root is None:
        parser.error("no shared data folder (../shared/data); give --data")
    known = recipes()
    unknown = [name for name in args.names if name not in known]
    if unknown:
        parser.error(f"unknown models {', '.join(unknown)}; known: {', '.join(known)}")
    for name in progress.track(args.names or list(known), "shipped models"):
        path = build(known[name], root, args.out / f"{name}.npz", measure=not args.no_measure)
        logger.info("wrote %s (%d bytes)", path, path.stat().st_size)
    if args.docs is not None:
        args.docs.write_text(models_page(args.out), encoding="utf-8")
        logger.info("wrote %s", args.docs)
    return 0
