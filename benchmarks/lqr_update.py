"""Time the KL-constrained LQR update on real arm4 button fits (T = 100, dX = 10, dU = 4): the
plain path (tests/trajopt/lqr_reference.py: step-by-step Riccati sweep, forward pass and einsum
KL, ×10 / geometric-bisection η search) against the fast one (common/trajopt/lqr.py).

    OMP_NUM_THREADS=1 python benchmarks/lqr_update.py [--iterations 8] [--repeats 5]

It runs ``--iterations`` iterations of iLQG on the 4 test conditions and keeps every update's
inputs (cost model, dynamics fit, previous policy, η, target KL), then times both paths on all
of them, interleaved, ``--repeats`` times, and prints the median and best seconds per update,
the ratios, and the mean number of tries (backward passes) per update of each. Target: ratio ≥ 3.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the tests' reference path

from common.envs import make_env  # noqa: E402
from common.trajopt import ILQG  # noqa: E402
from common.trajopt.defaults import config_for  # noqa: E402
from common.trajopt.lqr import kl_constrained_update  # noqa: E402
from tests.trajopt import lqr_reference as ref  # noqa: E402


def collect(iterations: int) -> list[tuple]:
    """The inputs of every LQR update of ``iterations`` iLQG iterations on arm4 button."""
    env = make_env("arm4", "button", T=100)
    cfg = config_for(env)
    opt = ILQG(env, env.test_conditions, cfg)
    costs = {m: env.cost("shaped", m) for m in opt.conditions}
    updates = []
    for _ in range(iterations):
        eta_in = {m: opt.states[m].eta for m in opt.conditions}
        opt.iterate(costs)
        for m in opt.conditions:
            s = opt.states[m]
            base = s.previous  # what the update started from (policy, fit, cost model)
            updates.append((base.cost, base.dynamics, base.policy, eta_in[m],
                            cfg.kl_step * s.step_mult * env.T, cfg.eta_search))
    return updates


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--iterations", type=int, default=8, help="iLQG iterations that make fits")
    p.add_argument("--repeats", type=int, default=5, help="timed passes over all updates")
    args = p.parse_args()
    updates = collect(args.iterations)
    paths = {"plain": ref.kl_constrained_update, "fast": kl_constrained_update}
    seconds = {name: [] for name in paths}
    tries = {name: [] for name in paths}
    misses = {name: 0 for name in paths}
    for rep in range(args.repeats):
        for name, fn in (paths.items() if rep % 2 == 0 else reversed(paths.items())):
            t0 = time.perf_counter()
            results = [fn(*u) for u in updates]
            seconds[name].append((time.perf_counter() - t0) / len(updates))
            if rep == 0:
                tries[name] = [r.tries for r in results]
                misses[name] = sum(abs(r.kl - r.target_kl) >= u[5].tol * r.target_kl
                                   for r, u in zip(results, updates, strict=True))
    med = {name: statistics.median(s) for name, s in seconds.items()}
    best = {name: min(s) for name, s in seconds.items()}
    print(f"arm4 button, {len(updates)} updates from {args.iterations} iterations x 4 conditions; "
          f"{args.repeats} interleaved passes")
    for name in paths:
        print(f"{name:5s}: median {med[name] * 1e3:6.2f} ms, best {best[name] * 1e3:6.2f} ms per "
              f"update; {np.mean(tries[name]):.2f} tries per update (max {max(tries[name])}), "
              f"{misses[name]} outside the tolerance")
    print(f"ratio plain / fast: median {med['plain'] / med['fast']:.2f}, best "
          f"{best['plain'] / best['fast']:.2f}  [target >= 3]")


if __name__ == "__main__":
    main()
