"""``run_local.py --inproc`` with each EM round of ifs's DTW pairing refitting f and g from
scratch (run from the repo root)::

    python docs/results/dtw-refit/run.py --kl-step 2 --experiment button --alignment dtw \\
        --seed 100 --iterations 15 --out runs/dtw-refit/button/refit/seed100 --cache runs/cache

Every option of ``run_local.py`` is taken as is. The product's DTW (``common/embedding/ifs.py``)
trains a first round on the time pairs and then, after each re-pairing, goes on training the
same networks: with 3 rounds the embedding it hands the target has trained 800 epochs against
the time pairing's 200. Here every round starts again from the first round's initial weights
and minibatch order (the generator re-seeded) and trains ``--embedding-epochs`` on the round's
pairs: the M step as a whole fit, so the embedding differs from the time pairing's only in the
pairs (with ``--dtw-band 0`` it is the time pairing's run exactly). ``--kl-step`` sets the
target's iLQG KL step (default: the experiment's). It replaces
``common.embedding.factory.fit_ifs`` and ``RunConfig.ilqg`` in this process and changes nothing
else; the product has no such option.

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

import torch  # noqa: E402

from common.embedding import factory, ifs  # noqa: E402
from common.embedding.data import ProxyData  # noqa: E402
from common.embedding.embedding import FitResult  # noqa: E402
from common.embedding.normalize import Normalizer  # noqa: E402
from common.embedding.pairing import Pairing, dtw_repair, mean_step_offset  # noqa: E402
from common.run.experiment import RunConfig, add_run_args, run_config_from_args  # noqa: E402
from common.run.scripts import run_script  # noqa: E402


def fit_ifs_refit(data: ProxyData, pairing: Pairing, cfg: ifs.IFSConfig, seed: int,
                  norms: tuple[Normalizer, Normalizer]) -> FitResult:
    """ifs's fit where every round (the first on ``pairing``, then one per DTW re-pairing)
    trains fresh networks from the same initial weights for ``cfg.epochs``."""
    logs, emb = [], None
    for r in range(cfg.em_rounds + 1):
        if r > 0:
            pairing = dtw_repair(data, pairing, emb.f, emb.g, cfg.dtw_band)
        gen = torch.Generator().manual_seed(seed)
        nets = ifs._init_nets(data.source_dim, data.target_dim, cfg, gen)
        logs += ifs._train_round(nets, data, pairing, norms, cfg, cfg.epochs, gen, r)
        emb = ifs._embedding(nets, *norms, pairing.version)
    info = {"final_loss": logs[-1].loss if logs else float("nan"),
            "mean_step_offset": mean_step_offset(pairing)}
    return FitResult(emb, pairing, tuple(logs), info)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kl-step", dest="kl_step", type=float, default=None,
                   help="the target's iLQG KL step (default: the experiment's)")
    add_run_args(p)
    ns = p.parse_args()
    if not hasattr(ifs, "_train_round"):
        sys.exit("this script needs ifs's in-fit EM (removed after 6aed60b): "
                 "check out the commit its README names")
    factory.fit_ifs = fit_ifs_refit
    if ns.kl_step is not None:
        product = RunConfig.ilqg
        RunConfig.ilqg = lambda self, env: replace(product(self, env), kl_step=ns.kl_step)
    cfg = run_config_from_args(ns)
    run_script(cfg, __file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
