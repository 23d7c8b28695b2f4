"""Loading configuration files into typed models, with errors that name file, line and field.

YAML is read with a safe loader that remembers where every key and list item starts, so a
pydantic validation error can be reported as ``gestures.yaml:12: gestures[2].right_elbow.error:
Input should be a valid number``. Shipped configurations are addressed by name
(``marshalling``) and live in ``wigwag/configs/<kind>/<name>.yaml``.

Every file is read within limits, so that no document can make the loader hang or ask for
unbounded memory: at most :data:`MAX_CONFIG_BYTES` of UTF-8 text, :data:`MAX_CONFIG_VALUES`
values once aliases are expanded (a YAML "billion laughs" is refused, not expanded),
:data:`MAX_CONFIG_DEPTH` levels of nesting, integers within ±2**64. Anchors, aliases and
merge keys (``<<: *base``) work as usual within those bounds. Anything malformed (not
UTF-8, control characters, recursive aliases, keys that are lists, unsupported tags) is a
:class:`~wigwag.errors.ConfigError` naming the file and, where there is one, the line.
"""

from __future__ import annotations

import difflib
import inspect
import json
import math
import typing
from collections.abc import Callable, Collection, Mapping
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar, overload

import yaml
from pydantic import BaseModel, ConfigDict, TypeAdapter, ValidationError, create_model
from yaml.constructor import SafeConstructor
from yaml.resolver import Resolver

from wigwag.errors import ConfigError, MalformedConfigError
from wigwag.user_files import read_user_text

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_CONFIG_DEPTH",
    "MAX_CONFIG_VALUES",
    "LineMap",
    "format_loc",
    "given_options",
    "line_of",
    "load_document",
    "load_model",
    "load_options",
    "options_model",
    "positive_option",
    "read_config_text",
    "resolve_config",
    "shipped_aliases",
    "shipped_configs",
]

Model = TypeVar("Model", bound=BaseModel)
#: Location path (keys and list indices) → 1-based line number.
LineMap = dict[tuple[str | int, ...], int]

#: Largest configuration file read, in bytes. The biggest shipped file is a few kB; a world
#: drawn in characters at 1000 x 1000 is 1 MB.
MAX_CONFIG_BYTES = 4 * 1024 * 1024
#: Most values (mappings, lists and scalars) a document may hold, counted after aliases
#: are expanded: ample for any real configuration (the shipped ones hold a few hundred),
#: and small enough that a file cannot make the loader spend more than about a second.
MAX_CONFIG_VALUES = 50_000
#: Deepest nesting of lists and mappings (the shipped files nest 5 deep).
MAX_CONFIG_DEPTH = 32
#: Integers must be smaller than this in magnitude (a uint64 still fits).
_MAX_INT = 2**64
_TOO_LARGE = "integer too large (at most 2**64 in magnitude)"
#: At most this many problems are listed in one error; the rest are counted.
_MAX_REPORTED = 20

_MERGE = "tag:yaml.org,2002:merge"
_MAP = "tag:yaml.org,2002:map"
_SEQ = "tag:yaml.org,2002:seq"
_TIMESTAMP = "tag:yaml.org,2002:timestamp"
_SCALAR_TAGS = frozenset(
    f"tag:yaml.org,2002:{name}" for name in ("null", "bool", "int", "float", "str", "timestamp")
)


class _LimitedComposer(yaml.composer.Composer):
    """PyYAML's composer, refusing documents nested too deeply or holding too many nodes
    before its recursion could overflow the stack or spend minutes."""

    def __init__(self) -> None:
        super().__init__()
        self._depth = 0
        self._nodes = 0

    def compose_node(self, parent: yaml.Node | None, index: yaml.Node | int | None) -> yaml.Node:
        self._nodes += 1
        if self._nodes > MAX_CONFIG_VALUES:
            raise self._refuse(f"more than {MAX_CONFIG_VALUES} values")
        if self._depth >= MAX_CONFIG_DEPTH:
            raise self._refuse(f"nested deeper than {MAX_CONFIG_DEPTH} levels")
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def _refuse(self, problem: str) -> yaml.MarkedYAMLError:
        mark = self.peek_event().start_mark  # type: ignore[attr-defined]
        return yaml.composer.ComposerError(None, None, problem, mark)


if yaml.__with_libyaml__:
    from yaml._yaml import CParser

    class _LineLoader(_LimitedComposer, CParser, SafeConstructor, Resolver):
        """libyaml's scanner and parser (fifteen times faster than PyYAML's) under our
        composer, which keeps its limits; PyYAML's resolver and safe constructor."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            _LimitedComposer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)

else:  # pragma: no cover - PyYAML built without libyaml

    class _LineLoader(  # type: ignore[no-redef]
        yaml.reader.Reader,
        yaml.scanner.Scanner,
        yaml.parser.Parser,
        _LimitedComposer,
        SafeConstructor,
        Resolver,
    ):
        """PyYAML's own safe loader, under our composer."""

        def __init__(self, stream: str) -> None:
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)
            _LimitedComposer.__init__(self)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)


def _line(node: yaml.Node) -> int:
    return int(node.start_mark.line) + 1


def _short_tag(tag: str) -> str:
    return tag.replace("tag:yaml.org,2002:", "!!")


class _Builder:
    """Turns a composed YAML graph into plain data, recording the line of every key and item.

    PyYAML composes an alias as a second reference to the anchored node; building walks
    each reference again (so every location gets its line), which is why the walk counts
    what it builds against :data:`MAX_CONFIG_VALUES` and refuses a node that contains itself.
    """

    def __init__(self, loader: _LineLoader, path: Path, lines: LineMap) -> None:
        self.loader = loader
        self.path = path
        self.lines = lines
        self.left = MAX_CONFIG_VALUES
        self.open: set[int] = set()  # ids of the collections being built, for recursive aliases

    def fail(self, node: yaml.Node, loc: tuple[str | int, ...], message: str) -> MalformedConfigError:
        field = format_loc(loc)
        where = "" if field == "(top level)" else f"{field}: "
        return MalformedConfigError(f"{self.path}:{_line(node)}: {where}{message}")

    def build(self, node: yaml.Node, loc: tuple[str | int, ...]) -> Any:
        self.left -= 1
        if self.left < 0:
            # Name the top-level entry being expanded: that is where the bomb is.
            top = loc[:1]
            line = self.lines.get(top, _line(node))
            field = f"{format_loc(top)}: " if top else ""
            raise MalformedConfigError(
                f"{self.path}:{line}: {field}more than {MAX_CONFIG_VALUES} values once its aliases are "
                "expanded (a YAML alias bomb?); anchors and aliases may only repeat a small part"
            )
        if len(loc) > MAX_CONFIG_DEPTH:
            message = f"nested deeper than {MAX_CONFIG_DEPTH} levels once aliases are expanded"
            raise self.fail(node, loc, message)
        self.lines.setdefault(loc, _line(node))
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node, loc)
        if id(node) in self.open:
            raise self.fail(node, loc, "recursive alias: this value contains itself")
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                if node.tag != _SEQ:
                    raise self.fail(node, loc, f"unsupported YAML tag {_short_tag(node.tag)}")
                return [self.build(item, (*loc, i)) for i, item in enumerate(node.value)]
            if isinstance(node, yaml.MappingNode):
                if node.tag != _MAP:
                    raise self.fail(node, loc, f"unsupported YAML tag {_short_tag(node.tag)}")
                return self.mapping(node, loc)
            raise self.fail(node, loc, f"unexpected YAML node {type(node).__name__}")
        finally:
            self.open.discard(id(node))

    def mapping(self, node: yaml.MappingNode, loc: tuple[str | int, ...]) -> dict[Any, Any]:
        result: dict[Any, Any] = {}
        merges = [value for key, value in node.value if key.tag == _MERGE]
        # Merged mappings first, the later ones of a list first, so that earlier ones and
        # then the mapping's own keys override them, as the merge-key spec says.
        for merge in merges:
            sources = merge.value if isinstance(merge, yaml.SequenceNode) else [merge]
            for source in reversed(sources):
                if not isinstance(source, yaml.MappingNode):
                    raise self.fail(merge, loc, "a merge key (<<) takes a mapping or a list of mappings")
                result.update(self.build(source, loc))
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE:
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                raise self.fail(key_node, loc, f"a key must be a plain value, not a {kind}")
            key = self.scalar(key_node, loc)
            where = (*loc, key if isinstance(key, str | int) else str(key))
            self.lines[where] = _line(key_node)
            result[key] = self.build(value_node, where)
        return result

    def scalar(self, node: yaml.ScalarNode, loc: tuple[str | int, ...]) -> Any:
        if node.tag not in _SCALAR_TAGS:
            raise self.fail(node, loc, f"unsupported YAML tag {_short_tag(node.tag)}")
        if node.tag == _TIMESTAMP:
            # YAML 1.2 and JSON have no dates: keep what was written, as text.
            return str(node.value)
        try:
            value = self.loader.construct_object(node, deep=True)
        except (ValueError, OverflowError) as err:  # int() refuses more than 4300 digits
            if node.tag == "tag:yaml.org,2002:int":
                raise self.fail(node, loc, _TOO_LARGE) from err
            raise self.fail(node, loc, f"cannot read {str(node.value)[:40]!r}: {err}") from err
        if isinstance(value, int) and not isinstance(value, bool) and abs(value) >= _MAX_INT:
            raise self.fail(node, loc, _TOO_LARGE)
        return value


def read_config_text(path: Path, *, what: str = "", max_bytes: int = MAX_CONFIG_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes`` (see
    :mod:`wigwag.user_files`); MalformedConfigError names the file (and the line of the
    first byte that is not UTF-8). ``what`` ("macro") goes in messages."""
    return read_user_text(path, what=what, max_bytes=max_bytes, error=MalformedConfigError)


class _JsonValueError(ValueError):
    """NaN, Infinity or a huge integer in a JSON file: its text is the message."""


def _json_constant(name: str) -> Any:
    raise _JsonValueError(name)


def _json_int(text: str) -> int:
    # Checked before int(), which refuses more than 4300 digits with a ValueError.
    if len(text.lstrip("-")) > 20 or abs(int(text)) >= _MAX_INT:
        raise _JsonValueError(text)
    return int(text)


def _line_at(text: str, needle: str) -> int:
    at = text.find(needle)
    return text.count("\n", 0, at) + 1 if at >= 0 else 1


def _load_json(path: Path, text: str) -> tuple[Any, LineMap]:
    try:
        data = json.loads(text, parse_constant=_json_constant, parse_int=_json_int)
    except json.JSONDecodeError as err:
        raise MalformedConfigError(f"{path}:{err.lineno}: invalid JSON: {err.msg}") from err
    except _JsonValueError as err:
        word = str(err)
        line = _line_at(text, word)
        if word in ("NaN", "Infinity", "-Infinity"):
            raise MalformedConfigError(f"{path}:{line}: invalid JSON: {word} is not a JSON number") from err
        raise MalformedConfigError(f"{path}:{line}: {_TOO_LARGE}") from err
    except RecursionError as err:
        raise MalformedConfigError(f"{path}: JSON nested deeper than {MAX_CONFIG_DEPTH} levels") from err
    _check_json_size(path, data)
    return data, _json_lines(text)


def _check_json_size(path: Path, data: Any) -> None:
    """The limits YAML documents have: values and nesting (walked without recursion)."""
    count = 0
    stack: list[tuple[Any, int]] = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > MAX_CONFIG_VALUES:
            raise MalformedConfigError(f"{path}: more than {MAX_CONFIG_VALUES} values")
        if depth > MAX_CONFIG_DEPTH:
            raise MalformedConfigError(f"{path}: nested deeper than {MAX_CONFIG_DEPTH} levels")
        if isinstance(value, dict):
            stack.extend((item, depth + 1) for item in value.values())
        elif isinstance(value, list):
            stack.extend((item, depth + 1) for item in value)


def _json_lines(text: str) -> LineMap:
    """Where each key and item of a JSON document starts.

    JSON is YAML flow syntax, so YAML's composer finds the lines; best effort: a document
    it cannot compose gets none.
    """
    loader = _LineLoader(text)
    try:
        root = loader.get_single_node()
    except yaml.YAMLError:
        return {}
    finally:
        loader.dispose()
    lines: LineMap = {}
    stack: list[tuple[yaml.Node, tuple[str | int, ...]]] = [] if root is None else [(root, ())]
    while stack:
        node, loc = stack.pop()
        lines.setdefault(loc, _line(node))
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                lines[(*loc, str(key.value))] = _line(key)
                stack.append((value, (*loc, str(key.value))))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((item, (*loc, i)) for i, item in enumerate(node.value))
    return lines


def load_document(path: Path, *, allow_empty: bool = False) -> tuple[Any, LineMap]:
    """Parse a YAML or JSON file into plain data and a map of where each field starts.

    Raises ConfigError naming the file (and line) for anything unreadable, malformed or
    beyond the limits of this module; for an empty YAML file (or one of comments) too,
    unless ``allow_empty``, which makes it None.
    """
    text = read_config_text(path)
    if path.suffix.lower() == ".json":
        return _load_json(path, text)
    lines: LineMap = {}
    loader: _LineLoader | None = None
    try:
        # The reader refuses NUL and other control characters as soon as it is made.
        loader = _LineLoader(text)
        root = loader.get_single_node()
        if root is None:
            if allow_empty:
                return None, lines
            raise MalformedConfigError(f"{path}:1: the file is empty")
        return _Builder(loader, path, lines).build(root, ()), lines
    except yaml.reader.ReaderError as err:
        char = err.character  # the code point (an int) for text input
        # libyaml counts its position in bytes: find the character itself instead.
        at = text.find(chr(char)) if isinstance(char, int) else -1
        line = text.count("\n", 0, at) + 1 if at >= 0 else 1
        code = f"#x{char:04x}" if isinstance(char, int) else repr(char)
        raise MalformedConfigError(
            f"{path}:{line}: invalid YAML: character {code} is not allowed "
            "(NUL and control characters cannot appear in YAML)"
        ) from err
    except yaml.MarkedYAMLError as err:
        line = err.problem_mark.line + 1 if err.problem_mark else 1
        raise MalformedConfigError(f"{path}:{line}: invalid YAML: {err.problem}") from err
    except yaml.YAMLError as err:
        raise MalformedConfigError(f"Could not load YAML from {path}: {err}") from err
    finally:
        if loader is not None:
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


@overload
def line_of(lines: LineMap, loc: tuple[str | int, ...]) -> int: ...
@overload
def line_of(lines: LineMap, loc: tuple[str | int, ...], default: int | None) -> int | None: ...
def line_of(lines: LineMap, loc: tuple[str | int, ...], default: int | None = 1) -> int | None:
    """The line of the field at ``loc`` in a file read by :func:`load_document`.

    A location with no line of its own gets the line of the nearest enclosing one that
    has; when none has, ``default`` (line 1, or e.g. None to tell "no line" apart).
    """
    for end in range(len(loc), -1, -1):
        if loc[:end] in lines:
            return lines[loc[:end]]
    return default


def format_loc(loc: tuple[str | int, ...], *, top: str = "(top level)") -> str:
    """How a field's location reads in messages: ``transitions[2].with``; ``top`` for ``()``."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or top


def load_model(model: type[Model], path: Path, data: Any = None, lines: LineMap | None = None) -> Model:
    """Validate a file (or already loaded ``data``) into ``model``; errors name file:line: field."""
    if data is None:
        data, lines = load_document(path)
    lines = lines or {}
    try:
        return model.model_validate(data)
    except ValidationError as err:
        messages = []
        problems = err.errors()
        for problem in problems[:_MAX_REPORTED]:
            loc = tuple(p for p in problem["loc"] if isinstance(p, str | int))
            message = problem["msg"].removeprefix("Value error, ")  # pydantic's wording, not the user's
            if problem["type"] == "extra_forbidden" and loc:
                known = _field_names(model, loc[:-1])
                close = difflib.get_close_matches(str(loc[-1]), known, n=1)
                message = f"unknown key {loc[-1]!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
                if known:
                    message += f"; allowed: {', '.join(known)}"
            where = f"{format_loc(loc)}: " if loc else ""  # a whole-model check names its fields
            messages.append(f"{path}:{line_of(lines, loc)}: {where}{message}")
        if len(problems) > _MAX_REPORTED:
            messages.append(f"{path}: ... and {len(problems) - _MAX_REPORTED} more problems")
        raise ConfigError("\n".join(messages)) from err


def _option_type(annotation: Any) -> Any:
    """``annotation`` when pydantic can validate it, else Any (the factory checks it)."""
    try:
        TypeAdapter(annotation, config=ConfigDict(arbitrary_types_allowed=True))
    except Exception:  # pydantic raises several types for annotations it cannot handle
        return Any
    return annotation


def options_model(
    factory: Callable[..., object],
    *,
    name: str,
    exclude: Collection[str] = (),
    types: Mapping[str, Any] | None = None,
) -> type[BaseModel]:
    """A pydantic model of ``factory``'s keyword options, from its signature and type hints,
    so that an options file is validated (types, unknown keys with a hint) before the
    factory runs. ``**kwargs`` in the signature lets unknown keys through; ``types``
    replaces the annotation of some options (to add bounds)."""
    target = factory.__init__ if isinstance(factory, type) else factory  # type: ignore[misc]
    try:
        hints = typing.get_type_hints(target)
    except Exception:  # an unresolvable annotation: validate names, leave types to the factory
        hints = {}
    fields: dict[str, Any] = {}
    extra = "forbid"
    for parameter in inspect.signature(factory).parameters.values():
        if parameter.kind is inspect.Parameter.VAR_KEYWORD:
            extra = "allow"
            continue
        if parameter.kind is inspect.Parameter.VAR_POSITIONAL or parameter.name in exclude:
            continue
        default = ... if parameter.default is inspect.Parameter.empty else parameter.default
        annotation = (types or {}).get(parameter.name, hints.get(parameter.name, Any))
        fields[parameter.name] = (_option_type(annotation), default)
    config = ConfigDict(extra=extra, arbitrary_types_allowed=True)  # type: ignore[typeddict-item]
    model: type[BaseModel] = create_model(name, __config__=config, **fields)
    return model


def load_options(
    path: Path,
    factory: Callable[..., object],
    *,
    name: str,
    exclude: Collection[str] = (),
    types: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The keyword options in a YAML (or JSON) mapping file, validated against ``factory``'s
    signature (see :func:`options_model`); only the options the file gives are returned,
    none for an empty file. ConfigError names file, line and option."""
    data, lines = load_document(path, allow_empty=True)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:1: {name} must be a mapping of option: value, got {type(data).__name__}")
    validated = load_model(options_model(factory, name=name, exclude=exclude, types=types), path, data, lines)
    return given_options(validated)


def given_options(validated: BaseModel) -> dict[str, Any]:
    """The options an :func:`options_model` instance was given (none of its defaults),
    with any extra ones a ``**kwargs`` factory lets through."""
    fields = type(validated).model_fields
    given = {key: getattr(validated, key) for key in validated.model_fields_set if key in fields}
    return given | dict(validated.model_extra or {})


#: Former names of shipped configurations, still accepted wherever a shipped name is
#: (``--hands seed002``, ``wigwag check seed002``, ``show``, pipeline configs): kind → {old: new}.
#: The finger-code tables were named after the published system they come from (seed 002,
#: see docs/seeds.md); their names now say what they hold.
SHIPPED_ALIASES: dict[str, dict[str, str]] = {
    "finger_codes": {"seed002": "finger_bits", "seed002_literal": "finger_bits_literal"},
    "teleop": {"seed002": "finger_bits", "seed002_literal": "finger_bits_literal"},
}


def shipped_configs(kind: str, *, aliases: bool = False) -> dict[str, Path]:
    """Shipped configurations of one kind (``gestures``, ``teleop``), by name; with
    ``aliases`` their former names (:data:`SHIPPED_ALIASES`) too, after the current ones."""
    folder = resources.files("wigwag") / "configs" / kind
    found: dict[str, Path] = {}
    for entry in folder.iterdir():
        name = entry.name
        if name.endswith((".yaml", ".yml", ".json")):
            found[name.rsplit(".", 1)[0]] = Path(str(entry))
    found = dict(sorted(found.items()))
    if aliases:
        found |= {old: found[new] for old, new in SHIPPED_ALIASES.get(kind, {}).items() if new in found}
    return found


def shipped_aliases(kind: str) -> dict[str, list[str]]:
    """The former names of each shipped configuration of ``kind`` that has one."""
    former: dict[str, list[str]] = {}
    for old, new in SHIPPED_ALIASES.get(kind, {}).items():
        former.setdefault(new, []).append(old)
    return former


def resolve_config(kind: str, name_or_path: str | Path) -> Path:
    """A shipped configuration's path from its name, or the given path if it exists."""
    path = Path(name_or_path)
    if path.suffix and path.exists():
        return path
    shipped = shipped_configs(kind, aliases=True)
    if str(name_or_path) in shipped:
        return shipped[str(name_or_path)]
    if path.exists():
        return path
    current = list(shipped_configs(kind))
    close = difflib.get_close_matches(str(name_or_path), current, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ConfigError(
        f"No {kind} configuration {str(name_or_path)!r}{hint}: not a file, and not one of the shipped "
        f"{kind} sets: {', '.join(current) or 'none'}"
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
