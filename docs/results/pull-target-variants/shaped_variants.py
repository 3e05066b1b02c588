"""tendon3 × pull on its shaped cost (the pull target's upper bound) with changed optimiser
settings, on the optimiser's tuning seeds (run from the repo root)::

    python docs/results/pull-target-variants/shaped_variants.py \\
        [--ilqg '{"noise_smooth_sigma": 1.0}'] [--seeds 10 11 12 13 14 15 16 17]

The optimiser is the pull target's (the robot's PD gains, 5 samples per condition, updates
that made the fitted cost worse rejected) on the four held-out conditions, 20 iterations;
``--ilqg`` replaces fields of its :class:`~common.trajopt.algorithm.ILQGConfig`. Prints the
mean success at iterations 10, 15, 20, the AUC, and each seed's success at 15.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
from dataclasses import replace  # noqa: E402
from multiprocessing import Pool  # noqa: E402

import numpy as np  # noqa: E402

from common.envs import make_env  # noqa: E402
from common.run.learn_skill import config_for  # noqa: E402
from common.trajopt.algorithm import run_ilqg  # noqa: E402


def run_seed(job: tuple[int, dict]) -> tuple[int, list[float]]:
    seed, ilqg = job
    env = make_env("tendon3", "pull", T=100)
    cfg = replace(config_for(env, num_samples=5, seed=seed), reject_worse=True, **ilqg)
    res = run_ilqg(env, "shaped", env.test_conditions, cfg, iterations=20)
    return seed, [log.success_rate for log in res.logs]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ilqg", type=json.loads, default={})
    p.add_argument("--seeds", type=int, nargs="+", default=list(range(10, 18)))
    a = p.parse_args()
    with Pool(2) as pool:
        curves = dict(pool.map(run_seed, [(s, a.ilqg) for s in a.seeds], chunksize=1))
    s = np.array([curves[seed] for seed in a.seeds])
    print(json.dumps(a.ilqg), f"@10 {s[:, 9].mean():.3f} @15 {s[:, 14].mean():.3f}",
          f"@20 {s[:, 19].mean():.3f} AUC {s.mean():.3f};",
          "per seed @15:", " ".join(f"{x:.2f}" for x in s[:, 14]))


if __name__ == "__main__":
    main()
