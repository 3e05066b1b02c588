"""``run_local.py --inproc`` with the epochs of each DTW re-pairing round set apart from the first
round's (run from the repo root)::

    python docs/results/dtw-epochs/run.py --dtw-epochs 25 --experiment button --alignment dtw \\
        --seed 100 --iterations 15 --out runs/dtw-epochs/button/dtwe25/seed100 --cache runs/cache

Every option of ``run_local.py`` is taken as is. ``--dtw-epochs E`` makes each of ifs's
``--dtw-rounds`` re-pairing rounds train E epochs (continuing from the weights of the round
before) instead of ``--embedding-epochs``, which the product does: so the DTW pairing no
longer trains (1 + rounds) times as long as the time pairing. It replaces
``common.run.pipeline.embedding_config`` in this process and changes nothing else; the product has
no such option.

Written against the product's DTW before ``a52e277`` (ifs's own in-fit EM, which this script
patches or sets); since then the product's DTW is every method's EM
(``common.embedding.fit_embedding_em``), and after ``6aed60b`` the in-fit EM left the library
(``IFSConfig.em_rounds``, ``ifs._train_round``), so at later code this script stops with that
message: check out the commit its README names.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from dataclasses import replace  # noqa: E402

from common.embedding import ifs  # noqa: E402
from common.embedding.factory import EmbeddingConfig  # noqa: E402
from common.run import pipeline  # noqa: E402
from common.run.experiment import RunConfig, add_run_args, run_config_from_args  # noqa: E402
from common.run.scripts import run_script  # noqa: E402


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--dtw-epochs", dest="dtw_epochs", type=int, required=True,
                   help="epochs of each DTW re-pairing round of ifs")
    add_run_args(p)
    ns = p.parse_args()
    if not hasattr(ifs, "_train_round"):
        sys.exit("this script needs ifs's in-fit EM (removed after 6aed60b): "
                 "check out the commit its README names")
    if ns.dtw_epochs < 1:
        p.error("--dtw-epochs must be >= 1")
    product = pipeline.embedding_config

    def embedding_config(cfg: RunConfig) -> EmbeddingConfig:
        c = product(cfg)
        return replace(c, ifs=replace(c.ifs, em_epochs=ns.dtw_epochs))

    pipeline.embedding_config = embedding_config
    cfg = run_config_from_args(ns)
    run_script(cfg, __file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
