"""Offscreen rendering (works on CPU-only machines with ``MUJOCO_GL=egl``) and image strips.

The scene's ``<visual><quality shadowsize="0" offsamples="0"/>`` and its floor's coarse grid
keep CPU rendering at about 1000 frames per second at 64 px (``benchmarks/render.py``; DESIGN
§5: about 15 with shadows). Rendering uses its own ``MjData`` copy of
the state, so it never perturbs an episode. ``common.envs`` sets ``MUJOCO_GL=egl`` by default.

Two cameras look straight down on the arm plane: ``top`` (the demos' strips) and
``workspace`` (the image experiment's, paper §5.4: as tight as holds the base, both arms'
episodes and every condition's block and goal). Pixels depend on the GL implementation (Mesa's
version, llvmpipe or a GPU): :func:`gl_info` names it, for frames to carry.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

WORKSPACE_CAMERA = "workspace"
"""The image experiment's camera (``assets/scene.xml``), the same for every robot."""


class Camera:
    """Renders a model's states offscreen, one ``mujoco.Renderer`` (and a scratch ``MjData``, so
    an episode's own data is never touched) per image size, made on first use."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._renderers: dict[tuple[int, int], tuple[mujoco.Renderer, mujoco.MjData]] = {}

    def render(self, qpos: np.ndarray, qvel: np.ndarray, width: int, height: int,
               camera: str = "top", out: np.ndarray | None = None) -> np.ndarray:
        """``[height, width, 3]`` uint8 image of the state (``qpos``, ``qvel``) from ``camera``
        (a fresh array, or written into ``out`` and returned)."""
        key = (width, height)
        if key not in self._renderers:
            self._renderers[key] = (mujoco.Renderer(self._model, height, width),
                                    mujoco.MjData(self._model))
        renderer, scratch = self._renderers[key]
        scratch.qpos[:], scratch.qvel[:] = qpos, qvel
        mujoco.mj_forward(self._model, scratch)
        renderer.update_scene(scratch, camera=camera)
        if out is not None:
            return renderer.render(out=out)
        return renderer.render().copy()


@functools.cache
def _gl_strings() -> tuple[tuple[str, str], ...]:
    from OpenGL import GL  # PyOpenGL, a dependency of mujoco; its platform follows MUJOCO_GL

    context = mujoco.GLContext(1, 1)
    try:
        with context.as_current():
            names = (("vendor", GL.GL_VENDOR), ("renderer", GL.GL_RENDERER),
                     ("version", GL.GL_VERSION))
            return tuple((key, GL.glGetString(name).decode()) for key, name in names)
    finally:
        context.free()


def gl_info() -> dict[str, str]:
    """What draws the offscreen frames: the GL ``vendor``, ``renderer`` and ``version``
    strings of a context like the renderers' (e.g. ``Mesa/X.org``, ``llvmpipe (LLVM 15.0.6,
    256 bits)``, ``4.5 (Compatibility Profile) Mesa 22.3.6``), the backend ``mujoco_gl``
    (``MUJOCO_GL``) and the ``mujoco`` version: pixels can differ between any two of these,
    so frames kept for later carry them. Queried once per process."""
    return {**dict(_gl_strings()), "mujoco_gl": os.environ.get("MUJOCO_GL", ""),
            "mujoco": mujoco.__version__}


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
