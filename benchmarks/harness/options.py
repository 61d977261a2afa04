"""One convention for the options of ``auv-bench perf`` / ``study`` / ``demo`` commands: a
study module exports a frozen dataclass of its options (a subclass of :class:`Options`, each
field declared with :func:`option`) and ``run(options)``; the CLI builds the sub-command's
parser from the dataclass (:func:`build_parser`) and calls ``run``, and no module keeps an
argparse parser of its own.

A field's command-line form follows from its type (``typing.get_type_hints``): ``bool`` is a
``store_true`` flag, ``int`` / ``float`` / ``str`` / ``Path`` the converter, ``X | None`` the
converter of ``X``, ``tuple[X, ...]`` one or more values (``nargs="+"``); the flag is the
field's name with dashes (``reference_step`` -> ``--reference-step``) unless
:func:`option` says otherwise. A check across fields goes in ``__post_init__``, raising
:class:`~benchmarks.harness.errors.UsageError`: the parser reports it as its own error.
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from collections.abc import Callable, Sequence
from dataclasses import MISSING, dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from benchmarks.harness.errors import UsageError
from benchmarks.harness.helptext import PlainHelpFormatter
from benchmarks.harness.provenance import command_text

__all__ = [
    "Options",
    "add_arguments",
    "build_parser",
    "command_line",
    "from_namespace",
    "option",
    "parse",
    "positive_int",
]

_CLI = "auv_bench_cli"  # the metadata key of a field's command-line form
OptionsT = TypeVar("OptionsT", bound="Options")


@dataclass(frozen=True)
class Options:
    """Base of a study's options: its fields are the command's arguments (:func:`option`).

    Attributes:
        command: the command as typed, shell-quoted (``auv-bench study X --out Y``), for
            the reports that record it; set by :func:`parse`, not an argument.
    """

    command: str = field(default="", kw_only=True, metadata={_CLI: None})


def option(
    default: Any = MISSING,
    *,
    help: str | None = None,  # argparse's name
    positional: bool = False,
    flag: str | None = None,
    nargs: str | int | None = None,
    choices: Sequence[Any] | None = None,
    metavar: str | tuple[str, ...] | None = None,
    type: Callable[[str], Any] | None = None,  # argparse's name
) -> Any:
    """A dataclass field with its command-line form: ``help``; ``positional`` (an argument,
    optional when it has a default); ``flag`` (else ``--<name-with-dashes>``); ``nargs``,
    ``choices``, ``metavar`` and ``type`` (a converter in place of the annotation's) as
    argparse takes them. A list or dict default is given as a tuple or a factory-free value:
    options are immutable."""
    cli = {
        "help": help,
        "positional": positional,
        "flag": flag,
        "nargs": nargs,
        "choices": tuple(choices) if choices is not None else None,
        "metavar": metavar,
        "type": type,
    }
    return field(default=default, metadata={_CLI: cli})


def positive_int(text: str) -> int:
    """An argparse converter: an integer >= 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def _form(annotation: Any) -> tuple[Callable[[str], Any] | None, bool, bool]:
    """``(converter, many, is_bool)`` of a field's type."""
    origin = typing.get_origin(annotation)
    if origin in (types.UnionType, typing.Union):
        rest = [a for a in typing.get_args(annotation) if a is not type(None)]
        return _form(rest[0]) if len(rest) == 1 else (None, False, False)
    if origin in (tuple, list):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        inner, _, _ = _form(args[0]) if args else (None, False, False)
        return inner, True, False
    if annotation is bool:
        return None, False, True
    if annotation in (int, float, str, Path):
        return annotation, False, False
    return None, False, False


def build_parser(cls: type[Options], prog: str, description: str | None) -> argparse.ArgumentParser:
    """The argparse parser of the options dataclass ``cls`` (``prog``: the command's name in
    usage messages, ``description``: its ``--help`` text, reST printed plain)."""
    parser = argparse.ArgumentParser(
        prog=prog, description=description, formatter_class=PlainHelpFormatter
    )
    add_arguments(parser, cls)
    return parser


def add_arguments(parser: argparse.ArgumentParser, cls: type[Options]) -> None:
    """Add the arguments of the options dataclass ``cls`` to ``parser`` (for a command
    whose parser the CLI builds itself, ``auv-bench demo``)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        cli = f.metadata.get(_CLI)
        if cli is None:
            continue
        converter, many, is_bool = _form(hints[f.name])
        kwargs: dict[str, Any] = {"help": cli["help"]}
        required = f.default is MISSING and f.default_factory is MISSING
        if is_bool:
            kwargs["action"] = "store_true"
        else:
            kwargs["type"] = cli["type"] or converter
            nargs = cli["nargs"] or ("+" if many else None)
            if nargs is not None:
                kwargs["nargs"] = nargs
            if cli["choices"] is not None:
                kwargs["choices"] = cli["choices"]
            if cli["metavar"] is not None:
                kwargs["metavar"] = cli["metavar"]
        if not required:
            kwargs["default"] = f.default
        if cli["positional"]:
            if not required and "nargs" not in kwargs:
                kwargs["nargs"] = "?"
            parser.add_argument(f.name, **kwargs)
        else:
            flag = cli["flag"] or "--" + f.name.replace("_", "-")
            parser.add_argument(flag, dest=f.name, required=required, **kwargs)


def from_namespace(cls: type[OptionsT], namespace: argparse.Namespace, command: str) -> OptionsT:
    """The options ``cls`` from a parsed namespace holding (at least) their fields."""
    values = {}
    for f in dataclasses.fields(cls):
        if f.metadata.get(_CLI) is not None:
            value = getattr(namespace, f.name)
            values[f.name] = tuple(value) if isinstance(value, list) else value
    return cls(**values, command=command)


def parse(
    cls: type[OptionsT], argv: Sequence[str], prog: str, description: str | None = None
) -> OptionsT:
    """The options ``cls`` of the command line ``argv``; a value the options refuse
    (``__post_init__``'s :class:`~benchmarks.harness.errors.UsageError`) is a usage error
    of the parser (exit status 2 and the message)."""
    parser = build_parser(cls, prog, description)
    namespace = parser.parse_args(list(argv))
    try:
        return from_namespace(cls, namespace, command_text(prog, list(argv)))
    except UsageError as exc:
        parser.error(str(exc))


def command_line(
    cls: type[OptionsT],
    run: Callable[[OptionsT], int | None],
    default_prog: str,
    description: str | None,
) -> Callable[..., int]:
    """A ``main(argv=None, prog=None) -> int`` for ``python -m`` and tests: parse ``argv``
    (default ``sys.argv[1:]``) under the name ``prog`` (default ``default_prog``), run."""

    def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
        import sys

        words = sys.argv[1:] if argv is None else argv
        name = prog or default_prog
        try:
            code = run(parse(cls, words, name, description))
        except UsageError as exc:  # bad input found while running: as argparse reports it
            sys.stderr.write(f"{name}: error: {exc}\n")
            raise SystemExit(2) from None
        return 0 if code is None else int(code)

    return main
