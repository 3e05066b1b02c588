"""Options declared once: a config dataclass's field carries its command-line help.

    @dataclass(frozen=True)
    class Config:
        seed: int = option(0, "seed of every random draw", metavar="N")

    add_options(parser, Config, ("seed",))      # --seed N: ... (default 0).

The flag is the field's name with dashes (``--seed``, ``--dtw-band``), its type the field's
annotation (``int | None`` parses an int; ``tuple[str, ...]`` takes one or more words), its
default the field's default, and ``(default …)`` is added to the help from that default, or
from ``default_text`` where the default is decided later (e.g. "the experiment's").

``check=`` (:mod:`common.run.checks`: ``at_least(0)``, ``positive``, ``writable_dir``, ...)
is the field's rule: the parser applies it to the option's value (a refusal is argparse's
one-line ``error:`` and exit 2) and :func:`check_fields` to a config made in code (ValueError).
"""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from collections.abc import Callable, Iterable
from typing import Any

from common.run.checks import Check, checked_type, each

Options = argparse.ArgumentParser | argparse._ArgumentGroup
"""Where options are added: a parser, or one of its groups (``--help`` lists them apart)."""


def option(default: Any, help: str, *, metavar: str | None = None, choices: Any = None,
           parse: Callable[[str], Any] | None = None,
           default_text: str | Callable[[], str] | None = None,
           check: Check | None = None) -> Any:
    """A dataclass field that is also the option ``--<name>``: ``help`` is its one description,
    ``choices`` or ``parse`` (a function of the text) override the annotation's type,
    ``default_text`` says the default in words (a callable is read when the parser is made)
    and ``check`` is the rule its value keeps (of each word, for an option of several)."""
    return dataclasses.field(default=default, metadata={
        "help": help, "metavar": metavar, "choices": choices, "parse": parse,
        "default_text": default_text, "check": check})


def help_text(f: dataclasses.Field) -> str:
    """The option's help with its default: ``text (default X).``; no default said where it is
    None and no ``default_text`` is given."""
    text, said = f.metadata["help"], f.metadata.get("default_text")
    if callable(said):
        said = said()
    if said is None and f.default is not None:
        said = f"{f.default:g}" if isinstance(f.default, float) else str(f.default)
    return text if said is None else f"{text.rstrip('.')} (default {said})."


def _parsed_type(annotation: Any) -> tuple[Any, bool]:
    """(the type one word parses to, whether the option takes one or more words)."""
    if isinstance(annotation, types.UnionType):
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    if typing.get_origin(annotation) is tuple:
        return typing.get_args(annotation)[0], True
    return annotation, False


def add_options(parser: Options, cls: type, names: Iterable[str]) -> None:
    """Add the options of ``cls``'s fields ``names`` (each declared with :func:`option`)."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in names:
        f = fields[name]
        kind, many = _parsed_type(hints[name])
        kwargs: dict[str, Any] = {"dest": name, "default": f.default, "help": help_text(f)}
        if f.metadata.get("choices") is not None:
            kwargs["choices"] = f.metadata["choices"]
        else:
            kwargs["type"] = checked_type(f.metadata.get("parse") or kind,
                                          f.metadata.get("check"), name)
        if many:
            kwargs["nargs"] = "+"
        if f.metadata.get("metavar"):
            kwargs["metavar"] = f.metadata["metavar"]
        parser.add_argument("--" + name.replace("_", "-"), **kwargs)


def check_fields(config: object) -> None:
    """Apply every field's declared ``check`` to its value (ValueError naming the field), and
    refuse a non-integer where the annotation says int: the rules the parser applies to the
    options, applied to a config made in code."""
    hints = typing.get_type_hints(type(config))
    for f in dataclasses.fields(config):
        value, check = getattr(config, f.name), f.metadata.get("check")
        kind, many = _parsed_type(hints[f.name])
        if kind is int and value is not None and (isinstance(value, bool)
                                                  or not isinstance(value, int)):
            raise ValueError(f"{f.name} must be an integer, got {value!r}")
        if check is not None:
            (each(check) if many else check)(value, f.name)
