"""MuJoCo robots and tasks of the paper (planar arm3, arm4, tendon3; reach, push, peg, button,
pull), with the interface the trajectory optimiser and the samplers use.

    from common.envs import make_env, ROBOTS, TASKS, PAIRS
    env = make_env("arm4", "button", T=100)

See :mod:`common.envs.env` for the state layout and docs/envs.md for the geometry.
MUJOCO_GL defaults to ``egl`` (offscreen, CPU-only machines) when this package is imported
before mujoco; set it yourself to choose another backend.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from common.envs.env import Env, EnvConfig, make_env
from common.envs.registry import allow_pair, register_robot, register_task
from common.envs.robots import ROBOTS, RobotSpec
from common.envs.tasks import PAIRS, PROXY_TASKS, TASKS, TEST_TASKS, TaskSpec

__all__ = ["Env", "EnvConfig", "make_env", "ROBOTS", "RobotSpec", "TASKS", "TaskSpec", "PAIRS",
           "PROXY_TASKS", "TEST_TASKS", "allow_pair", "register_robot", "register_task"]
