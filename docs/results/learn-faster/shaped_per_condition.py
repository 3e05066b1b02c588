"""Where pull's shaped upper bound stops: each held-out condition's share of successful samples
over the last five of its 20 iterations, per tuning seed (the product's shaped target, as the
sweeps run it: ``RunConfig(experiment="pull", method="shaped")``).

    python docs/results/learn-faster/shaped_per_condition.py --seeds 100 ... 119 [--out FILE.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from common.run.experiment import RunConfig
from common.run.pipeline import TargetCosts, target_optimizer


def per_condition(seed: int, last: int = 5) -> dict[int, float]:
    """Each test condition's share of successful samples over the run's last ``last``
    iterations."""
    cfg = RunConfig(experiment="pull", method="shaped", seed=seed)
    env = cfg.make_env(cfg.spec.target_robot, cfg.spec.test_task)
    opt, costs = target_optimizer(cfg, env, None, None), TargetCosts(cfg, env)
    hits: dict[int, list[bool]] = {m: [] for m in env.test_conditions}
    for i in range(cfg.iterations):
        samples = opt.sample()
        if i >= cfg.iterations - last:
            for m, trajs in samples.items():
                hits[m] += [env.success(tr) for tr in trajs]
        opt.update(samples, costs(None, None, i))
    return {m: float(np.mean(v)) for m, v in hits.items()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", nargs="+", type=int, required=True)
    p.add_argument("--out", type=Path, default=None, help="write the table as JSON here too")
    ns = p.parse_args(argv)
    table = {seed: per_condition(seed) for seed in ns.seeds}
    conditions = sorted(next(iter(table.values())))
    print("| seed | " + " | ".join(f"cond {m}" for m in conditions) + " |")
    print("|---|" + "---|" * len(conditions))
    for seed, row in table.items():
        print(f"| {seed} | " + " | ".join(f"{row[m]:.2f}" for m in conditions) + " |")
    means = [np.mean([row[m] for row in table.values()]) for m in conditions]
    print("| mean | " + " | ".join(f"{v:.2f}" for v in means) + " |")
    if ns.out is not None:
        ns.out.write_text(json.dumps({str(k): v for k, v in table.items()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
