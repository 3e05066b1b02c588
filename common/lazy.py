"""Package exports that load on first use.

A command run as ``python -m package.module`` imports ``package`` first; if its ``__init__``
imported numpy or torch eagerly, the command could no longer limit BLAS/OpenMP threads before
they load (:mod:`common.run.threads`). Such packages name their exports here instead.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` for ``package`` that imports ``package.<exports[name]>`` the
    first time ``name`` is asked for."""

    def getattr_(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{exports[name]}"), name)

    return getattr_
