"""``python -m common.evaluation --jobs N``: the sweep's seeds split over N worker processes.

Each worker is the same command on its share of the seeds (every run of one seed in one worker,
so a seed's skills are learned once), run without a report; the parent then collects every
finished run and writes the one report. A run is deterministic for its seed whichever process
makes it, so N changes the wall time, not a figure (``tests/evaluation/test_parallel.py``).
Workers share the skill cache, whose entries are written whole (``common.run.skills``).
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import replace

from common.evaluation.execute import Outcome, finished_results, run_sweep
from common.evaluation.plan import PlannedRun

WORKER_FLAG = "--worker-of"
"""The hidden option that makes a command a worker: run, write no report, and record the
parent's command (given after it) in each run's ``config.json``."""


def seed_groups(seeds: Sequence[int], jobs: int) -> list[tuple[int, ...]]:
    """``seeds`` dealt round-robin into at most ``jobs`` non-empty groups."""
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    return [tuple(seeds[k::jobs]) for k in range(min(jobs, len(seeds)))]


def worker_argv(args: Sequence[str], seeds: Sequence[int], command: str) -> list[str]:
    """The command line of the worker for ``seeds``: the parent's options, then the ones that
    replace its (a later ``--seeds`` or ``--jobs`` wins in argparse)."""
    return [sys.executable, "-m", "common.evaluation", *args, "--jobs", "1",
            "--seeds", *map(str, seeds), WORKER_FLAG, command]


def run_workers(args: Sequence[str], groups: Sequence[Sequence[int]], command: str,
                say: Callable[[str], None] = print) -> int:
    """Run one worker per group at once (their output goes to this process's); returns the
    number of workers that did not exit 0."""
    procs = []
    for k, group in enumerate(groups, 1):
        say(f"worker {k}/{len(groups)}: seeds {' '.join(map(str, group))}")
        procs.append(subprocess.Popen(worker_argv(args, group, command)))
    failed = 0
    try:
        for k, proc in enumerate(procs, 1):
            if proc.wait() != 0:
                failed += 1
                say(f"worker {k} exited {proc.returncode}")
    finally:
        for proc in procs:   # an interrupted parent leaves no worker behind
            if proc.poll() is None:
                proc.terminate()
                proc.wait()
    return failed


def run_parallel(runs: Sequence[PlannedRun], args: Sequence[str],
                 groups: Sequence[Sequence[int]], command: str,
                 say: Callable[[str], None] = print) -> tuple[list[Outcome], int]:
    """The sweep's runs made by one worker per seed group, then collected as
    :func:`run_sweep` collects them (a run finished by a worker counts as ``ran``); returns
    the outcomes and the number of workers that failed."""
    done_before = {run.cfg.out for run in runs if finished_results(run.cfg) is not None}
    failed = run_workers(args, groups, command, say)
    outcomes = [replace(o, status="ran") if o.status == "reused" and o.run.cfg.out
                not in done_before else o
                for o in run_sweep(tuple(runs), command, say=say, execute=False)]
    return outcomes, failed
