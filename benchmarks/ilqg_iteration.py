"""Time one iLQG iteration on arm4 button (T = 100, 4 conditions × 5 episodes) split into
sampling, cost expansion, dynamics fit (GMM prior + per-step fits) and LQR, and report the
process's peak memory with the GMM prior's buffer full (20 iterations of samples).

    python benchmarks/ilqg_iteration.py [--fill 20] [--runs 7] [--baseline REV | --no-baseline]

Each tree runs in its own one-thread child: this one, then (unless ``--no-baseline``) the
reference commit 4650ad31 in a temporary worktree, so the ratio is measured in one run.
Targets (issue 38): the whole iteration ≤ 0.2 s and ≥ 2× faster than the reference; peak RSS
≤ 500 MiB. The first ``--fill`` iterations fill the buffer (not timed); the next ``--runs`` are
timed and their medians printed. ``--max-points 0`` fits the mixture on every buffered point.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import json
import pstats
import resource
import statistics
import time
from dataclasses import replace
from pathlib import Path

from _baseline import REFERENCE, ROOT, baseline_tree, run_json

from common.envs import make_env
from common.trajopt import ILQG
from common.trajopt.defaults import config_for


def peak_rss_mib() -> float:
    """The process's peak resident set size so far, MiB (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def measure(fill: int, runs: int, max_points: int | None, profile: str | None = None) -> dict:
    """Fill the buffer, time ``runs`` iterations; medians and sizes as a dict. Uses only the
    API that the reference commit has too (it runs there in a child)."""
    env = make_env("arm4", "button", T=100)
    cfg = config_for(env)
    if max_points is not None:
        cfg = replace(cfg, gmm_max_points=max_points or None)
    opt = ILQG(env, env.test_conditions, cfg)
    costs = {m: env.cost("shaped", m) for m in opt.conditions}
    rss0 = peak_rss_mib()
    t0 = time.perf_counter()
    for _ in range(fill):
        opt.iterate(costs)
    fill_s = time.perf_counter() - t0
    prof = cProfile.Profile() if profile else None
    if prof is not None:
        prof.enable()
    logs = [opt.iterate(costs) for _ in range(runs)]
    if prof is not None:
        prof.disable()
        with open(profile, "w") as f:
            f.write(f"cProfile of {runs} iterations of arm4 button after {fill} (tottime)\n")
            pstats.Stats(prof, stream=f).sort_stats("tottime").print_stats(25)
    out = {name: statistics.median(getattr(log, name) for log in logs)
           for name in ("sample_s", "cost_s", "fit_s", "lqr_s", "seconds")}
    out.update(update_s=statistics.median(log.fit_s + log.lqr_s for log in logs),
               fill_s=fill_s, rss_mib=peak_rss_mib(), rss0_mib=rss0, dX=env.dX, dU=env.dU,
               T=env.T, conditions=len(opt.conditions), episodes=cfg.num_samples,
               buffer=len(opt.prior.X) if opt.prior is not None else 0,
               K=opt.prior.gmm.K if opt.prior else 0, max_points=cfg.gmm_max_points)
    return out


def show(label: str, m: dict) -> None:
    print(f"{label}: sample {m['sample_s']:.3f}  cost {m['cost_s']:.3f}  fit {m['fit_s']:.3f}  "
          f"lqr {m['lqr_s']:.3f}  fit + lqr {m['update_s']:.3f}  whole {m['seconds']:.3f} s  "
          f"(fill {m['fill_s']:.1f} s, peak RSS {m['rss_mib']:.0f} MiB)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fill", type=int, default=20, help="untimed iterations that fill the buffer")
    p.add_argument("--runs", type=int, default=7, help="timed iterations")
    p.add_argument("--max-points", type=int, default=None,
                   help="override gmm_max_points (0: all points)")
    p.add_argument("--baseline", default=REFERENCE, metavar="REV",
                   help=f"also time this commit, in a worktree, in the same run (default "
                        f"{REFERENCE}, the code before issue 38)")
    p.add_argument("--no-baseline", action="store_true", help="time this tree only")
    p.add_argument("--rounds", type=int, default=1,
                   help="alternate the two trees this many times; the best round of each counts")
    p.add_argument("--profile", metavar="TXT", default=None,
                   help="also write a cProfile table of this tree's timed iterations to TXT")
    p.add_argument("--json", action="store_true", help="print this tree's figures as JSON")
    args = p.parse_args()
    if args.json:
        print(json.dumps(measure(args.fill, args.runs, args.max_points, args.profile)))
        return
    argv = [__file__, "--json", "--fill", str(args.fill), "--runs", str(args.runs)]
    argv += [] if args.max_points is None else ["--max-points", str(args.max_points)]
    profile = [] if args.profile is None else ["--profile", str(Path(args.profile).resolve())]
    with contextlib.ExitStack() as stack:
        tree = None if args.no_baseline else stack.enter_context(baseline_tree(args.baseline))
        rounds = [(run_json(ROOT, argv + profile), None if tree is None else run_json(tree, argv))
                  for _ in range(args.rounds)]
    new = min((r[0] for r in rounds), key=lambda m: m["seconds"])
    print(f"arm4 button: dX={new['dX']} dU={new['dU']} T={new['T']}, {new['conditions']} "
          f"conditions x {new['episodes']} episodes; GMM buffer {new['buffer']} trajectories, "
          f"K={new['K']}, gmm_max_points={new['max_points']}; medians of {args.runs} "
          f"iterations after {args.fill} (s)")
    show("this tree", new)
    if tree is not None:
        old = min((r[1] for r in rounds), key=lambda m: m["seconds"])
        show(f"at {args.baseline}", old)
        print(f"ratio (old / new): whole iteration {old['seconds'] / new['seconds']:.2f}x, "
              f"fit + lqr {old['update_s'] / new['update_s']:.2f}x, sampling "
              f"{old['sample_s'] / new['sample_s']:.2f}x  [target: whole >= 2x]")
    print(f"whole iteration {new['seconds']:.3f} s  [target <= 0.2]   peak RSS "
          f"{new['rss_mib']:.0f} MiB  [target <= 500]")


if __name__ == "__main__":
    main()
