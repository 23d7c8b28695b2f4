"""The files a recorded session's pipeline spec names, confined to the bag's folder.

A bag is data someone may send you, and ``wigwag replay`` runs the spec recorded in it.
That spec names files: a gesture set, a teleop profile, a world, models. Each is taken as
a shipped name, or as a file in the bag's own folder (the bag folder itself, or the folder
holding an ``.mcap`` file); a relative path is resolved against that folder, never the
working directory. Anything else (an absolute path elsewhere, ``..``, a symlink out of
the folder) is refused before a byte of it is read, so nothing from it can appear in an
error; the user may still give such a file on the command line, which is theirs to name.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path

from wigwag.config import shipped_configs
from wigwag.errors import ConfigError
from wigwag.models import shipped_models
from wigwag.spec import PipelineSpec, flag_name

__all__ = ["NAMED_FILES", "confine_recorded_files"]

#: The spec fields that name a file, (section, field), with the kinds of shipped names a
#: bare name in them may be ("models": a shipped model; the others, shipped configurations).
NAMED_FILES: dict[tuple[str, str], tuple[str, ...]] = {
    ("recognizer", "gestures"): ("gestures", "models"),
    ("recognizer", "hands"): ("finger_codes", "models"),
    ("recognizer", "dynamic"): ("models",),
    ("recognizer", "labeller"): ("models",),
    ("controller", "teleop"): ("teleop",),
    ("controller", "automaton"): ("automata",),
    ("robot", "world"): ("worlds",),
    ("robot", "options_file"): ("robot_options",),
}


def confine_recorded_files(
    spec: PipelineSpec, bag: Path, *, given: Collection[tuple[str, str]] = ()
) -> PipelineSpec:
    """``spec`` (recorded in ``bag``) with each file it names resolved in the bag's folder.

    A shipped name stays as it is; any other value must be a file inside the bag's folder
    once relative paths are taken from that folder and symlinks are followed, and becomes
    that file's absolute path. Fields in ``given`` (set on the command line) are left as
    they are. Raises ConfigError (exit 2), naming the bag, the field and its flag, for a
    file outside the folder or missing from it; the file is not opened."""
    folder = (bag if bag.is_dir() else bag.parent).resolve()
    updates: dict[str, dict[str, object]] = {}
    for (section, field), kinds in NAMED_FILES.items():
        value = getattr(getattr(spec, section), field)
        if value is None or (section, field) in given or _is_shipped(str(value), kinds):
            continue
        flag = flag_name(section, field)
        inside = _inside(folder, str(value), where=f"{bag}: the recorded spec's {section}.{field}", flag=flag)
        if not inside.is_file():
            raise ConfigError(
                f"{bag}: the recorded spec's {section}.{field} {str(value)!r} is no file in the bag's "
                f"folder {folder}; give one with {flag}"
            )
        updates.setdefault(section, {})[field] = inside if field == "options_file" else str(inside)
    if not updates:
        return spec
    sections = {name: getattr(spec, name).model_copy(update=fields) for name, fields in updates.items()}
    return spec.model_copy(update=sections)


def _is_shipped(value: str, kinds: tuple[str, ...]) -> bool:
    """Whether ``value`` is a bare name (no folder, no suffix) of something shipped of ``kinds``."""
    if not value or os.sep in value or "/" in value or Path(value).suffix or value.startswith("."):
        return False
    for kind in kinds:
        names = shipped_models() if kind == "models" else shipped_configs(kind, aliases=True)
        if value in names:
            return True
    return False


def _inside(folder: Path, value: str, *, where: str, flag: str) -> Path:
    """``value`` resolved in ``folder`` (symlinks followed); ConfigError when it lies outside."""
    path = Path(value)
    resolved = (path if path.is_absolute() else folder / path).resolve()
    if not resolved.is_relative_to(folder):
        raise ConfigError(
            f"{where} {value!r} is neither a shipped name nor a file in the bag's folder {folder}; "
            f"a replay reads no file outside it: copy the file there, or give it with {flag}"
        )
    return resolved
