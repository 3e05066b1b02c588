"""Time one iLQG iteration on arm4 button (T = 100, 4 conditions × 5 episodes) split into
sampling, cost expansion, dynamics fit (GMM prior + per-step fits) and LQR, and report the
process's peak memory with the GMM prior's buffer full (20 iterations of samples).

    OMP_NUM_THREADS=1 python benchmarks/ilqg_iteration.py [--fill 20] [--runs 7]

Targets (2-core machine): fit + LQR ≤ 0.5 s, whole iteration ≤ 1 s, peak RSS ≤ 500 MiB.
The first ``--fill`` iterations fill the buffer (not timed); the next ``--runs`` are timed and
their medians printed. ``--max-points 0`` fits the mixture on every buffered point (the
baseline for the subsampled default).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time
from dataclasses import replace

from common.envs import make_env
from common.trajopt import ILQG
from common.trajopt.defaults import config_for


def peak_rss_mib() -> float:
    """The process's peak resident set size so far, MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fill", type=int, default=20, help="untimed iterations that fill the buffer")
    p.add_argument("--runs", type=int, default=7, help="timed iterations")
    p.add_argument("--max-points", type=int, default=None,
                   help="override gmm_max_points (0: all points)")
    args = p.parse_args()

    env = make_env("arm4", "button", T=100)
    cfg = config_for(env)
    if args.max_points is not None:
        cfg = replace(cfg, gmm_max_points=args.max_points or None)
    opt = ILQG(env, env.test_conditions, cfg)
    costs = {m: env.cost("shaped", m) for m in opt.conditions}
    rss0 = peak_rss_mib()
    t0 = time.perf_counter()
    for _ in range(args.fill):
        opt.iterate(costs)
    fill_s = time.perf_counter() - t0
    logs = [opt.iterate(costs) for _ in range(args.runs)]

    def med(name: str) -> float:
        return statistics.median(getattr(log, name) for log in logs)

    n_traj = len(opt.prior.X) if opt.prior is not None else 0
    print(f"arm4 button: dX={env.dX} dU={env.dU} T={env.T}, {len(opt.conditions)} conditions x "
          f"{cfg.num_samples} episodes; GMM buffer {n_traj} trajectories, "
          f"K={opt.prior.gmm.K if opt.prior else 0}, gmm_max_points={cfg.gmm_max_points}")
    print(f"fill: {args.fill} iterations in {fill_s:.1f} s")
    print(f"median of {args.runs} iterations (s): sample {med('sample_s'):.3f}  "
          f"cost {med('cost_s'):.3f}  fit {med('fit_s'):.3f}  lqr {med('lqr_s'):.3f}")
    update = statistics.median(log.fit_s + log.lqr_s for log in logs)
    print(f"policy update (fit + lqr) {update:.3f} s  [target <= 0.5]   "
          f"whole iteration {med('seconds'):.3f} s  [target <= 1.0]")
    print(f"peak RSS {peak_rss_mib():.0f} MiB (after imports and env: {rss0:.0f})  "
          f"[target <= 500]")


if __name__ == "__main__":
    main()
