"""``python -m common.evaluation``: run (or resume) one experiment's sweep, then its report.

    python -m common.evaluation --experiment button --ablation
    python -m common.evaluation --experiment pull
    python -m common.evaluation --experiment button --ablation --report-only
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from common.embedding.images import IMAGE_METHODS
from common.evaluation.execute import run_sweep
from common.evaluation.parallel import WORKER_FLAG, run_parallel, seed_groups
from common.evaluation.plan import DEFAULT_SEEDS, SweepConfig, plan_runs
from common.evaluation.report import write_report
from common.run.checks import at_least, checked_type, writable_dir
from common.run.experiment import (
    ALIGNMENTS,
    EMBEDDING_OPTIONS,
    EXPERIMENT_CHOICES,
    METHOD_CHOICES,
    METHODS,
    SIZE_OPTIONS,
    TARGET_OPTIONS,
    RunConfig,
    add_options,
    add_plugin_args,
    parse_run_args,
)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="python -m common.evaluation",
                                description="Run (or resume) one experiment's sweep of "
                                            "methods × alignments × seeds, then its report.")
    what = p.add_argument_group("what to run")
    what.add_argument("--experiment", choices=EXPERIMENT_CHOICES, required=True)
    what.add_argument("--methods", nargs="+", choices=METHOD_CHOICES, default=None,
                      help="default: every built-in method (of an image experiment: those that "
                           "fit on frames, and shaped); a plugin's may be named too")
    what.add_argument("--alignments", nargs="+", choices=ALIGNMENTS, default=list(ALIGNMENTS))
    what.add_argument("--ablation", action="store_true",
                      help="also train ifs on each single proxy task (button)")
    what.add_argument("--seeds", nargs="+", type=checked_type(int, at_least(0), "a seed"),
                      default=list(DEFAULT_SEEDS), metavar="N",
                      help=f"default {' '.join(map(str, DEFAULT_SEEDS))}")
    add_options(what, RunConfig, ("iterations",))
    add_options(p.add_argument_group("sizes"), RunConfig, SIZE_OPTIONS)
    add_options(p.add_argument_group("the target: transfer weight and optimiser"), RunConfig,
                TARGET_OPTIONS)
    add_options(p.add_argument_group("the embedding"), RunConfig, EMBEDDING_OPTIONS)
    files = p.add_argument_group("plugins, files and reporting")
    add_plugin_args(files)
    files.add_argument("--out", type=checked_type(Path, writable_dir, "out"), default=None,
                       metavar="DIR",
                       help="report folder (default docs/results/<experiment>)")
    add_options(files, RunConfig, ("cache",))
    files.add_argument("--report-only", action="store_true",
                       help="run nothing: report the finished runs of this same sweep")
    files.add_argument("--jobs", type=checked_type(int, at_least(1), "jobs"), default=1,
                       metavar="N",
                       help="worker processes the seeds are split over (every run of a seed "
                            "in one; the figures are the same for any N; default 1)")
    files.add_argument(WORKER_FLAG, dest="worker_of", default=None, help=argparse.SUPPRESS)
    return parse_run_args(p, argv)


def sweep_from_args(ns: argparse.Namespace) -> SweepConfig:
    """The sweep the parsed options describe."""
    shared = {name: getattr(ns, name)
              for name in (*SIZE_OPTIONS, *TARGET_OPTIONS, *EMBEDDING_OPTIONS)}
    base = RunConfig(experiment=ns.experiment, iterations=ns.iterations,
                     plugins=tuple(ns.plugins), cache=ns.cache, **shared)
    out = ns.out or Path("docs/results") / ns.experiment
    return SweepConfig(ns.experiment, tuple(ns.methods or default_methods(base)),
                       tuple(ns.alignments), ns.ablation, tuple(ns.seeds), out, base)


def default_methods(base: RunConfig) -> tuple[str, ...]:
    """Every built-in method; for an image experiment those that fit on frames, and shaped."""
    if base.frame_size is None:
        return METHODS
    return (*IMAGE_METHODS, "shaped")


def _say(message: str) -> None:
    print(message, flush=True)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    ns = parse_args(args)
    try:
        sweep = sweep_from_args(ns)
        groups = seed_groups(sweep.seeds, ns.jobs)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    # the command that makes the runs: a --report-only rerun names the sweep it reports on
    command = ns.worker_of or shlex.join(["python", "-m", "common.evaluation",
                                          *(a for a in args if a != "--report-only")])
    runs = plan_runs(sweep)
    workers_failed = 0
    if len(groups) > 1 and not ns.report_only:
        outcomes, workers_failed = run_parallel(runs, args, groups, command, _say)
    else:
        outcomes = run_sweep(runs, command, say=_say, execute=not ns.report_only)
    failed = int(workers_failed > 0 or any(o.status == "failed" for o in outcomes))
    if ns.worker_of is not None:   # the parent writes the report
        return failed
    path = write_report(sweep, runs, outcomes, command)
    print(f"wrote {path}", flush=True)
    return failed
