"""Offscreen rendering (works on CPU-only machines with ``MUJOCO_GL=egl``) and image strips.

The scene's ``<visual><quality shadowsize="0" offsamples="0"/>`` and its floor's coarse grid
keep CPU rendering at about 1000 frames per second at 64 px (``benchmarks/render.py``; DESIGN
§5: about 15 with shadows). Rendering uses its own ``MjData`` copy of
the state, so it never perturbs an episode. ``common.envs`` sets ``MUJOCO_GL=egl`` by default.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

if TYPE_CHECKING:
    from common.envs.env import Env


def render_state(env: Env, width: int, height: int, camera: str = "top") -> np.ndarray:
    """``[height, width, 3]`` uint8 image of ``env``'s current state from ``camera``."""
    key = (width, height)
    if key not in env._renderers:
        env._renderers[key] = (mujoco.Renderer(env.model, height, width), mujoco.MjData(env.model))
    renderer, scratch = env._renderers[key]
    scratch.qpos[:], scratch.qvel[:] = env.data.qpos, env.data.qvel
    mujoco.mj_forward(env.model, scratch)
    renderer.update_scene(scratch, camera=camera)
    return renderer.render().copy()


def strip(frames: Sequence[np.ndarray]) -> np.ndarray:
    """Frames ``[H, W, 3]`` side by side, as one ``[H, n·W, 3]`` image."""
    return np.concatenate(list(frames), axis=1)


def save_png(image: np.ndarray, path: str | Path) -> Path:
    """Write a uint8 RGB image as PNG; returns the path."""
    from PIL import Image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(image, dtype=np.uint8)).save(path)
    return path
