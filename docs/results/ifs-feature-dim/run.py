"""``run_local.py --inproc`` with the learned space ``ifs`` of ``--feature-dim`` dimensions (the
product's is 60, the authors' x → 60 → 60 → 60) or with the hidden layers ``--hidden`` of f and
g (the product's 60 60; none makes f and g linear), run from the repo root::

    python docs/results/ifs-feature-dim/run.py --feature-dim 3 --experiment pull --method ifs \\
        --seed 100 --iterations 20 --out runs/ifsdim/d3/seed100 --cache runs/cache
    python docs/results/ifs-feature-dim/run.py --hidden --experiment pull --method ifs \\
        --seed 100 --iterations 20 --out runs/ifsdim/linear/seed100 --cache runs/cache

It asks whether a narrow learned space helps pull the way few canonical directions help CCA
there (../cca-directions/: CCA keeping two or three of its six directions is level with ``ifs``
on pull's tuning seeds and above it on its test seeds, with all six far behind). Every other
setting is the run's own; the unit transfer scale divides by the features' spread, so alpha
means the same for every ``--feature-dim``.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from dataclasses import replace  # noqa: E402

from common.run.pipeline import change_embedding_config  # noqa: E402
from common.run.scripts import run_patched  # noqa: E402


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--feature-dim", dest="feature_dim", type=int, default=None,
                   help="size of ifs's shared feature space (>= 1; default the product's, 60)")
    p.add_argument("--hidden", type=int, nargs="*", default=None,
                   help="hidden layer sizes of f and g (none: linear maps; default the "
                        "product's, 60 60)")


def _patch(ns: argparse.Namespace) -> None:
    if ns.feature_dim is None and ns.hidden is None:
        sys.exit("give --feature-dim or --hidden (or both)")
    if ns.feature_dim is not None and ns.feature_dim < 1:
        sys.exit("--feature-dim must be >= 1")
    if any(h < 1 for h in ns.hidden or ()):
        sys.exit("--hidden sizes must be >= 1")
    if ns.method != "ifs":
        sys.exit("--feature-dim and --hidden change the learned space only: give --method ifs")
    change: dict[str, object] = {}
    if ns.feature_dim is not None:
        change["feature_dim"] = ns.feature_dim
    if ns.hidden is not None:
        change["hidden"] = tuple(ns.hidden)
    change_embedding_config(lambda c: replace(c, ifs=replace(c.ifs, **change)))


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch, _add_args)


if __name__ == "__main__":
    sys.exit(main())
