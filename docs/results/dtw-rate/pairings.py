"""How close each DTW pairing comes to the true one when the target's proxy demos are re-timed
(run from the repo root)::

    python docs/results/dtw-rate/pairings.py --gamma 1.5 [--gamma-spread 1.5] --seeds 100 102 \\
        --methods ifs cca [--experiment pull] --cache runs/cache

For each seed: the proxy data of a run of ``--experiment`` (button by default; skills learned or
loaded from ``--cache``), the target's demos re-timed as ``run.py`` does (the same exponents for
the same seed), then the embedding of each method fitted with ``--alignment dtw`` exactly as a
run fits it (``ifs`` re-pairs in its own MLP space while it trains on; the other methods are
refitted after each re-pairing in their own space). Printed per pairing (the time pairing
first): pairs, the mean |target step − true partner| (steps) and the mean distance between the
paired target state and the one the true partner shows, in units of the target states'
per-dimension spread (``state error``: 0 for the true pairing; steps count errors in still
stretches too, where every step shows the same state), and which target step source steps 10, 20
and 40 are paired with against their true partners (means over the trajectory pairs).
``--first-epochs N`` trains ifs's first round N epochs only, so that the first re-pairing
happens in a space that has not yet fitted the time pairs closely (the product has no such
option).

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
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run import demo_gammas, pairing_error, retimed_data, true_partner  # noqa: E402

from common.embedding import factory, ifs  # noqa: E402
from common.embedding.data import ProxyData  # noqa: E402
from common.embedding.embedding import FitResult  # noqa: E402
from common.embedding.normalize import Normalizer  # noqa: E402
from common.embedding.pairing import Pairing, dtw_repair, mean_step_offset, time_pairing  # noqa: E402
from common.run.experiment import EXPERIMENTS, RunConfig  # noqa: E402
from common.run.pipeline import learn_embedding, proxy_data, proxy_skills  # noqa: E402


def state_error(pairing: Pairing, original: ProxyData, retimed: ProxyData) -> float:
    """Mean ‖(retimed target[j] − original target[i]) / spread‖ over the pairs (i, j): the
    original target's step i is what the true partner of source step i shows."""
    spread = np.concatenate(list(original.target.values())).std(0)
    spread = np.where(spread > 0, spread, 1.0)
    errs = [np.linalg.norm((retimed.target[kt][idx[:, 1]] - original.target[kt][idx[:, 0]])
                           / spread, axis=1) for (_, kt), idx in pairing.pairs.items()]
    return float(np.concatenate(errs).mean())


def partner_of(pairing: Pairing, step: int) -> float:
    """The target step paired with source step ``step``, averaged over the trajectory pairs."""
    return float(np.mean([idx[idx[:, 0] == step, 1].mean() for idx in pairing.pairs.values()]))


def true_partner_of(pairing: Pairing, retimed: ProxyData, gammas: dict, step: int) -> float:
    """The true partner of source step ``step``, averaged over the trajectory pairs."""
    return float(np.mean([true_partner(len(retimed.target[kt]), gammas[kt])(step)
                          for _, kt in pairing.pairs]))


SHOWN_STEPS = (10, 20, 40)


def row(name: str, pairing: Pairing, original: ProxyData, retimed: ProxyData,
        gammas: dict) -> str:
    partners = " | ".join(
        f"{partner_of(pairing, i):.1f} / {true_partner_of(pairing, retimed, gammas, i):.1f}"
        for i in SHOWN_STEPS)
    return (f"| {name} | {pairing.n_pairs} | {pairing_error(pairing, retimed, gammas):.2f} | "
            f"{state_error(pairing, original, retimed):.3f} | {partners} |")


def short_first_round(first_epochs: int):
    """ifs's fit with its first round (on the time pairs, before the first re-pairing) trained
    ``first_epochs`` epochs instead of ``cfg.epochs``; the later rounds as the product's."""
    def fit(data: ProxyData, pairing: Pairing, cfg: ifs.IFSConfig, seed: int,
            norms: tuple[Normalizer, Normalizer]) -> FitResult:
        gen = torch.Generator().manual_seed(seed)
        nets = ifs._init_nets(data.source_dim, data.target_dim, cfg, gen)
        logs = ifs._train_round(nets, data, pairing, norms, cfg, first_epochs, gen, 0)
        for r in range(1, cfg.em_rounds + 1):
            emb = ifs._embedding(nets, *norms, pairing.version)
            pairing = dtw_repair(data, pairing, emb.f, emb.g, cfg.dtw_band)
            logs += ifs._train_round(nets, data, pairing, norms, cfg, cfg.epochs, gen, r)
        return FitResult(ifs._embedding(nets, *norms, pairing.version), pairing, tuple(logs),
                         {"mean_step_offset": mean_step_offset(pairing)})
    return fit


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--gamma", type=float, default=1.5)
    p.add_argument("--gamma-spread", dest="gamma_spread", type=float, default=1.0)
    p.add_argument("--experiment", choices=sorted(EXPERIMENTS), default="button")
    p.add_argument("--seeds", type=int, nargs="+", default=[100])
    p.add_argument("--methods", nargs="+", default=["ifs", "cca"])
    p.add_argument("--cache", type=Path, required=True)
    p.add_argument("--first-epochs", dest="first_epochs", type=int, default=None,
                   help="train ifs's first round this many epochs before the first re-pairing "
                        "(the script's own; default: the product's, --embedding-epochs)")
    args = p.parse_args()
    if not hasattr(ifs, "_train_round"):
        sys.exit("this script needs ifs's in-fit EM (removed after 6aed60b): "
                 "check out the commit its README names")
    if args.first_epochs is not None:
        factory.fit_ifs = short_first_round(args.first_epochs)
    shown = " | ".join(f"partner of {i}: paired / true" for i in SHOWN_STEPS)
    print(f"| seed, pairing | pairs | step error | state error | {shown} |\n" + "|---" * 7 + "|")
    for seed in args.seeds:
        # one member: an ensemble's pairing is its first member's, fitted with the same seed and
        # normalisers as a single fit, so the others would be fitted for nothing
        cfg = RunConfig(experiment=args.experiment, alignment="dtw", seed=seed, cache=args.cache,
                        embedding_members=1)
        original = proxy_data(cfg, proxy_skills(cfg, cfg.spec.source_robot),
                              proxy_skills(cfg, cfg.spec.target_robot))
        gammas = demo_gammas(original.target, args.gamma, args.gamma_spread, seed)
        retimed = retimed_data(original, gammas)
        print(row(f"{seed}, time", time_pairing(retimed, cfg.proxy_tasks), original, retimed,
                  gammas), flush=True)
        for method in args.methods:
            fit = learn_embedding(replace(cfg, method=method), retimed)
            print(row(f"{seed}, {method} DTW", fit.pairing, original, retimed, gammas),
                  flush=True)


if __name__ == "__main__":
    main()
