"""Declarative checks of option values: each is a rule that a RunConfig field declares once
(``option(..., check=at_least(0))``), that the command line applies when it parses the option
(argparse's one-line ``error:`` and exit 2, before any work) and that ``RunConfig`` applies
when made in code (ValueError): the same rule, in one place.

A check is called as ``check(value, name)`` and raises ValueError saying what ``name`` needs;
None (an option left to its default) is never checked. The maths' own checks
(``check_velocity_weight``, ``check_min_gain``, ...) become checks with :func:`rule`.
"""

from __future__ import annotations

import argparse
import math
import numbers
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

Check = Callable[[Any, str], None]
"""``check(value, name)``: returns if ``value`` is acceptable, else raises ValueError."""


def _number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return float(value)


def at_least(low: float) -> Check:
    """A finite number ≥ ``low``."""
    def check(value: Any, name: str) -> None:
        if value is not None and _number(value, name) < low:
            raise ValueError(f"{name} must be >= {low:g}, got {value!r}")
    return check


def above(low: float) -> Check:
    """A finite number > ``low``."""
    def check(value: Any, name: str) -> None:
        if value is not None and _number(value, name) <= low:
            raise ValueError(f"{name} must be > {low:g}, got {value!r}")
    return check


positive = above(0)
"""A finite number > 0."""


def in_range(low: float, high: float) -> Check:
    """A finite number in ``[low, high)``."""
    def check(value: Any, name: str) -> None:
        if value is not None and not low <= _number(value, name) < high:
            raise ValueError(f"{name} must be in [{low:g}, {high:g}), got {value!r}")
    return check


def fraction(value: Any, name: str) -> None:
    """A finite number in [0, 1)."""
    if value is not None and not 0.0 <= _number(value, name) < 1.0:
        raise ValueError(f"{name} must be in [0, 1), got {value!r}")


def rule(fn: Callable[[Any], None]) -> Check:
    """A check from a function of the value alone that raises ValueError (the maths' own)."""
    def check(value: Any, name: str) -> None:
        if value is not None:
            fn(value)
    return check


def writable_dir(value: Any, name: str) -> None:
    """A folder that exists and can be written, or that can be made: its nearest existing
    parent is a writable folder. Nothing is created."""
    if value is None:
        return
    path = Path(value).expanduser().absolute()
    if path.exists() and not path.is_dir():
        raise ValueError(f"{name} {str(value)!r}: {path} exists and is not a folder")
    existing = path
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{name} {str(value)!r}: cannot be made, {existing} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{name} {str(value)!r}: cannot be written, {existing} is not "
                         "writable")


def each(check: Check) -> Check:
    """``check`` on every item of a sequence (an option that takes several words)."""
    def check_all(value: Any, name: str) -> None:
        for item in value or ():
            check(item, name)
    return check_all


def checked_type(parse: Callable[[str], Any], check: Check | None, name: str
                 ) -> Callable[[str], Any]:
    """An argparse ``type``: ``parse`` the text, then ``check`` it; a refusal is
    ArgumentTypeError, so argparse says ``argument --NAME: <why>`` and exits 2. A text that
    does not parse keeps argparse's own "invalid int value" message."""
    if check is None:
        return parse

    def parse_and_check(text: str) -> Any:
        value = parse(text)
        try:
            check(value, name)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return value

    parse_and_check.__name__ = getattr(parse, "__name__", "value")
    return parse_and_check


__all__ = ["Check", "above", "at_least", "checked_type", "each", "in_range", "positive",
           "rule", "writable_dir"]
