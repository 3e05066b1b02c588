"""``run_local.py --inproc`` with the transfer cost weighted more in the first steps of the
episode (run from the repo root)::

    python docs/results/early-weight/run.py --early-weight 3 --early-fraction 0.3 \\
        --experiment pull --seed 100 --iterations 20 --out runs/early/seed100 --cache runs/cache

Every option of ``run_local.py`` is taken as is. The transfer cost of every step before
``--early-fraction`` · T is multiplied by ``--early-weight``; the rest of the episode and the
sparse cost are unchanged. It replaces ``common.run.pipeline.transfer_cost`` in this process and
changes nothing else; the product has no such option.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402

from common.costs import Cost, CostExpansion  # noqa: E402
from common.run import pipeline  # noqa: E402
from common.run.scripts import run_patched  # noqa: E402
from common.trajectory import Trajectory  # noqa: E402


class EarlyWeighted:
    """``inner``'s expansion with each step's terms multiplied by ``weights[t]``."""

    def __init__(self, inner: Cost, weight: float, fraction: float) -> None:
        self.inner, self.weight, self.fraction = inner, weight, fraction

    def expand(self, traj: Trajectory) -> CostExpansion:
        e = self.inner.expand(traj)
        w = np.where(np.arange(traj.T) < self.fraction * traj.T, self.weight, 1.0)
        return CostExpansion(w * e.l, w[:, None] * e.lx, w[:, None] * e.lu,
                             w[:, None, None] * e.lxx, w[:, None, None] * e.luu,
                             w[:, None, None] * e.lux)


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--early-weight", type=float, required=True)
    p.add_argument("--early-fraction", type=float, required=True)


def _patch(ns: argparse.Namespace) -> None:
    if ns.early_weight <= 0 or not 0 < ns.early_fraction <= 1:
        sys.exit("--early-weight must be > 0 and --early-fraction in (0, 1]")
    product = pipeline.transfer_cost

    def transfer_cost(*args, **kwargs):
        return EarlyWeighted(product(*args, **kwargs), ns.early_weight, ns.early_fraction)

    pipeline.transfer_cost = transfer_cost


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch, _add_args)


if __name__ == "__main__":
    sys.exit(main())
