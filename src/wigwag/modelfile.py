"""Trained models on disk: one ``.npz`` of numpy arrays plus a JSON metadata string.

Loaded with ``allow_pickle=False``, so a model file someone shares cannot run code. The
metadata carries a ``format`` tag that says which model class the arrays belong to.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.errors import ConfigError

__all__ = ["read_model_file", "write_model_file"]


def write_model_file(path: str | Path, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> Path:
    """Write ``arrays`` and ``meta`` (which must hold a ``format`` tag) to ``path`` (.npz added)."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_suffix(".npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    packed = {**arrays, "meta": np.frombuffer(json.dumps(meta).encode("utf-8"), dtype=np.uint8)}
    np.savez_compressed(path, **packed)
    return path


def read_model_file(path: str | Path, *, what: str = "model") -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The metadata and arrays of a model file; never unpickles anything.

    Raises ConfigError naming the file when it is unreadable or has no format tag.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        meta = json.loads(arrays.pop("meta").tobytes().decode("utf-8"))
    except (OSError, ValueError, KeyError) as err:
        raise ConfigError(f"Could not load the {what} {path}: {err}") from err
    if not isinstance(meta, dict) or "format" not in meta:
        raise ConfigError(f"{path}: no format tag in the model metadata")
    return meta, arrays
