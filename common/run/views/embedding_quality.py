"""Is a learned embedding informative on real robot data? Checked on held-out proxy
trajectories: fresh episodes of the proxy policies with noise that no training demo used.

- alignment: mean ‖f(s_S) − g(s_T)‖ over time-paired held-out states against shuffled pairs;
- spread: the source features' variance and effective rank (a collapsed space has neither);
- end-effector probe: a ridge regression from f's features of the training demos to the source
  end effector, evaluated on held-out source episodes (RMSE in metres), and the same probe
  applied to g's features of held-out *target* episodes to predict the target's end effector
  (does the space mean "where the hand is" for both robots?).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from common.embedding import Embedding
from common.embedding.diagnostics import alignment_report, feature_spread, ridge_probe
from common.envs import Env, make_env
from common.envs.render import WORKSPACE_CAMERA
from common.run.images import flat
from common.run.skills import Skill, heldout_rollouts
from common.trajectory import Trajectory


@dataclass(frozen=True)
class EmbeddingQuality:
    """The checks' figures (see the module docstring); ``ee_std`` is the spread of the held-out
    end-effector positions, the RMSE of always predicting their mean; ``ee_r2_*`` are the probes'
    R² (1: perfect, 0: no better than the mean)."""

    paired_distance: float
    unpaired_distance: float
    alignment_ratio: float
    feature_variance: float
    effective_rank: float
    ee_rmse_source: float
    ee_rmse_target_through_g: float
    ee_std: float
    ee_r2_source: float
    ee_r2_target_through_g: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


Size = tuple[int, int] | None
"""An image experiment's frame ``(height, width)``; None: the embedding sees agent states."""


def embedding_input(env: Env, X: np.ndarray, condition: int, size: Size) -> np.ndarray:
    """What the embedding sees of full states ``[N, dX]`` of ``env`` in ``condition``: their
    agent part, or their frames (flattened) rendered by the workspace camera."""
    if size is None:
        return X[:, env.agent_slice]
    return flat(env.render_states(X, condition, size[1], size[0], WORKSPACE_CAMERA))


def _skill_env(skill: Skill) -> Env:
    return make_env(skill.spec.robot, skill.spec.task, T=skill.spec.T)


def _agent(trajs: Mapping[int, list[Trajectory]], skill: Skill, size: Size
           ) -> dict[tuple, np.ndarray]:
    env = _skill_env(skill)
    return {(m, n): embedding_input(env, tr.X, m, size) for m, ts in trajs.items()
            for n, tr in enumerate(ts)}


def _ee(trajs: Mapping[int, list[Trajectory]]) -> dict[tuple, np.ndarray]:
    return {(m, n): tr.point("ee")[0][:, :2] for m, ts in trajs.items() for n, tr in enumerate(ts)}


@dataclass(frozen=True)
class HeldoutPairs:
    """Time-paired held-out proxy episodes of two robots, stacked ``[N·T, ·]``: agent states
    and end-effector positions (x, y), in the same order on both sides."""

    source: np.ndarray
    target: np.ndarray
    source_ee: np.ndarray
    target_ee: np.ndarray


def heldout_pairs(source: Mapping[str, Skill], target: Mapping[str, Skill], n: int = 3,
                  size: Size = None) -> HeldoutPairs:
    """``n`` fresh episodes per condition of every proxy skill both robots have, paired by
    (task, condition, episode) and by step (their frames of ``size``, if given)."""
    xs, xt, es, et = [], [], [], []
    for task in sorted(set(source) & set(target)):
        hs, ht = heldout_rollouts(source[task], n), heldout_rollouts(target[task], n)
        s_states, t_states = _agent(hs, source[task], size), _agent(ht, target[task], size)
        s_ee, t_ee = _ee(hs), _ee(ht)
        keys = sorted(s_states)
        xs += [s_states[k] for k in keys]
        xt += [t_states[k] for k in keys]
        es += [s_ee[k] for k in keys]
        et += [t_ee[k] for k in keys]
    return HeldoutPairs(*(np.concatenate(a) for a in (xs, xt, es, et)))


def embedding_quality(emb: Embedding, source: Mapping[str, Skill], target: Mapping[str, Skill],
                      n: int = 3, size: Size = None) -> EmbeddingQuality:
    """Check ``emb`` on ``n`` held-out episodes per condition of every shared proxy skill (on
    their frames of ``size`` in an image experiment)."""
    held = heldout_pairs(source, target, n, size)
    xs, xt, es, et = held.source, held.target, held.source_ee, held.target_ee
    tasks = sorted(set(source) & set(target))
    f_train = np.concatenate([emb.f(_demo_inputs(source[task], size)) for task in tasks])
    e_train = np.concatenate([_demo_ee(source[task]) for task in tasks])
    align, spread = alignment_report(emb, xs, xt), feature_spread(emb.f(xs))
    probe_s = ridge_probe(f_train, e_train, emb.f(xs), es)
    probe_t = ridge_probe(f_train, e_train, emb.g(xt), et)
    return EmbeddingQuality(align.paired, align.unpaired, align.ratio, spread.total_variance,
                            spread.effective_rank, probe_s.rmse, probe_t.rmse,
                            float(np.sqrt(((es - es.mean(0)) ** 2).mean())), probe_s.r2,
                            probe_t.r2)


def _demo_inputs(skill: Skill, size: Size) -> np.ndarray:
    """What the embedding sees of every demo, stacked ``[N·T, d]``."""
    env = _skill_env(skill)
    return np.concatenate([embedding_input(env, skill.X[m].reshape(-1, env.dX), m, size)
                           for m in skill.spec.conditions])


def _demo_ee(skill: Skill) -> np.ndarray:
    """End-effector positions of the demos' states (replayed through the simulator)."""
    env = make_env(skill.spec.robot, skill.spec.task, T=skill.spec.T)
    out = []
    for m in skill.spec.conditions:
        env.reset(m)
        for x in skill.X[m].reshape(-1, env.dX):
            env.set_state(x)
            out.append(env.points()[0][env.point_names.index("ee"), :2])
    return np.array(out)
