"""Glue for the experiment scripts of ``docs/results/``: each patches one piece of the product in
its own process, then runs the experiment as ``run_local.py --inproc`` does, with its own
command line recorded in ``results.json`` so that the run can be made again."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

from common import inproc
from common.experiment import RunConfig
from common.results import RunResults

_ROOT = Path(__file__).resolve().parent.parent


def script_command(script: str | Path, argv: list[str] | None = None) -> str:
    """``python <script from the repo root> <argv>`` (default: this process's arguments)."""
    path = Path(script).resolve().relative_to(_ROOT).as_posix()
    return shlex.join(["python", path, *(sys.argv[1:] if argv is None else argv)])


def run_script(cfg: RunConfig, script: str | Path) -> RunResults:
    """Run ``cfg`` in this process, printing progress, as the script ``script`` (its
    ``__file__``) invoked with this process's arguments."""
    return inproc.run_inproc(cfg, say=lambda msg: print(msg, flush=True),
                             command=script_command(script))
