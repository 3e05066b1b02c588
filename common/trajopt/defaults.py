"""The optimiser's settings for one robot × task: the defaults with the robot's PD gains and
the task's own changes. Every known skill and every target is optimised with them, so this
module is part of the skills' code hash (``common.run.skills.SKILL_CODE``); the command line of
``common.run.learn_skill`` is not.
"""

from __future__ import annotations

from dataclasses import replace

from common.trajopt.algorithm import ILQGConfig

TASK_OVERRIDES: dict[str, dict[str, object]] = {"push": {"dyn_regularization": 1e-5}}
"""Per-task changes to :class:`ILQGConfig` (the same for every seed and robot). push: a ridge of
1e-5 instead of 1e-6 on the ``[xu, xu]`` block of the dynamics fits. The puck's state is the
same in every sample until the arm touches it, which left the fitted dynamics' puck columns
unidentified (spectral radii ~5 on arm4, seed 0); the η search then climbed to its ceiling and
gave up (``TrajOptError``). On pull and peg 1e-5 did worse than 1e-6 (docs/trajopt.md)."""


def config_for(env: object, **overrides: object) -> ILQGConfig:
    """The default config with the robot's own PD gains (if the env names them) and the task's
    :data:`TASK_OVERRIDES`, then ``overrides``."""
    cfg = ILQGConfig()
    spec = getattr(env, "robot_spec", None)
    if spec is not None and getattr(spec, "pd_gains", None):
        kp, kd = spec.pd_gains
        cfg = replace(cfg, pd_gains=kp, pd_vel_gains_mult=kd / kp)
    cfg = replace(cfg, **TASK_OVERRIDES.get(getattr(env, "task", None), {}))
    return replace(cfg, **overrides)
