"""Offscreen rendering (works on CPU-only machines with ``MUJOCO_GL=egl``) and image strips.

The scene's ``<visual><quality shadowsize="0" offsamples="0"/>`` and its floor's coarse grid
keep CPU rendering at about 1000 frames per second at 64 px (``benchmarks/render.py``; DESIGN
§5: about 15 with shadows). Rendering uses its own ``MjData`` copy of
the state, so it never perturbs an episode. ``common.envs`` sets ``MUJOCO_GL=egl`` by default.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np


class Camera:
    """Renders a model's states offscreen, one ``mujoco.Renderer`` (and a scratch ``MjData``, so
    an episode's own data is never touched) per image size, made on first use."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._renderers: dict[tuple[int, int], tuple[mujoco.Renderer, mujoco.MjData]] = {}

    def render(self, qpos: np.ndarray, qvel: np.ndarray, width: int, height: int,
               camera: str = "top") -> np.ndarray:
        """``[height, width, 3]`` uint8 image of the state (``qpos``, ``qvel``) from ``camera``."""
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = (mujoco.Renderer(self._model, height, width),
                                    mujoco.MjData(self._model))
        renderer, scratch = self._renderers[key]
        scratch.qpos[:], scratch.qvel[:] = qpos, qvel
        mujoco.mj_forward(self._model, scratch)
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
