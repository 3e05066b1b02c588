"""``run_local.py --inproc`` with a target that keeps a condition it has solved (run from the
repo root)::

    python docs/results/button-keep-solved/run.py [--keep-from 8] --experiment button \\
        --seed 100 --iterations 15 --out runs/bkeep-runs/keep/seed100 --cache runs/bkeep

The setting is the product's ``--keep-solved-from K`` now (``common.trajopt.ILQGConfig``): this
script is ``run_local.py --inproc --keep-solved-from K`` with ``K`` from ``--keep-from``
(default 1: every loss), kept so that the commands recorded in this folder and in
``../pull-keep-solved/`` and ``../pull-late-alpha/`` run as they were written. When every sample
of a condition succeeded in one iteration and not every sample of the next did, the update made
from the next's samples is discarded, the condition samples the solved policy again, and its
step multiplier is halved; only where the next's samples are those of iteration K or later.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import sys  # noqa: E402

from common.run.scripts import run_patched  # noqa: E402


def _add_args(p) -> None:
    p.add_argument("--keep-from", type=int, default=1,
                   help="revert only losses seen in this iteration (1-based) or later "
                        "(default 1: every loss)")


def _patch(options) -> None:
    if options.keep_solved_from is None:
        options.keep_solved_from = options.keep_from


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch, _add_args)


if __name__ == "__main__":
    sys.exit(main())
