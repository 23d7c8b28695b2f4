"""The trained models wigwag ships, loaded by name like the shipped configurations.

Each model is one ``.npz`` in this folder (see :mod:`wigwag.modelfile`: arrays and JSON
metadata, no pickle); its metadata's ``card`` says what it recognises, the data and licence
it came from (with the SHA-256 of each input), the command that rebuilt it and its figures,
each marked in distribution or unseen. ``make models`` rebuilds them all from
``../shared/data`` (:mod:`wigwag.learn.shipped`). ``hand_negatives.npz`` is the negatives
library that ``wigwag train`` uses when the user has built none of their own.

A bare name (no suffix) is the shipped model's; anything with a suffix is a path.
"""

from __future__ import annotations

import json
import zipfile
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "NEGATIVES_LIBRARY",
    "is_model",
    "model_card",
    "models_folder",
    "resolve_model",
    "shipped_models",
    "shipped_negatives",
]

#: The shipped negatives library's name (``hand_negatives.npz``): not a model to run.
NEGATIVES_LIBRARY = "hand_negatives"


def models_folder() -> Path:
    """The folder of the shipped model files (inside the installed package)."""
    return Path(str(resources.files("wigwag") / "models"))


def shipped_models() -> dict[str, Path]:
    """The shipped models by name (the negatives library not among them)."""
    found = {path.stem: path for path in models_folder().glob("*.npz") if path.stem != NEGATIVES_LIBRARY}
    return dict(sorted(found.items()))


def shipped_negatives() -> Path | None:
    """The shipped negatives library, or None in a checkout where ``make models`` has not run."""
    path = models_folder() / f"{NEGATIVES_LIBRARY}.npz"
    return path if path.is_file() else None


def is_model(name_or_path: str | Path) -> bool:
    """Whether a recognizer option names a trained model: a ``.npz`` file or a shipped
    model's name (anything else is a configuration: a gesture set, a code table)."""
    text = str(name_or_path)
    return text.lower().endswith(".npz") or (not Path(text).suffix and text in shipped_models())


def resolve_model(name_or_path: str | Path) -> str:
    """The path of a shipped model given its name, else what was given (a path)."""
    text = str(name_or_path)
    if not Path(text).suffix and text in shipped_models():
        return str(shipped_models()[text])
    return text


def model_card(path: str | Path) -> dict[str, Any]:
    """The card in a model file's metadata ({} for a model without one). Reads only the
    metadata member; the file is a shipped one or was checked by its loader."""
    return dict(_card(str(path), Path(path).stat().st_mtime_ns))


@cache
def _card(path: str, _mtime: int) -> dict[str, Any]:
    with zipfile.ZipFile(path) as archive, archive.open("meta.npy") as member:
        raw = np.lib.format.read_array(member, allow_pickle=False)  # type: ignore[no-untyped-call]
    meta = json.loads(np.asarray(raw, dtype=np.uint8).tobytes().decode("utf-8"))
    card = meta.get("card", {}) if isinstance(meta, dict) else {}
    return card if isinstance(card, dict) else {}
