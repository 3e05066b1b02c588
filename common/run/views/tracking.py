"""How closely the target's episodes follow the source's feature path: ‖g(s_T^t) − f̄_t‖ per step.

The transfer cost pulls g of the target's agent state toward f̄, the mean of f over the
source's (successful) test demonstrations of the same condition. ``tracking.png`` plots that
distance along the noise-free episodes of the target's initial and final policies, one panel
per test condition, each titled with whether the final episode succeeded: a final curve near 0
that still fails says the feature space does not carry what the task needs; one that stays
far says the optimiser did not follow it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from common.embedding import Embedding
from common.envs.env import Env
from common.envs.observed import ObservedEnv
from common.run.pipeline import feature_targets
from common.run.results import pyplot, save_figure
from common.run.skills import Skill
from common.trajopt.policy import LinearGaussianPolicy


def feature_distances(emb: Embedding, fbar: np.ndarray, env: Env | ObservedEnv,
                      condition: int, policy: LinearGaussianPolicy, seed: int
                      ) -> tuple[np.ndarray, bool]:
    """‖g(s_T^t) − f̄_t‖ ``[T]`` along the policy's mean-action episode from ``seed``, and
    whether the episode succeeded."""
    traj = env.rollout(condition, lambda t, x: policy.act(t, x), seed=seed)
    if isinstance(env, ObservedEnv):   # g of each step's frame is part of the state
        g = traj.X[:, env.feature_slice]
    else:
        g = emb.g(traj.X[:, env.agent_slice])
    return np.linalg.norm(g - fbar, axis=1), bool(env.success(traj))


def save_tracking_plot(emb: Embedding, source: Skill, env: Env,
                       rows: Mapping[str, Mapping[int, LinearGaussianPolicy]], seed: int,
                       path: Path, title: str, size: tuple[int, int] | None = None) -> Path:
    """One panel per test condition of ``env``: the distance to f̄ along each named policy
    set's episode (the last set's outcome in the panel's title), as a PNG; ``size``: an image
    experiment's frames, whose features f̄ is made of."""
    plt = pyplot()
    conditions = list(env.test_conditions)
    fig, axes = plt.subplots(1, len(conditions), figsize=(2.6 * len(conditions), 2.6), dpi=110,
                             sharey=True, squeeze=False)
    for ax, m in zip(axes[0], conditions, strict=True):
        fbar = feature_targets(emb, source, m, size)
        for (label, policies), style in zip(rows.items(), ("--", "-"), strict=False):
            dist, ok = feature_distances(emb, fbar, env, m, policies[m], seed)
            ax.plot(dist, style, label=label)
        ax.set_title(f"condition {m}: {'success' if ok else 'no success'}", fontsize=8)
        ax.set_xlabel("step t", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[0][0].set_ylabel("‖g(s_T) − f̄‖", fontsize=8)
    axes[0][-1].legend(fontsize=7, loc="best")
    return save_figure(fig, path, title)
