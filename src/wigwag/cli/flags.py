"""Command-line flags made from the pipeline spec, so that each option is declared once.

:func:`spec_command` turns a command function that takes ``spec: PipelineSpec`` into a
Typer command with one flag per spec field the command uses (:data:`wigwag.spec.COMMANDS`),
plus ``--config FILE`` (a spec in YAML that the flags override) and ``--print-config``
(print the spec the command line amounts to and exit). A flag's old spellings
(:data:`wigwag.spec.RENAMED_FLAGS`) are hidden options that set the same field.
"""

from __future__ import annotations

import functools
import inspect
import types
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console
from rich.markup import escape

from wigwag.config import resolve_config
from wigwag.errors import WigwagError
from wigwag.spec import Flag, PipelineSpec, apply_flags, command_spec, flags_of, load_spec, spec_yaml

__all__ = ["print_spec", "spec_command"]

_Keyword = inspect.Parameter.KEYWORD_ONLY
_Result = TypeVar("_Result")


def _base_type(annotation: Any) -> Any:
    """The plain type under Annotated / Optional (``Annotated[float, Field] | None`` → float)."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) is Annotated:
        return _base_type(args[0])
    if len(args) == 1 and typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return _base_type(args[0])
    return annotation


#: The help panel of each spec section's flags, where it is not the section's name.
_PANELS = {"sinks": "Outputs", "nodes": "ROS 2 nodes"}


def _help(flag: Flag) -> str:
    # The help is rich markup: "[default: 15]" unescaped is read as a style and dropped.
    if flag.default is True:
        return escape(f"{flag.help} [default: on; {_negative(flag)} turns it off]")
    if flag.default in (None, False, (), ""):
        return escape(flag.help)
    default = ",".join(map(str, flag.default)) if isinstance(flag.default, tuple) else flag.default
    return escape(f"{flag.help} [default: {default}]")


def _negative(flag: Flag) -> str:
    return f"--no-{flag.name.removeprefix('--')}"


def _parameter_name(flag: Flag) -> str:
    return flag.name.removeprefix("--").replace("-", "_")


def _parameters(flag: Flag) -> list[inspect.Parameter]:
    """The Typer parameters for one flag, none when the field has no command-line form.

    A switch is two options: ``--show`` in the help, and ``--no-show`` (to turn off what a
    ``--config`` turns on) left out of it. As one ``--show/--no-show`` option its second
    name takes a column of its own, and at 80 columns that column cut the long names
    (``--min-detection-c…``) and left the help a 19-character strip.
    """
    name = _parameter_name(flag)
    base = _base_type(flag.annotation)
    origin = typing.get_origin(base)
    panel = _PANELS.get(flag.path[0], flag.path[0].capitalize())
    option: Any
    if base is bool:
        # An empty metavar: a switch takes no value, so no "<bool>" beside it.
        option = Annotated[
            bool | None, typer.Option(flag.name, help=_help(flag), rich_help_panel=panel, metavar="")
        ]
        off = Annotated[bool, typer.Option(_negative(flag), hidden=True)]
        return [
            inspect.Parameter(name, _Keyword, default=None, annotation=option),
            inspect.Parameter(_NEGATIVE + name, _Keyword, default=False, annotation=off),
        ]
    if origin is tuple and typing.get_args(base)[-1] is Ellipsis:
        option = Annotated[list[str] | None, typer.Option(flag.name, help=_help(flag), rich_help_panel=panel)]
    elif origin is tuple:
        option = Annotated[str | None, typer.Option(flag.name, help=_help(flag), rich_help_panel=panel)]
    elif base in (str, int, float, Path):
        option = Annotated[
            base | None, typer.Option(flag.name, help=_help(flag), show_default=False, rich_help_panel=panel)
        ]
    else:
        return []
    return [inspect.Parameter(name, _Keyword, default=None, annotation=option)]


#: The prefix of a switch's ``--no-`` parameter (``no_show`` is ``--no-show``).
_NEGATIVE = "no_"


def _alias_parameters(flag: Flag) -> list[tuple[str, inspect.Parameter]]:
    """A hidden parameter per old spelling of ``flag`` (two for a switch: ``--guard`` and
    ``--no-guard``), named as the old flag's was, so that a caller of the command function
    may still pass it (``run(world="warehouse")``); by the name of the flag's own parameter
    it is folded into (:func:`_alias_values`)."""
    template = {p.name: p for p in _parameters(flag)}
    name = _parameter_name(flag)
    parameters = []
    for alias in flag.aliases:
        old = alias.removeprefix("--").replace("-", "_")
        spellings = [(name, old, alias)]
        if _base_type(flag.annotation) is bool:
            spellings.append((_NEGATIVE + name, _NEGATIVE + old, f"--no-{alias.removeprefix('--')}"))
        for target, parameter, spelling in spellings:
            own = template[target]
            base: Any = typing.get_args(own.annotation)[0]
            option: Any = Annotated[base, typer.Option(spelling, hidden=True)]
            parameters.append((target, own.replace(name=parameter, annotation=option)))
    return parameters


def _alias_values(values: dict[str, Any], aliases: dict[str, str]) -> None:
    """Fold the values of old spellings (``aliases``: parameter → the flag's own parameter)
    into their flags' parameters, in place; a flag given in both spellings is refused (a
    repeatable one collects both)."""
    for key, target in aliases.items():
        value = values.pop(key, None)
        if value is None or value is False:
            continue
        given = values.get(target)
        if isinstance(given, list):
            values[target] = [*given, *value]
        elif given is None or given is False:
            values[target] = value
        else:
            flag = "--" + target.removeprefix(_NEGATIVE).replace("_", "-")
            raise WigwagError(f"{flag} is given twice (once in an old spelling); give it once")


def _switch_values(values: dict[str, Any], switches: set[str]) -> None:
    """Fold each switch's ``--no-`` option into its own value (False), in place: both
    given is refused, as a command line that says two things."""
    for name in switches:
        off = values.pop(_NEGATIVE + name, False)
        if not off:
            continue
        flag = "--" + name.replace("_", "-")
        if values.get(name):
            raise WigwagError(f"{flag} and --no-{flag[2:]} say opposite things; give one of them")
        values[name] = False


#: ``--config`` and ``--print-config``, which every spec command takes besides its flags.
_SPEC_PARAMETERS = [
    inspect.Parameter(
        "config",
        _Keyword,
        default=None,
        annotation=Annotated[
            Path | None,
            typer.Option(
                help="A pipeline spec (YAML, or a shipped name: camera_marshalling) that "
                "the other options override; a switch --NAME also takes --no-NAME, to "
                "turn off what the spec turns on."
            ),
        ],
    ),
    inspect.Parameter(
        "print_config",
        _Keyword,
        default=False,
        annotation=Annotated[
            bool, typer.Option("--print-config", help="Print the spec this command line amounts to.")
        ],
    ),
]


def spec_command(command: str) -> Callable[[Callable[..., _Result]], Callable[..., _Result]]:
    """Decorate ``func(*, spec, **own) -> int`` into a command taking ``command``'s spec
    flags, ``--config`` and ``--print-config`` besides its own parameters (with
    ``--print-config`` it prints the spec and returns None). A ``func`` with a
    ``flags_given`` parameter also gets the flags given (parameter name → value), as
    ``from_config`` whether ``--config`` was, and ``print_config``, to write them over
    another spec (``replay``: the recorded one) and print that one."""

    def decorate(func: Callable[..., _Result]) -> Callable[..., _Result]:
        own = inspect.signature(func)
        hints = typing.get_type_hints(func, include_extras=True)
        own_parameters = [
            p.replace(annotation=hints.get(p.name, p.annotation))
            for p in own.parameters.values()
            if p.name not in ("spec", "flags_given", "from_config", "print_config")
        ]
        wants_flags = "flags_given" in own.parameters
        flags = flags_of(command)
        old_spellings = [spelling for flag in flags for spelling in _alias_parameters(flag)]
        aliases = {p.name: target for target, p in old_spellings}
        flag_parameters = [*(p for flag in flags for p in _parameters(flag)), *(p for _, p in old_spellings)]
        switches = {_parameter_name(f) for f in flags if _base_type(f.annotation) is bool}
        flag_names = {_parameter_name(f) for f in flags if _parameters(f)}
        clash = (flag_names | set(aliases)) & {p.name for p in own_parameters}
        assert not clash, f"{command}: parameters declared twice: {clash}"
        parameters = [
            *[p for p in own_parameters if p.default is inspect.Parameter.empty],
            *[p for p in own_parameters if p.default is not inspect.Parameter.empty],
            *flag_parameters,
            *_SPEC_PARAMETERS,
        ]

        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            bound = inspect.Signature(parameters).bind(*args, **kwargs)
            values = dict(bound.arguments)
            _alias_values(values, aliases)
            _switch_values(values, switches)
            config: Path | None = values.pop("config", None)
            print_config: bool = values.pop("print_config", False)
            given = {name: values.pop(name) for name in list(values) if name in flag_names}
            spec = spec_from_command_line(command, config, given)
            if wants_flags:
                # The command derives its own spec (replay: the recorded one), and prints that.
                values["flags_given"] = {name: value for name, value in given.items() if value is not None}
                values["from_config"] = config is not None
                values["print_config"] = print_config
            elif print_config:
                print_spec(spec)
                return 0 if own.return_annotation in (int, "int") else None
            return func(spec=spec, **values)

        wrapper.__signature__ = inspect.Signature(parameters)  # type: ignore[attr-defined]
        wrapper.__annotations__ = {p.name: p.annotation for p in parameters} | {"return": hints.get("return")}
        del wrapper.__wrapped__  # Typer must read the generated signature, not func's
        return wrapper

    return decorate


def print_spec(spec: PipelineSpec) -> None:
    """``--print-config``: the spec as the YAML ``--config`` reads, on standard output."""
    Console(soft_wrap=True).print(spec_yaml(spec), end="", highlight=False, markup=False)


def spec_from_command_line(command: str, config: Path | None, given: dict[str, Any]) -> PipelineSpec:
    """The spec of ``command``: the ``--config`` file's (else the command's defaults) with
    the flags given written over it."""
    loaded = None if config is None else load_spec(resolve_config("pipeline", config))
    base = command_spec(command, loaded)
    return apply_flags(base, command, given)
