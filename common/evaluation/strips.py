"""Image strips of a target episode before and after transfer (the paper's Figures 4 and 7).

"Before" is the target's PD initial policy, before any transfer (where ``none`` and ``shaped``
start; a decoded start, ``--init-policy decoded``, already follows the source); "after" is the final
policy of a run (saved by the sweep as ``policies.npz``). Each row is one noise-free episode
of the first test condition, rendered at evenly spaced steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.embedding.store import EMBEDDING_FILE, load_embedding
from common.envs.env import Env
from common.envs.observed import ObservedEnv
from common.envs.render import strip
from common.run.experiment import RunConfig
from common.run.images import observed_env
from common.run.results import pyplot, save_figure
from common.run.views.animation import episode_frames
from common.trajopt.algorithm import initial_policy
from common.trajopt.io import load_policies
from common.trajopt.policy import LinearGaussianPolicy

STRIP_METHODS = ("none", "ifs")   # rows after the initial policy: these methods' final policies


@dataclass(frozen=True)
class StripRow:
    """One labelled row of frames and whether its episode succeeded."""

    label: str
    image: np.ndarray
    success: bool


def episode_strip(env: Env, condition: int, policy: LinearGaussianPolicy, seed: int,
                  frames: int = 8, size: int = 96) -> tuple[np.ndarray, bool]:
    """Frames of the policy's mean-action episode side by side, and whether it succeeded."""
    keep = set(np.linspace(0, env.T - 1, frames).astype(int).tolist())
    shots, ok = episode_frames(env, condition, policy, seed, keep, size)
    return strip(shots), ok


def strip_rows(cfg: RunConfig, finals: dict[str, Path]) -> list[StripRow]:
    """The initial policy's row, then one per named run folder holding ``policies.npz``."""
    spec = cfg.spec
    env = cfg.make_env(spec.target_robot, spec.test_task)
    m = env.test_conditions[0]
    policies: dict[str, tuple[Env | ObservedEnv, Callable[[], LinearGaussianPolicy]]] = {
        "initial policy (before transfer)": (env, lambda: initial_policy(env, m, cfg.ilqg(env)))}
    for name, path in finals.items():
        policies[f"{name}: after {cfg.iterations} iterations"] = (
            _seen_by(cfg, env, path), lambda path=path: load_policies(path)[m])
    rows = []
    for label, (on, make) in policies.items():
        image, ok = episode_strip(on, m, make(), cfg.seed)
        rows.append(StripRow(label, image, ok))
    return rows


def _seen_by(cfg: RunConfig, env: Env, policies: Path) -> Env | ObservedEnv:
    """The env a run's final policies act in: in an image experiment, one whose state carries
    the run's own g of each frame (its folder's embedding), else ``env`` itself."""
    emb = policies.parent / EMBEDDING_FILE
    if cfg.frame_size is None or not emb.is_file():
        return env
    return observed_env(env, load_embedding(emb), cfg.frame_size)


def save_strips(rows: list[StripRow], path: Path, title: str) -> Path:
    """The rows one under another, each titled with its label and outcome, as a PNG."""
    plt = pyplot()
    h, w = rows[0].image.shape[:2]
    fig, axes = plt.subplots(len(rows), 1, figsize=(w / 100, len(rows) * (h / 100 + 0.3)),
                             dpi=100, squeeze=False)
    for ax, row in zip(axes[:, 0], rows, strict=True):
        ax.imshow(row.image)
        ax.set_title(f"{row.label} — {'success' if row.success else 'no success'}",
                     fontsize=8, loc="left")
        ax.axis("off")
    return save_figure(fig, path, title)
