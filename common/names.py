"""The rule every registry keeps for the names of what it adds (robots, tasks, methods,
experiments); here, below every layer, so that each registry can use it."""

from __future__ import annotations

from collections.abc import Iterable


def check_new_name(what: str, name: str, taken: Iterable[str], also: str = "_") -> None:
    """The rule every registry keeps: a new ``what``'s name is letters, digits and the
    characters of ``also``, and not ``taken`` already (ValueError saying which is broken)."""
    if not name or not name.translate({ord(c): None for c in also}).isalnum():
        allowed = "letters, digits" + "".join(f", {c}" for c in also)
        raise ValueError(f"a {what} name is {allowed}, got {name!r}")
    if name in taken:
        raise ValueError(f"a {what} named {name!r} is registered already")
