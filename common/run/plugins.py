"""Plugins: Python modules a run imports before it reads its options, to register robots,
tasks, experiments or embedding methods of the user's own (``--plugins``; docs/extending.md).

A plugin is a module name importable from ``sys.path`` (``my_lab.tasks``) or the path of a
``.py`` file. Importing it runs it, so a plugin is the user's own code, as trusted as any script
they run; only a command line (or a ``RunConfig`` made in code) names one, never a message or a
file the library reads. Each is imported once per process; every process of a distributed run
imports the run's plugins (the launcher passes ``--plugins`` on to its services).
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path
from types import ModuleType

from common.run.fingerprint import code_digest

_LOADED: dict[str, ModuleType] = {}

PLUGINS_HELP = ("Python modules (names, or paths of .py files) imported before anything else, "
                "to register robots, tasks, experiments or embedding methods of your own "
                "(docs/extending.md)")


def add_plugin_args(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--plugins``, as every command takes it (read first by :func:`plugins_in_argv`)."""
    parser.add_argument("--plugins", nargs="+", default=(), metavar="MODULE_OR_FILE",
                        help=PLUGINS_HELP)


def load_plugins(names: Iterable[str]) -> list[ModuleType]:
    """Import each plugin (a module name or a ``.py`` path) once; returns the modules.
    Raises ImportError naming the plugin if one cannot be found."""
    return [_load(name) for name in names]


def plugins_in_argv(argv: Sequence[str] | None = None) -> list[str]:
    """The plugins a command line names with ``--plugins`` (default: this process's), read
    before the rest of it so that the options can be checked against what they register."""
    p = argparse.ArgumentParser(add_help=False)
    add_plugin_args(p)
    ns, _ = p.parse_known_args(sys.argv[1:] if argv is None else list(argv))
    return list(ns.plugins)


def plugins_digest(names: Iterable[str]) -> str | None:
    """A hash of the plugins' source (what of it can change a result: ``code_digest``), so a
    run made with an edited plugin is not taken for one made before; None without plugins."""

    names = list(names)
    if not names:
        return None
    h = hashlib.sha256()
    for name in names:
        h.update(name.encode())
        h.update(code_digest(_source(name)))
    return h.hexdigest()[:16]


def _load(name: str) -> ModuleType:
    if name in _LOADED:
        return _LOADED[name]
    if name.endswith(".py"):
        path = _source(name)
        module_name = "ifs_plugin_" + hashlib.sha256(str(path).encode()).hexdigest()[:12]
        spec = importlib.util.spec_from_file_location(module_name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        spec.loader.exec_module(module)
    else:
        module = importlib.import_module(name)
    _LOADED[name] = module
    return module


def _source(name: str) -> Path:
    """The file a plugin is read from."""
    if name.endswith(".py"):
        path = Path(name).resolve()
        if not path.is_file():
            where = "" if Path(name).is_absolute() else f" (relative to {Path.cwd()})"
            raise ImportError(f"plugin {name!r}: no such file{where}")
        return path
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ImportError(f"plugin {name!r}: no module of that name on sys.path")
    return Path(spec.origin)
