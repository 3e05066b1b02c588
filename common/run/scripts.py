"""Glue for the experiment scripts of ``docs/results/``: each changes one piece of the product
in its own process (a setting with no option: :func:`common.run.pipeline.change_embedding_config`),
then runs the experiment as ``run_local.py --inproc`` does, with its own command line recorded
in ``results.json`` so that the run can be made again."""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Callable
from pathlib import Path

from common.run import inproc
from common.run.experiment import RunConfig, add_run_args, parse_run_args, run_config_from_args
from common.run.results import RunResults

_ROOT = Path(__file__).resolve().parents[2]


def script_command(script: str | Path, argv: list[str] | None = None) -> str:
    """``python <script from the repo root> <argv>`` (default: this process's arguments)."""
    path = Path(script).resolve().relative_to(_ROOT).as_posix()
    return shlex.join(["python", path, *(sys.argv[1:] if argv is None else argv)])


def run_script(cfg: RunConfig, script: str | Path) -> RunResults:
    """Run ``cfg`` in this process, printing progress, as the script ``script`` (its
    ``__file__``) invoked with this process's arguments."""
    return inproc.run_inproc(cfg, say=lambda msg: print(msg, flush=True),
                             command=script_command(script))


def run_patched(script: str | Path, description: str,
                patch: Callable[[argparse.Namespace], None],
                add_args: Callable[[argparse.ArgumentParser], None] | None = None) -> int:
    """The ``main`` of a script that takes ``run_local.py``'s options (and its own, from
    ``add_args``): parse them, ``patch(options)`` the product in this process, then read the
    run's configuration (so that what the patch registers, a task or an experiment's proxies,
    is what the options are checked against) and :func:`run_script` it; returns the exit
    status."""
    p = argparse.ArgumentParser(description=description)
    if add_args is not None:
        add_args(p)
    add_run_args(p)
    ns = parse_run_args(p, whole=False)
    patch(ns)
    try:
        cfg = run_config_from_args(ns)
    except ValueError as exc:   # e.g. a proxy that the patch did not register
        p.error(str(exc))
    run_script(cfg, script)
    return 0
