"""Offscreen frames per second (``mujoco.Renderer`` on an env's model and state, the top camera
or ``--camera``, CPU through EGL/Mesa) with the committed floor
against the floor drawn as it was before 2026-12-22 (a plane's third size, the spacing of the
grid MuJoCo draws it with, at 0.01: 240 x 240 quads), in the same run, alternating, best of
``--repeats`` each. Prints milliseconds per frame and the ratio per robot × test task and size.

    .venv/bin/python benchmarks/render.py [--frames 200 --repeats 3]
    .venv/bin/python benchmarks/render.py --camera workspace --sizes 64 48 32
"""

from __future__ import annotations

import argparse
import time

import mujoco

from common.envs import Env, make_env

PAIRS = (("arm3", "button"), ("arm4", "button"), ("tendon3", "pull"))
OLD_GRID = 0.01


def ms_per_frame(env: Env, grid: float, size: int, frames: int, camera: str = "top") -> float:
    """Mean milliseconds of ``frames`` renders of the env's state at ``size`` px from
    ``camera``, by a renderer made with the floor's grid spacing ``grid`` (MuJoCo builds a plane's
    grid when the rendering context is made, so each setting gets its own renderer)."""
    floor = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    kept = float(env.model.geom_size[floor, 2])
    env.model.geom_size[floor, 2] = grid
    try:
        with mujoco.Renderer(env.model, size, size) as renderer:
            renderer.update_scene(env.data, camera=camera)
            renderer.render()
            start = time.perf_counter()
            for _ in range(frames):
                renderer.render()
            return (time.perf_counter() - start) / frames * 1e3
    finally:
        env.model.geom_size[floor, 2] = kept


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=200)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--sizes", type=int, nargs="+", default=[64, 128])
    p.add_argument("--camera", default="top", help="a camera of assets/scene.xml")
    a = p.parse_args()
    print(f"{'robot/task':16s} {'px':>4s} {'now ms':>8s} {'old ms':>8s} {'now fps':>8s} "
          f"{'old/now':>8s}")
    for robot, task in PAIRS:
        env = make_env(robot, task)
        env.reset(env.test_conditions[0])
        floor = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        grid = float(env.model.geom_size[floor, 2])
        for size in a.sizes:
            now, old = [], []
            for _ in range(a.repeats):
                old.append(ms_per_frame(env, OLD_GRID, size, a.frames, a.camera))
                now.append(ms_per_frame(env, grid, size, a.frames, a.camera))
            print(f"{robot + '/' + task:16s} {size:4d} {min(now):8.3f} {min(old):8.3f} "
                  f"{1e3 / min(now):8.0f} {min(old) / min(now):8.2f}")


if __name__ == "__main__":
    main()
