"""Loading configuration files into typed models, with errors that name file, line and field.

YAML is read with a safe loader that remembers where every key and list item starts, so a
pydantic validation error can be reported as ``gestures.yaml:12: gestures[2].right_elbow.error:
Input should be a valid number``. Shipped configurations are addressed by name
(``marshalling``) and live in ``wigwag/configs/<kind>/<name>.yaml``.
"""

from __future__ import annotations

import difflib
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from wigwag.errors import ConfigError

__all__ = ["LineMap", "load_document", "load_model", "positive_option", "resolve_config", "shipped_configs"]

Model = TypeVar("Model", bound=BaseModel)
#: Location path (keys and list indices) → 1-based line number.
LineMap = dict[tuple[str | int, ...], int]


class _LineLoader(yaml.SafeLoader):
    """A safe loader that also records the line of every mapping key and sequence item."""


def _construct_with_lines(
    loader: _LineLoader, node: yaml.Node, path: tuple[str | int, ...], lines: LineMap
) -> Any:
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        result: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True)
            lines[(*path, key)] = key_node.start_mark.line + 1
            result[key] = _construct_with_lines(loader, value_node, (*path, key), lines)
        return result
    if isinstance(node, yaml.SequenceNode):
        return [_construct_with_lines(loader, item, (*path, i), lines) for i, item in enumerate(node.value)]
    return loader.construct_object(node, deep=True)


def load_document(path: Path) -> tuple[Any, LineMap]:
    """Parse a YAML or JSON file into plain data and a map of where each field starts."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except OSError as err:
        raise ConfigError(f"Could not read {path}: {err.strerror or err}") from err
    lines: LineMap = {}
    if path.suffix.lower() == ".json":
        try:
            return json.loads(text), lines
        except json.JSONDecodeError as err:
            raise ConfigError(f"{path}:{err.lineno}: invalid JSON: {err.msg}") from err
    loader = _LineLoader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            raise ConfigError(f"{path}:1: the file is empty")
        return _construct_with_lines(loader, root, (), lines), lines
    except yaml.MarkedYAMLError as err:
        line = err.problem_mark.line + 1 if err.problem_mark else 1
        raise ConfigError(f"{path}:{line}: invalid YAML: {err.problem}") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"Could not load YAML from {path}: {err}") from err
    finally:
        loader.dispose()


def _field_names(model: type[BaseModel], loc: tuple[str | int, ...]) -> list[str]:
    """The field names allowed at ``loc`` (the parent of an unknown key), for a hint."""
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        fields = getattr(current, "model_fields", None)
        if not fields or part not in fields:
            return []
        annotation = fields[part].annotation
        current = _model_in(annotation)
        if current is None:
            return []
    fields = getattr(current, "model_fields", {})
    return [info.alias or name for name, info in fields.items()]


def _model_in(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def _line_of(lines: LineMap, loc: tuple[str | int, ...]) -> int:
    for end in range(len(loc), -1, -1):
        if loc[:end] in lines:
            return lines[loc[:end]]
    return 1


def _format_loc(loc: tuple[str | int, ...]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def load_model(model: type[Model], path: Path, data: Any = None, lines: LineMap | None = None) -> Model:
    """Validate a file (or already loaded ``data``) into ``model``; errors name file:line: field."""
    if data is None:
        data, lines = load_document(path)
    lines = lines or {}
    try:
        return model.model_validate(data)
    except ValidationError as err:
        messages = []
        for problem in err.errors():
            loc = tuple(p for p in problem["loc"] if isinstance(p, str | int))
            message = problem["msg"]
            if problem["type"] == "extra_forbidden" and loc:
                known = _field_names(model, loc[:-1])
                close = difflib.get_close_matches(str(loc[-1]), known, n=1)
                message = f"unknown key {loc[-1]!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
                if known:
                    message += f"; allowed: {', '.join(known)}"
            messages.append(f"{path}:{_line_of(lines, loc)}: {_format_loc(loc)}: {message}")
        raise ConfigError("\n".join(messages)) from err


def shipped_configs(kind: str) -> dict[str, Path]:
    """Shipped configurations of one kind (``gestures``, ``teleop``), by name."""
    folder = resources.files("wigwag") / "configs" / kind
    found: dict[str, Path] = {}
    for entry in folder.iterdir():
        name = entry.name
        if name.endswith((".yaml", ".yml", ".json")):
            found[name.rsplit(".", 1)[0]] = Path(str(entry))
    return dict(sorted(found.items()))


def resolve_config(kind: str, name_or_path: str | Path) -> Path:
    """A shipped configuration's path from its name, or the given path if it exists."""
    path = Path(name_or_path)
    if path.suffix and path.exists():
        return path
    shipped = shipped_configs(kind)
    if str(name_or_path) in shipped:
        return shipped[str(name_or_path)]
    if path.exists():
        return path
    close = difflib.get_close_matches(str(name_or_path), list(shipped), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ConfigError(
        f"No {kind} configuration {str(name_or_path)!r}{hint}: not a file, and not one of the shipped "
        f"{kind} sets: {', '.join(shipped) or 'none'}"
    )


def positive_option(
    owner: str, name: str, value: Any, *, optional: bool = False, error: type[Exception] = ConfigError
) -> float | None:
    """``value`` as a float when it is a positive finite number (None too when ``optional``);
    else raises ``error`` saying "<owner>: <name> must be a positive finite number"."""
    if value is None and optional:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, int | float)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise error(f"{owner}: {name} must be a positive finite number, got {value!r}")
    return float(value)
