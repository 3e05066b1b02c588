"""Evaluation: sweeps of every method over seeds, and their reports (DESIGN §4, issue 6).

    sweep = SweepConfig("button", methods=("ifs", "none"), seeds=(0, 1), out=Path("r"))
    runs = plan_runs(sweep)                    # every (method, alignment, proxies, seed)
    outcomes = run_sweep(runs, command)        # resumes: finished runs are reused
    write_report(sweep, runs, outcomes, command)

The command line is ``python -m common.evaluation`` (:mod:`common.evaluation.cli`).

The names below load on first use: ``python -m common.evaluation`` imports this package before
its ``__main__``, which must limit BLAS/OpenMP threads before numpy and torch load (a thread
count changes floating-point results, and the committed sweeps ran with one thread).
"""

from __future__ import annotations

from common.lazy import lazy_exports

_EXPORTS = {
    "Outcome": "execute", "finished_results": "execute", "run_sweep": "execute",
    "PlannedRun": "plan", "SweepConfig": "plan", "plan_runs": "plan", "run_name": "plan",
    "CSV_COLUMNS": "report", "write_report": "report",
    "Interval": "stats", "Summary": "stats", "area_under_curve": "stats",
    "bootstrap_ci": "stats", "iterations_to": "stats", "summarize": "stats",
}

__getattr__ = lazy_exports(__name__, _EXPORTS)
__all__ = sorted(_EXPORTS)
