"""Does pull's learned space know where the hand is in the pull task's own region, and is it
worse where the ``ifs`` target fails? Per tuning seed and held-out condition (run from the repo
root)::

    python docs/results/pull-cond7-diagnosis/task_region_probe.py \\
        --seeds 100 101 102 103 105 106 107 108 109 [--reach-all-conditions] \\
        --cache DIR --out FILE.json
    python docs/results/pull-cond7-diagnosis/task_region_probe.py --summarize FILE.json ... \\
        [--outcomes docs/results/pull-cond7-diagnosis/f5d53b3]

For each seed: the run's embedding (pull's defaults: ``ifs``, time pairing, three members,
trained on the reach proxy's training conditions), and a ridge probe from f's features of the
source's reach demos to the source's end effector (as ``common.run.views.embedding_quality``
fits it).
The probe is then read on states the embedding never saw, per held-out condition of the pull
task: f's features of the source's pull demos (``f``: the states whose features f̄ the target
tracks) and g's features of the tendon arm's own pull episodes, those of its skill learned on
the *shaped* cost (``g``: states of a tendon arm that does swing round the block). Each is the
RMSE (m) of the probed against the true end effector over the demo steps; ``g_first40`` is the
same over the first 40 steps (the swing out to the via point). For comparison ``reach_f`` and
``reach_g`` are the probe's errors on held-out reach episodes (``embedding_quality``'s
figures). ``matched_ratio``: the mean feature distance ‖g(s_T) − f(s_S)‖ from each of the
tendon arm's pull states to the source pull state whose end effector is nearest (within 2 cm;
``matched_share`` of the tendon states have one), over the distance to a random source pull
state of the condition; ``reach_ratio`` is ``embedding_quality``'s time-paired figure on held-out
reach episodes (small: paired states are close in the space), ``reach_matched_ratio`` the
end-effector-matched figure on them (the same measure as ``matched_ratio``, where the embedding
was trained). A diagnostic, not an option of the product: it changes nothing.
"""

from __future__ import annotations

from common.run.threads import limit_threads

limit_threads()

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from per_condition import reach_on_all_conditions  # noqa: E402  (the script beside this one)

from common.embedding.diagnostics import ridge_probe  # noqa: E402
from common.envs import make_env  # noqa: E402
from common.evaluation.table import tabled_run  # noqa: E402
from common.run.experiment import RunConfig  # noqa: E402
from common.run.pipeline import (  # noqa: E402
    agent_states,
    learn_embedding,
    proxy_data,
    proxy_skills,
    skill_spec,
    source_test_skill,
)
from common.run.skills import Skill, heldout_rollouts, learn_skill  # noqa: E402
from common.run.views.embedding_quality import _demo_ee, _demo_inputs, embedding_quality  # noqa: E402

SWING = 40  # steps of the shaped cost's via-point window (0.4 of T = 100)
MATCH = 0.02  # m: end effectors this close count as the same place


def demo_ee(skill: Skill) -> dict[int, np.ndarray]:
    """End effector ``[N, T, 2]`` of each condition's demos (replayed through the simulator)."""
    shape = next(iter(skill.X.values())).shape[:2]
    ee = _demo_ee(skill).reshape(len(skill.spec.conditions), *shape, 2)
    return dict(zip(skill.spec.conditions, ee, strict=True))


def probe_rmse(probe_fit: tuple[np.ndarray, np.ndarray], feats: np.ndarray,
               ee: np.ndarray) -> float:
    """RMSE (m) of the probe fitted on ``probe_fit`` read on ``feats`` against ``ee``."""
    f_train, e_train = probe_fit
    return ridge_probe(f_train, e_train, feats.reshape(-1, feats.shape[-1]),
                       ee.reshape(-1, 2)).rmse


def matched_ratio(f_src: np.ndarray, ee_src: np.ndarray, g_tgt: np.ndarray,
                  ee_tgt: np.ndarray, rng: np.random.Generator) -> tuple[float, float]:
    """Feature distance of each target state to the source state whose end effector is nearest
    (within ``MATCH`` m), over its distance to a random source state; and the share of target
    states that have such a match. Rows are states (``[n, k]`` features, ``[n, 2]`` positions)."""
    d = np.linalg.norm(ee_tgt[:, None] - ee_src[None], axis=-1)
    nearest = d.argmin(1)
    ok = d[np.arange(len(d)), nearest] < MATCH
    paired = np.linalg.norm(g_tgt[ok] - f_src[nearest[ok]], axis=1).mean()
    other = rng.integers(len(f_src), size=int(ok.sum()))
    unpaired = np.linalg.norm(g_tgt[ok] - f_src[other], axis=1).mean()
    return float(paired / unpaired), float(ok.mean())


def reach_matched_ratio(emb, source: Skill, target: Skill, seed: int) -> float:
    """:func:`matched_ratio` on held-out reach episodes of both robots (mean over conditions):
    what the figure is where the embedding was trained."""
    hs, ht = heldout_rollouts(source, 3), heldout_rollouts(target, 3)
    env_s, env_t = (make_env(k.spec.robot, k.spec.task, T=k.spec.T) for k in (source, target))
    ratios = []
    for m in source.spec.conditions:
        xs = np.concatenate([tr.X[:, env_s.agent_slice] for tr in hs[m]])
        xt = np.concatenate([tr.X[:, env_t.agent_slice] for tr in ht[m]])
        es = np.concatenate([tr.point("ee")[0][:, :2] for tr in hs[m]])
        et = np.concatenate([tr.point("ee")[0][:, :2] for tr in ht[m]])
        ratios.append(matched_ratio(emb.f(xs), es, emb.g(xt), et,
                                    np.random.default_rng([seed, m, 1]))[0])
    return float(np.mean(ratios))


def reach_probe_data(emb, reach: Skill) -> tuple[np.ndarray, np.ndarray]:
    """What the probe is fitted on: f's features of the source's reach demos, and their hands."""
    return emb.f(_demo_inputs(reach, None)), _demo_ee(reach)


def pull_paths(cfg: RunConfig, cache: Path) -> tuple[Skill, Skill]:
    """The source's pull skill and the tendon arm's, learned on the shaped cost in the same
    conditions: the states the probe is read on."""
    src = source_test_skill(cfg)
    return src, learn_skill(skill_spec(cfg, "tendon3", "pull", src.spec.conditions), cache)


def seed_rows(seed: int, cache: Path, reach_all: bool = False) -> list[dict]:
    """The figures of one seed, one row per held-out condition (printed as they come)."""
    cfg = RunConfig(experiment="pull", method="ifs", seed=seed, cache=cache)
    proxies = reach_on_all_conditions if reach_all else proxy_skills
    source, target = proxies(cfg, "arm3"), proxies(cfg, "tendon3")
    emb = learn_embedding(cfg, proxy_data(cfg, source, target)).embedding
    quality = embedding_quality(emb, source, target)
    reach_matched = reach_matched_ratio(emb, source["reach"], target["reach"], seed)
    fit = reach_probe_data(emb, source["reach"])
    src, tendon = pull_paths(cfg, cache)
    conds = src.spec.conditions
    rows = []
    src_ee, tendon_ee = demo_ee(src), demo_ee(tendon)
    for m in conds:
        s_states, t_states = agent_states(src, m), agent_states(tendon, m)
        s_ee, t_ee = src_ee[m], tendon_ee[m]
        t_feats = emb.g(t_states.reshape(-1, t_states.shape[-1])).reshape(*t_states.shape[:2], -1)
        s_feats = emb.f(s_states.reshape(-1, s_states.shape[-1]))
        ratio, share = matched_ratio(s_feats, s_ee.reshape(-1, 2),
                                     t_feats.reshape(-1, t_feats.shape[-1]), t_ee.reshape(-1, 2),
                                     np.random.default_rng([seed, m]))
        rows.append({
            "seed": seed, "condition": m,
            "f": probe_rmse(fit, s_feats, s_ee),
            "g": probe_rmse(fit, t_feats, t_ee),
            "g_first40": probe_rmse(fit, t_feats[:, :SWING], t_ee[:, :SWING]),
            "matched_ratio": ratio, "matched_share": share,
            "tendon_shaped_success": float(tendon.success[m].mean()),
            "reach_f": quality.ee_rmse_source, "reach_g": quality.ee_rmse_target_through_g,
            "reach_ratio": quality.alignment_ratio, "reach_matched_ratio": reach_matched,
        })
        print(" ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                       for k, v in rows[-1].items()), flush=True)
    return rows


def summarize(files: list[Path], outcomes: Path | None) -> None:
    """Print each file's figures per condition and, given ``outcomes``, set them against the
    ``ifs`` target's outcome per cell (mean success of iterations 11-15 in
    ``outcomes/seed<k>/per_condition.json``, written by ``per_condition.py``): cells below 0.5
    against the others, a one-sided permutation test of the difference, and the rank
    correlation with the success."""
    keys = ("f", "g", "g_first40", "matched_ratio")
    for path in files:
        rows = json.loads(path.read_text())
        print(f"{path}: {len(rows)} cells; on reach: f {_mean(rows, 'reach_f'):.3f}, "
              f"g {_mean(rows, 'reach_g'):.3f}, ratio {_mean(rows, 'reach_ratio'):.3f}, "
              f"matched ratio {_mean(rows, 'reach_matched_ratio'):.3f}")
        for m in sorted({r["condition"] for r in rows}):
            sel = [r for r in rows if r["condition"] == m]
            print(f"  condition {m}: " + ", ".join(f"{k} {_mean(sel, k):.3f}" for k in keys))
        if outcomes is not None:
            against_outcomes(rows, keys, outcomes)


def against_outcomes(rows: list[dict], keys: tuple[str, ...], outcomes: Path) -> None:
    """Set each figure of ``keys`` against the ``ifs`` target's outcome per cell (mean success
    of iterations 11-15 in ``outcomes/seed<k>/per_condition.json``): cells below 0.5 against
    the others, a one-sided permutation test of the difference, the rank correlation."""
    success = {}
    for r in rows:
        run = outcomes / f"seed{r['seed']}"
        per = json.loads((run / "per_condition.json").read_text()) if run.is_dir() \
            else tabled_run(run)["files"]["per_condition.json"]   # the study's runs.jsonl
        success[r["seed"], r["condition"]] = np.mean([it[str(r["condition"])]
                                                      for it in per[10:15]])
    ok = np.array([success[r["seed"], r["condition"]] for r in rows])
    rng = np.random.default_rng(0)
    for k in keys:
        v = np.array([r[k] for r in rows])
        fail = ok < 0.5
        diff = v[fail].mean() - v[~fail].mean()
        perm = [rng.permutation(v) for _ in range(20000)]
        p = np.mean([x[fail].mean() - x[~fail].mean() >= diff for x in perm])
        rho = np.corrcoef(np.argsort(np.argsort(v)), np.argsort(np.argsort(ok)))[0, 1]
        print(f"  {k}: failing cells ({fail.sum()}) {v[fail].mean():.3f}, others "
              f"{v[~fail].mean():.3f}, difference {diff:+.3f} (one-sided p {p:.3f}); "
              f"rank correlation with success {rho:+.2f}")


def _mean(rows: list[dict], key: str) -> float:
    return float(np.mean([r[key] for r in rows]))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103, 105])
    p.add_argument("--cache", type=Path)
    p.add_argument("--out", type=Path)
    p.add_argument("--reach-all-conditions", action="store_true",
                   help="train the reach proxies on all eight reach conditions "
                        "(per_condition.py's remedy)")
    p.add_argument("--summarize", type=Path, nargs="+", metavar="FILE",
                   help="print the figures of these --out files instead of running")
    p.add_argument("--outcomes", type=Path,
                   help="with --summarize: per_condition.py's folder of the same seeds and "
                        "embedding (e.g. docs/results/pull-cond7-diagnosis/f5d53b3), to set the "
                        "figures against the target's outcome per cell")
    args = p.parse_args()
    if args.summarize:
        summarize(args.summarize, args.outcomes)
        return
    if args.cache is None or args.out is None:
        p.error("--cache and --out are required unless --summarize is given")
    rows = [row for seed in args.seeds
            for row in seed_rows(seed, args.cache, args.reach_all_conditions)]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
