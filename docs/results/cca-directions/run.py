"""``run_local.py --inproc`` with CCA (or KCCA) keeping only its ``--cca-dim`` most correlated
canonical directions (the product keeps all of them, min(d_S, d_T): 6 on both experiments),
run from the repo root::

    python docs/results/cca-directions/run.py --cca-dim 2 --experiment button --method cca \\
        --seed 100 --iterations 15 --out runs/ccadim/k2/seed100 --cache runs/cache

It asks whether the paper's CCA figure on button (about 4x the learned space's experience to
60% success; here CCA is as fast as ``ifs``) can come from keeping few directions: a common
CCA implementation keeps two by default, and the paper does not say how many it kept. Every
other setting is the run's own; the unit transfer scale divides by the kept features' spread,
so alpha means the same for every ``--cca-dim``.
"""

from __future__ import annotations

from common.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from dataclasses import replace  # noqa: E402

from common.scripts import patch_embedding_config, run_patched  # noqa: E402


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cca-dim", dest="cca_dim", type=int, required=True,
                   help="canonical directions CCA or KCCA keeps, the most correlated first (>= 1)")


def _patch(ns: argparse.Namespace) -> None:
    if ns.cca_dim < 1:
        sys.exit("--cca-dim must be >= 1")
    if ns.method != "cca" and not ns.method.startswith("kcca-"):
        sys.exit("--cca-dim changes CCA and KCCA only: give --method cca or kcca-*")
    patch_embedding_config(lambda c: replace(c, cca=replace(c.cca, feature_dim=ns.cca_dim),
                                             kcca=replace(c.kcca, feature_dim=ns.cca_dim)))


def main() -> int:
    return run_patched(__file__, __doc__.split("\n\n")[0], _patch, _add_args)


if __name__ == "__main__":
    sys.exit(main())
