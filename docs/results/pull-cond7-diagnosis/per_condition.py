"""Pull's ``ifs`` target per held-out condition on tuning seeds, and where its end effector goes
in condition 7 (−40°) against the source's demonstration (run from the repo root)::

    python docs/results/pull-cond7-diagnosis/per_condition.py --seeds 100 101 102 103 105 \\
        [--samples 12] [--reach-all-conditions] [--norm-transfer] [--show-condition 7] \\
        --out DIR --cache DIR

Writes ``DIR/seed<k>/results.json`` (the run's results, as ``run_local.py --inproc`` writes them)
and ``DIR/seed<k>/per_condition.json`` (the share of successful samples per condition and
iteration), and prints both with the end effector's path in one condition (``--show-condition``,
default 7) at the last iteration.
``--reach-all-conditions`` trains the reach proxy skills on all eight reach conditions instead
of the four training ones, and ``--norm-transfer`` makes the transfer cost the paper's
α‖g(s_T) − f̄‖ / √spread(f̄) (smoothed: √(ε + ‖·‖²), ε = 1e-4 · spread) instead of
½ α‖g(s_T) − f̄‖² / spread(f̄) (experiments, not options of the product).
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.costs import L1L2Cost, TorchResidual  # noqa: E402
from common.run import inproc, pipeline  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.skills import learn_skill  # noqa: E402
from common.trajopt.algorithm import ILQG  # noqa: E402
from common.trajopt.sampling import sample_condition  # noqa: E402

STEPS = (0, 10, 20, 40, 60, 99)


def reach_on_all_conditions(cfg: RunConfig, robot: str, say=pipeline._quiet) -> dict:
    """``pipeline.proxy_skills`` with each proxy skill learned on all its conditions."""
    out = {}
    for task in cfg.proxy_tasks:
        env = cfg.make_env(robot, task)
        conds = env.train_conditions + env.test_conditions
        out[task] = learn_skill(pipeline.skill_spec(cfg, robot, task, conds), cfg.cache, say)
    return out


def norm_transfer() -> None:
    """Make ``pipeline.target_costs`` build the norm form of the transfer cost."""
    spread_of = pipeline.feature_spread
    last = {}

    def spread(fbars):
        last["spread"] = spread_of(fbars)
        return last["spread"]

    def cost(emb, fbar, index, weight=1.0):  # weight = α / spread
        s = last["spread"]
        index = index if isinstance(index, slice) else list(index)
        return L1L2Cost(TorchResidual(emb.g_torch, np.asarray(fbar, dtype=np.float64), index),
                        wp=1.0, l1=weight * np.sqrt(s), l2=0.0, alpha=1e-4 * s)

    pipeline.feature_spread, pipeline.transfer_cost = spread, cost


class Recorder:
    """Keeps the target's samples of every iteration (wraps ``ILQG.update``)."""

    def __init__(self) -> None:
        self.samples: list[dict] = []
        self._update = ILQG.update

    def install(self) -> None:
        rec = self

        def update(opt, samples, costs, sample_s=0.0):
            if opt.env.config.robot == "tendon3" and opt.env.task == "pull":
                rec.samples.append({m: list(v) for m, v in samples.items()})
                rec.env = opt.env
            return rec._update(opt, samples, costs, sample_s)

        ILQG.update = update


def path(tr) -> str:
    ee = tr.points[:, tr.point_names.index("ee")]
    return " ".join(f"({ee[t, 0]:.2f}, {ee[t, 1]:.2f})" for t in STEPS)


def run_seed(args: argparse.Namespace, seed: int, rec: Recorder) -> None:
    rec.samples.clear()
    out = args.out / f"seed{seed}"
    cfg = RunConfig(experiment="pull", method="ifs", seed=seed, iterations=args.iterations,
                    samples=args.samples, out=out, cache=args.cache)
    res = inproc.run_inproc(cfg, say=lambda m: None, command="per_condition.py")
    env = rec.env
    per = [{str(m): float(np.mean([env.success(tr) for tr in s[m]])) for m in s}
           for s in rec.samples]
    (out / "per_condition.json").write_text(json.dumps(per) + "\n")
    print(f"seed {seed}: " + " ".join(f"{x:.2f}" for x in res.success_rate))
    for m in env.test_conditions:
        print(f"  condition {m}: " + " ".join(f"{row[str(m)]:.1f}" for row in per))
    c = args.show_condition
    print(f"  condition {c}, last iteration, target ee at steps {STEPS}: "
          f"{path(rec.samples[-1][c][0])}")
    src_env = cfg.make_env("arm3", "pull")
    demo = sample_condition(src_env, pipeline.source_test_skill(cfg).policies[c], c, 1, 0, 0,
                            2.0)[0]
    via, hook = (np.round(src_env.marker(k, c)[:2], 3) for k in ("via", "hook"))
    print(f"  condition {c}, source demo ee: {path(demo)}; markers via {via}, hook {hook}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103, 105])
    p.add_argument("--samples", type=int, default=5)
    p.add_argument("--iterations", type=int, default=20)
    p.add_argument("--reach-all-conditions", action="store_true")
    p.add_argument("--norm-transfer", action="store_true")
    p.add_argument("--show-condition", type=int, default=7, choices=(4, 5, 6, 7),
                   help="the held-out condition whose end-effector path is printed")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--cache", type=Path, required=True)
    args = p.parse_args()
    if args.reach_all_conditions:
        inproc.proxy_skills = reach_on_all_conditions
    if args.norm_transfer:
        norm_transfer()
    rec = Recorder()
    rec.install()
    for seed in args.seeds:
        run_seed(args, seed, rec)


if __name__ == "__main__":
    main()
