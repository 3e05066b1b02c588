"""Run iLQG on one robot × task over several seeds and write the logs, a success curve and the
final policies.

    python -m common.run.learn_skill --robot arm3 --task reach --cost shaped \\
        --iterations 15 --seeds 0 1 2 --out runs/trajopt/arm3_reach

Writes ``DIR/results.json`` (config, per-seed iteration logs, iterations to 90 % success, final
success, seconds per iteration), ``DIR/curve.png`` (success per iteration, one line per seed)
and ``DIR/policies_seed<S>.npz``. Success is measured on each iteration's own samples, on the
held-out conditions (``env.test_conditions``) unless ``--conditions train``.
"""

from __future__ import annotations

if __name__ == "__main__":  # before numpy loads: one BLAS/OpenMP thread (see common.run.threads)
    from common.run.threads import limit_threads

    limit_threads()

import argparse
import json
import shlex
import sys
import time
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from common.run.plugins import add_plugin_args, load_plugins
from common.trajopt.algorithm import ILQGConfig, IterationLog, run_ilqg
from common.trajopt.defaults import config_for
from common.trajopt.io import save_policies

RESULTS_VERSION = 1


def iterations_to(success: list[float], level: float) -> int | None:
    """How many iterations it took until one iteration's samples reached ``level``."""
    return next((i + 1 for i, s in enumerate(success) if s >= level - 1e-12), None)


def summarise(logs: list[IterationLog]) -> dict:
    """Iterations to 60 % / 90 %, final and best success, mean seconds per iteration."""
    success = [log.success_rate for log in logs]
    return {"iterations_to_60": iterations_to(success, 0.6),
            "iterations_to_90": iterations_to(success, 0.9),
            "final_success": success[-1], "best_success": max(success),
            "seconds_per_iteration": float(np.mean([log.seconds for log in logs])),
            "success": success, "cost": [log.cost for log in logs]}


def run(args: argparse.Namespace) -> dict:
    """All seeds of one experiment; returns the results payload (also written to disk)."""
    from common.envs import make_env
    from common.run.results import plot_curves

    env = make_env(args.robot, args.task, T=args.T)
    overrides = {f.name: getattr(args, f.name) for f in fields(ILQGConfig)
                 if getattr(args, f.name, None) is not None}
    config = config_for(env, **overrides)
    conditions = {"test": env.test_conditions, "train": env.train_conditions,
                  "all": env.train_conditions + env.test_conditions}[args.conditions]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    per_seed = {}
    for seed in args.seeds:
        t0 = time.perf_counter()
        res = run_ilqg(env, args.cost, conditions, config, seed=seed, iterations=args.iterations,
                       callback=lambda log, s=seed: _print(s, log))
        save_policies(out / f"policies_seed{seed}.npz", res.policies)
        per_seed[str(seed)] = {**summarise(res.logs), "wall_s": time.perf_counter() - t0,
                               "logs": [asdict(log) for log in res.logs]}
    payload = {"version": RESULTS_VERSION, "robot": args.robot, "task": args.task,
               "cost": args.cost, "conditions": list(conditions), "seeds": args.seeds,
               "command": "python -m common.run.learn_skill " + shlex.join(sys.argv[1:]),
               "config": asdict(config), "per_seed": per_seed}
    (out / "results.json").write_text(json.dumps(payload, indent=1, default=float) + "\n")
    plot_curves({f"seed {s}": per_seed[str(s)]["success"] for s in args.seeds},
                out / "curve.png", title=f"{args.robot} {args.task} ({args.cost} cost)")
    return payload


def _print(seed: int, log: IterationLog) -> None:
    print(f"seed {seed} it {log.iteration:3d} cost {log.cost:10.3f} success {log.success_rate:.2f}"
          f" step {np.round(log.step_mult, 2)} s {log.seconds:.2f}", flush=True)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", required=True)
    p.add_argument("--task", required=True)
    p.add_argument("--cost", default="shaped", choices=("shaped", "sparse"))
    p.add_argument("--iterations", type=int, default=15)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--conditions", default="test", choices=("test", "train", "all"))
    p.add_argument("--T", type=int, default=100, help="steps per episode")
    p.add_argument("--out", required=True, help="output folder")
    for name in ("num_samples", "kl_step", "init_var", "pd_gains", "noise_smooth_sigma",
                 "keep_solved_from"):
        kind = int if name in ("num_samples", "keep_solved_from") else float
        p.add_argument("--" + name.replace("_", "-"), dest=name, type=kind, default=None,
                       help=f"override ILQGConfig.{name}")
    p.add_argument("--reject-worse", dest="reject_worse", action="store_true", default=None,
                   help="set ILQGConfig.reject_worse (discard an update that made the fitted "
                        "cost worse)")
    add_plugin_args(p)
    ns = p.parse_args(argv)
    load_plugins(ns.plugins)
    return ns


def main(argv: list[str] | None = None) -> None:
    run(parse_args(argv))


if __name__ == "__main__":
    main()
