"""Is the transfer term already met where pull's ``ifs`` target fails? For one tuning seed,
train the ``ifs`` target and the ``shaped`` one (20 iterations each), then compare on each
held-out condition the transfer cost ½‖g(s_T) − f̄‖² / spread(f̄), summed over the episode, of
their last iteration's samples (run from the repo root)::

    python docs/results/pull-cond7-diagnosis/transfer_residual.py --seed 101 --cache DIR

If the shaped target's successful pulls cost more under the transfer term than the ``ifs``
target's failures, the term's minimum is not a pull there: the embedding misleads.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.embedding.transfer import transfer_cost  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.pipeline import (  # noqa: E402
    TargetCosts,
    all_feature_targets,
    feature_spread,
    learn_embedding,
    proxy_data,
    proxy_skills,
    source_test_skill,
)
from common.trajopt.algorithm import ILQG  # noqa: E402


def last_samples(cfg: RunConfig, emb, fbars) -> dict:
    """The target's samples of its last iteration (the in-process runner's loop)."""
    env = cfg.make_env("tendon3", "pull")
    opt, costs = ILQG(env, env.test_conditions, cfg.ilqg(env)), TargetCosts(cfg, env)
    for i in range(cfg.iterations - 1):
        opt.iterate(costs(emb, fbars, i))
    return opt.sample()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=101)
    p.add_argument("--cache", type=Path, required=True)
    args = p.parse_args()
    cfg = RunConfig(experiment="pull", method="ifs", seed=args.seed, iterations=20,
                    cache=args.cache)
    source, target = proxy_skills(cfg, "arm3"), proxy_skills(cfg, "tendon3")
    emb = learn_embedding(cfg, proxy_data(cfg, source, target)).embedding
    fbars = all_feature_targets(emb, source_test_skill(cfg))
    env = cfg.make_env("tendon3", "pull")
    spread = feature_spread(fbars)
    runs = {"ifs": last_samples(cfg, emb, fbars),
            "shaped": last_samples(replace(cfg, method="shaped"), emb, fbars)}
    print(f"seed {args.seed}: transfer cost per episode (mean over the last iteration's "
          "samples) and success")
    for m in env.test_conditions:
        term = transfer_cost(emb, fbars[m], env.agent_slice, 1.0 / spread)
        cells = []
        for name, samples in runs.items():
            cost = np.mean([term.expand(tr).l.sum() for tr in samples[m]])
            ok = np.mean([env.success(tr) for tr in samples[m]])
            cells.append(f"{name} {cost:8.2f} (success {ok:.1f})")
        print(f"  condition {m}: " + "   ".join(cells))


if __name__ == "__main__":
    main()
