"""``run_local.py --inproc`` with ifs's DTW pairing done as every other method's is (run from
the repo root)::

    python docs/results/dtw-refit/whole.py --experiment pull --alignment dtw --seed 100 \\
        --iterations 20 --out runs/dtw-refit/pull/whole/seed100 --cache runs/cache

Every option of ``run_local.py`` is taken as is. The product's ifs runs its EM inside each fit
(``common/embedding/ifs.py``): every ensemble member re-pairs in its own feature space and goes
on training the same networks after each re-pairing it takes. The other methods' DTW
(``common.pipeline.learn_embedding``) re-pairs in the whole embedding's feature space (every
member's features side by side) and refits every member from scratch on the new pairs. Here
ifs takes the other methods' loop: one pairing for the whole ensemble, each M step a whole fit
of ``--embedding-epochs`` from the same initial weights, the minimum gain and the end of the
rounds as the product's (``--dtw-min-gain``, a re-pairing that changes no pair ends them). A
run whose first re-pairing changes nothing is the time pairing's run exactly. It replaces
``common.inproc.learn_embedding`` in this process and changes nothing else.
"""

from __future__ import annotations

from common.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import sys  # noqa: E402
from dataclasses import replace  # noqa: E402

from common import inproc, pipeline  # noqa: E402
from common.embedding import fit_embedding_logged  # noqa: E402
from common.embedding.data import ProxyData  # noqa: E402
from common.embedding.embedding import FitResult  # noqa: E402
from common.embedding.pairing import dtw_repair, same_pairs, time_pairing  # noqa: E402
from common.experiment import RunConfig, add_run_args, run_config_from_args  # noqa: E402
from common.scripts import run_script  # noqa: E402


def learn_embedding_whole(cfg: RunConfig, data: ProxyData, say=print) -> FitResult:
    """The run's embedding; with DTW, ifs re-pairs and refits as the other methods do."""
    if cfg.method != "ifs" or cfg.alignment != "dtw":
        return pipeline.learn_embedding(cfg, data, say)
    config = pipeline.embedding_config(replace(cfg, alignment="time"))  # one round per fit
    fit = fit_embedding_logged("ifs", data, time_pairing(data, cfg.proxy_tasks), config, cfg.seed)
    for _ in range(cfg.dtw_rounds):
        pairing = dtw_repair(data, fit.pairing, fit.embedding.f, fit.embedding.g,
                             cfg.dtw_band, cfg.dtw_min_gain)
        if same_pairs(pairing, fit.pairing):
            break
        fit = fit_embedding_logged("ifs", data, pairing, config, cfg.seed)
    say(f"embedding ifs (dtw, {cfg.members} members, whole-embedding EM) fitted on "
        f"{fit.pairing.n_pairs} pairs, {fit.pairing.version} re-pairings taken")
    return fit


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_run_args(p)
    cfg = run_config_from_args(p.parse_args())
    inproc.learn_embedding = learn_embedding_whole
    run_script(cfg, __file__)
    return 0


if __name__ == "__main__":
    sys.exit(main())
