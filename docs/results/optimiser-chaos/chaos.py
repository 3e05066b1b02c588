"""How fast does iLQG forget a last-bit change? Two runs that differ by 1e-12 in the initial
policy's variance, compared iteration by iteration (run from the repo root)::

    python docs/results/optimiser-chaos/chaos.py --robot tendon3 --task pull --seeds 10 11 12 13 \\
        --out docs/results/optimiser-chaos/tendon3_pull.json

Both runs are the optimiser of the table (``config_for``; ``--ilqg`` replaces fields of its
config, e.g. the pull target's ``{"reject_worse": true}``) on the task's shaped cost and its
held-out conditions. After every iteration it records, between the two runs: the relative
difference of the states of the iteration's episodes (‖X_A − X_B‖ / ‖X_A‖) and of their mean
cost, the largest relative difference of a condition's feed-forward term k (‖k_A − k_B‖ / ‖k_A‖
over steps), the relative difference of the conditions' η and of their step multipliers,
and the success rates. A third run repeats the first exactly, which checks that the difference
comes from the perturbation and not from nondeterminism. Prints one line per seed and iteration.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
from dataclasses import replace  # noqa: E402
from multiprocessing import Pool  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.envs import make_env  # noqa: E402
from common.run.learn_skill import config_for  # noqa: E402
from common.trajopt.algorithm import ILQG, IterationLog  # noqa: E402

PERTURBATION = 1e-12


def _trace(robot: str, task: str, seed: int, iterations: int, ilqg: dict,
           scale: float) -> list[tuple[IterationLog, dict[int, np.ndarray], np.ndarray]]:
    """Each iteration's log, the feed-forward terms k of the policies it left, and the states
    of its episodes."""
    env = make_env(robot, task, T=100)
    cfg = config_for(env, seed=seed, **ilqg)
    cfg = replace(cfg, init_var=cfg.init_var * scale)
    opt = ILQG(env, env.test_conditions, cfg)
    costs = {m: env.cost("shaped", m) for m in opt.conditions}
    out = []
    for _ in range(iterations):
        samples = opt.sample()
        states = np.stack([tr.X for m in opt.conditions for tr in samples[m]])
        log = opt.update(samples, costs)
        out.append((log, {m: p.k.copy() for m, p in opt.policies.items()}, states))
    return out


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1e-300))


def compare(job: tuple[str, str, int, int, dict]) -> dict:
    """The per-iteration differences of one seed's perturbed run and of its exact repeat."""
    robot, task, seed, iterations, ilqg = job
    base = _trace(robot, task, seed, iterations, ilqg, 1.0)
    again = _trace(robot, task, seed, iterations, ilqg, 1.0)
    moved = _trace(robot, task, seed, iterations, ilqg, 1.0 + PERTURBATION)
    rows = []
    for (la, ka, xa), (lb, kb, xb), (lc, kc, _) in zip(base, moved, again, strict=True):
        rows.append({
            "iteration": la.iteration + 1,
            "states": _rel(xa, xb),
            "cost": _rel([la.cost], [lb.cost]),
            "k": max(_rel(ka[m], kb[m]) for m in ka),
            "eta": _rel(la.eta, lb.eta),
            "step_mult": _rel(la.step_mult, lb.step_mult),
            "success": [la.success_rate, lb.success_rate],
            "repeat_identical": bool(la.cost == lc.cost and all(
                np.array_equal(ka[m], kc[m]) for m in ka)),
        })
    return {"seed": seed, "rows": rows}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default="tendon3")
    p.add_argument("--task", default="pull")
    p.add_argument("--seeds", type=int, nargs="+", default=[10, 11, 12, 13])
    p.add_argument("--iterations", type=int, default=15)
    p.add_argument("--ilqg", type=json.loads, default={},
                   help='JSON of ILQGConfig fields to replace, e.g. \'{"reject_worse": true}\'')
    p.add_argument("--out", type=Path, required=True, help="JSON of every row")
    a = p.parse_args()
    jobs = [(a.robot, a.task, s, a.iterations, a.ilqg) for s in a.seeds]
    with Pool(2) as pool:
        found = pool.map(compare, jobs, chunksize=1)
    for res in found:
        for r in res["rows"]:
            print(f"seed {res['seed']} it {r['iteration']:2d}: states {r['states']:.1e} "
                  f"cost {r['cost']:.1e} "
                  f"k {r['k']:.1e} eta {r['eta']:.1e} step {r['step_mult']:.1e} success "
                  f"{r['success'][0]:.2f}/{r['success'][1]:.2f}"
                  + ("" if r["repeat_identical"] else "  (repeat NOT identical)"))
    record = {"command": "python " + shlex.join(sys.argv), "perturbation": PERTURBATION,
              "robot": a.robot, "task": a.task, "ilqg": a.ilqg, "seeds": found}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(record, indent=1) + "\n")


if __name__ == "__main__":
    main()
