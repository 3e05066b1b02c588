"""How linear is the map from the source robot's agent state to the target's, on each
experiment's proxy data? (run from the repo root)::

    python docs/results/cca-linearity/probe.py --seeds 0 1 2 3 4 \\
        --cache runs/cache_probe --out docs/results/cca-linearity/probe.json

For each experiment and seed: the time pairs of the proxy demos (the pairs every method
trains on) fit, from the source's agent state, (a) a ridge regression (linear, as CCA's and
linear KCCA's maps are) and (b) the ``direct`` baseline's MLP (3 × 60 ReLU units, its default
training) to the target's agent state; both are scored on held-out proxy episodes (the
``embedding_quality`` episodes: fresh noise, paired by step) by R² averaged over the target's
position dimensions and, apart, its velocity dimensions. (c) A ridge regression from the
source's agent state to the target's hand position (x, y), and the same from the source's hand
position, fitted on two of each condition's three held-out episodes and scored on the third:
is where the target's hand goes a linear function of the source's state? The known
skills come from ``--cache`` (learned there when missing, as any run learns them).

With ``--task-policies ROOT`` (a ``python -m common.evaluation --methods shaped`` output, whose
``runs/shaped/seed<k>/policies.npz`` are the final policies of the target trained on the shaped
cost of the test task), (d) the same two maps, still fitted on the proxy pairs only, are scored
on the test task: the source's test demonstrations, paired step by step with five episodes per
test condition of that target's final policies (the successful ones; episode k with the
source's demo k mod N of the same condition). Those pairs are not a true correspondence (no
such thing is recorded), but both maps are scored on the same ones: how much worse does each
do off the proxy data?
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from common.embedding import fit_embedding  # noqa: E402
from common.embedding.diagnostics import ridge_probe  # noqa: E402
from common.embedding.pairing import paired_states, time_pairing  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.learn_skill import config_for  # noqa: E402
from common.run.pipeline import (  # noqa: E402
    agent_states,
    embedding_config,
    proxy_data,
    proxy_skills,
    source_test_skill,
)
from common.run.views.embedding_quality import heldout_pairs  # noqa: E402
from common.trajopt.io import load_policies  # noqa: E402
from common.trajopt.sampling import sample_condition  # noqa: E402

TASK_EPISODES = 5


def r2(pred: np.ndarray, y: np.ndarray) -> float:
    """R² averaged over the columns of ``y``."""
    sst = ((y - y.mean(0)) ** 2).sum(0)
    return float(np.mean(1.0 - ((y - pred) ** 2).sum(0) / np.maximum(sst, 1e-300)))


def halves(y: np.ndarray) -> tuple[slice, slice]:
    """The position and velocity halves of an agent state."""
    d = y.shape[1] // 2
    return slice(0, d), slice(d, 2 * d)


def task_pairs(cfg: RunConfig, policies: Path) -> tuple[np.ndarray, np.ndarray]:
    """Source test demos and the shaped target's successful test-task episodes, paired by
    condition, episode (k with demo k mod N) and step: agent states ``[M·T, d_S]``,
    ``[M·T, d_T]``."""
    env = cfg.make_env(cfg.spec.target_robot, cfg.spec.test_task)
    demos, finals = source_test_skill(cfg), load_policies(policies)
    xs, xt = [], []
    for m in env.test_conditions:
        source = agent_states(demos, m)
        episodes = sample_condition(env, finals[m], m, TASK_EPISODES, cfg.seed + 5000, 0,
                                    config_for(env).noise_smooth_sigma)
        for k, tr in enumerate(e for e in episodes if env.success(e)):
            xs.append(source[k % len(source)])
            xt.append(tr.X[:, env.agent_slice])
    return np.concatenate(xs), np.concatenate(xt)


def probe(experiment: str, seed: int, cache: Path, task_policies: Path | None = None
          ) -> dict[str, float]:
    """The figures of the module docstring for one experiment and seed."""
    cfg = RunConfig(experiment=experiment, seed=seed, cache=cache)
    source = proxy_skills(cfg, cfg.spec.source_robot)
    target = proxy_skills(cfg, cfg.spec.target_robot)
    data = proxy_data(cfg, source, target)
    pairing = time_pairing(data, cfg.proxy_tasks)
    xs, xt = paired_states(data, pairing)
    held = heldout_pairs(source, target)
    pos, vel = halves(xt)
    out = {}
    for name, part in (("positions", pos), ("velocities", vel)):
        out[f"linear_r2_{name}"] = ridge_probe(xs, xt[:, part], held.source,
                                               held.target[:, part]).r2
    direct = fit_embedding("direct", data, pairing, embedding_config(cfg), seed)
    pred, truth = direct.f(held.source), direct.g(held.target)  # the target's normalised state
    out["mlp_r2_positions"], out["mlp_r2_velocities"] = r2(pred[:, pos], truth[:, pos]), \
        r2(pred[:, vel], truth[:, vel])
    # the target's hand from the source's state: fitted on two of each condition's three
    # held-out episodes, scored on the third (the demos carry no hand positions of both robots)
    fit_rows = (np.arange(len(held.source)) // cfg.T) % 3 != 2
    for name, x in (("state", held.source), ("hand", held.source_ee)):
        out[f"hand_r2_from_source_{name}"] = ridge_probe(
            x[fit_rows], held.target_ee[fit_rows], x[~fit_rows], held.target_ee[~fit_rows]).r2
    if task_policies is not None:
        ts, tt = task_pairs(cfg, task_policies / "runs" / "shaped" / f"seed{seed}" /
                            "policies.npz")
        out["task_pairs"] = float(len(ts) // cfg.T)
        out["task_linear_r2_positions"] = ridge_probe(xs, xt[:, pos], ts, tt[:, pos]).r2
        out["task_mlp_r2_positions"] = r2(direct.f(ts)[:, pos], direct.g(tt)[:, pos])
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--experiments", nargs="+", default=["button", "pull"])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--cache", type=Path, required=True, help="the known skills' cache")
    p.add_argument("--out", type=Path, required=True, help="JSON of every figure")
    p.add_argument("--task-policies", nargs="+", default=None, metavar="EXPERIMENT=ROOT",
                   help="score the maps on the test task too, against the final policies of "
                        "ROOT's shaped runs (one per experiment, e.g. pull=runs/shaped-pull)")
    a = p.parse_args()
    roots = dict(item.split("=", 1) for item in a.task_policies or [])
    results = {}
    for exp in a.experiments:
        results[exp] = {}
        for seed in a.seeds:
            root = Path(roots[exp]) if exp in roots else None
            results[exp][seed] = probe(exp, seed, a.cache, root)
            print(exp, seed, " ".join(f"{k} {v:.3f}" for k, v in results[exp][seed].items()),
                  flush=True)
    print("| experiment | " + " | ".join(results[a.experiments[0]][a.seeds[0]]) + " |")
    print("|---" * (1 + len(results[a.experiments[0]][a.seeds[0]])) + "|")
    for exp, by_seed in results.items():
        keys = next(iter(by_seed.values()))
        means = [np.mean([by_seed[s][k] for s in by_seed]) for k in keys]
        print(f"| {exp} | " + " | ".join(f"{m:.3f}" for m in means) + " |")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"seeds": a.seeds, "results": results}, indent=1) + "\n")


if __name__ == "__main__":
    main()
