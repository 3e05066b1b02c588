"""The image experiment's steps (paper §5.4): what the embedding and the target see when the
robots are watched by a camera instead of read out.

- The proxy and test demos are rendered from their stored states by one fixed camera
  (:data:`WORKSPACE_CAMERA`, the same for both robots), so cached skills serve image runs too;
  a frame trajectory enters :class:`~common.embedding.ProxyData` flattened, ``[T, H·W·3]``
  in 0–255 (the convention of ``EmbeddingConfig.image``).
- f̄ is the mean of f over the frames of the source's test demos, as for states.
- The target runs on :class:`~common.envs.observed.ObservedEnv`: its state carries g of the
  frame of each step, and the transfer cost is ½‖x̃[features] − f̄‖², quadratic in them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from common.embedding import Embedding, ProxyData, TrajKey
from common.envs import make_env
from common.envs.env import Env
from common.envs.observed import Featurize, ObservedEnv
from common.envs.render import WORKSPACE_CAMERA
from common.run.skills import Skill

Size = tuple[int, int]
"""A frame's ``(height, width)``."""


def render_demos(skill: Skill, condition: int, size: Size) -> np.ndarray:
    """uint8 frames ``[N, T, H, W, 3]`` of a skill's demos in one condition, rendered from
    their stored states."""
    env = make_env(skill.spec.robot, skill.spec.task, T=skill.spec.T)
    X = skill.X[condition]
    height, width = size
    frames = env.render_states(X.reshape(-1, X.shape[-1]), condition, width, height,
                               WORKSPACE_CAMERA)
    return frames.reshape(*X.shape[:2], height, width, 3)


def flat(frames: np.ndarray) -> np.ndarray:
    """Frames ``[..., T, H, W, 3]`` as the embedding's input ``[..., T, H·W·3]`` (float64)."""
    return frames.reshape(*frames.shape[:-3], -1).astype(np.float64)


def frame_keys(skills: Mapping[str, Skill], size: Size) -> dict[TrajKey, np.ndarray]:
    """Every demo's frames, flattened, keyed by (task, condition, sample)."""
    out = {}
    for task, skill in skills.items():
        for m in skill.spec.conditions:
            for n, frames in enumerate(flat(render_demos(skill, m, size))):
                out[TrajKey(task, m, n)] = frames
    return out


def image_proxy_data(source: Mapping[str, Skill], target: Mapping[str, Skill], size: Size,
                     source_robot: str, target_robot: str) -> ProxyData:
    """The embedding learner's input for an image run: both robots' proxy demos as frames."""
    return ProxyData(frame_keys(source, size), frame_keys(target, size), source_robot,
                     target_robot)


def featurizer(emb: Embedding) -> Featurize:
    """g on uint8 frames ``[B, H, W, 3]``, in float32 (a conv net's speed; the features'
    rounding, ~1e-7, is far below anything the optimiser resolves)."""

    def featurize(frames: np.ndarray) -> np.ndarray:
        x = torch.from_numpy(frames.reshape(len(frames), -1).astype(np.float32))
        with torch.no_grad():
            return emb.g_torch(x).double().numpy()

    return featurize


def observed_env(env: Env, emb: Embedding, size: Size, featurize: Featurize | None = None
                 ) -> ObservedEnv:
    """``env`` whose state carries g's features of the frame of each step (``featurize``: a
    late-bound g of ``emb``'s feature size instead, as the target service's)."""
    return ObservedEnv(env, featurize or featurizer(emb), emb.feature_dim, size,
                       WORKSPACE_CAMERA)
