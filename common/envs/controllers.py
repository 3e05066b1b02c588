"""Controllers that need no learning: exploration (noise, PD to random poses) and scripted
solutions that know the task geometry (to show a task is solvable and for demos).

The scripted controller is an operational-space PD: in each phase some named points are pulled
toward world targets, ``τ = Σ Jᵀ (k_p (target − p) − k_d ṗ) − d·q̇``, and the joint torques are
turned into actions (divided by the motor gears, or, for tendon3, solved through the tendon
Jacobian). It reads the simulator directly, which a learner never does.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from common.envs.env import Controller, Env
from common.envs.model import anchor_to_world
from common.envs.tasks import BUTTON_GOAL, PULL_GOAL

PEG_LENGTH = 0.08  # assets/peg_tool.xml: the peg's tip is 0.08 m beyond the ee

# A phase: from fraction ``start`` of the episode on, pull each named point to its target
# (a position, or a function of nothing that returns one, for targets that follow an object).
Target = np.ndarray | Callable[[], np.ndarray]
Phase = tuple[float, dict[str, Target]]

OS_GAINS = (60.0, 4.0)  # operational-space stiffness (N/m) and damping (N·s/m)
JOINT_DAMPING = 0.05
JOINT_GAINS = (4.0, 0.4)  # joint-space PD of the path controller (N·m/rad, N·m·s/rad)


def noise_controller(env: Env, seed: int, std: float = 1.0, smooth: int = 3) -> Controller:
    """Gaussian action noise of std ``std`` (after smoothing over ``smooth`` steps), seeded."""
    rng = np.random.default_rng(seed)
    raw = rng.normal(0.0, 1.0, (env.T + smooth, env.dU))
    kernel = np.ones(smooth) / np.sqrt(smooth)
    u = np.stack([np.convolve(raw[:, i], kernel, "valid")[: env.T] for i in range(env.dU)], 1)
    return lambda t, x: std * u[t]


def random_pose_pd_controller(env: Env, seed: int, hold: int = 25,
                              noise: float = 0.3) -> Controller:
    """PD (the robot's ``pd_gains``) toward a new uniformly random joint pose every ``hold``
    steps, plus Gaussian action noise: GPS-style exploration that knows nothing of the task."""
    rng = np.random.default_rng(seed)
    lo, hi = _joint_box(env)
    poses = rng.uniform(lo, hi, (env.T // hold + 1, len(lo)))
    targets = np.stack([_agent_positions(env, q) for q in poses])
    kp, kd = env.robot_spec.pd_gains
    eps = rng.normal(0.0, noise, (env.T, env.dU))

    def control(t: int, x: np.ndarray) -> np.ndarray:
        s = x[env.agent_slice]
        err = targets[t // hold] - s[env.position_slice]
        return kp * err - kd * s[env.velocity_slice] + eps[t]

    return control


def _joint_box(env: Env) -> tuple[np.ndarray, np.ndarray]:
    """Joint ranges of the robot; unlimited joints get ±π."""
    m = env.model
    ids = [m.joint(n).id for n in env.robot_spec.joints]
    limited = m.jnt_limited[ids].astype(bool)
    lo = np.where(limited, m.jnt_range[ids, 0], -np.pi)
    hi = np.where(limited, m.jnt_range[ids, 1], np.pi)
    return lo, hi


def _agent_positions(env: Env, q: np.ndarray) -> np.ndarray:
    """The agent's position coordinates (joint angles or tendon lengths) at joint angles q."""
    scratch = mujoco.MjData(env.model)
    scratch.qpos[env._robot_qadr] = q
    mujoco.mj_fwdPosition(env.model, scratch)
    return env.agent.sources(scratch)[0].copy()


def torques_to_action(env: Env, tau: np.ndarray) -> np.ndarray:
    """The action that produces joint torques ``tau`` in the current state."""
    gear = env.model.actuator_gear[:, 0]
    if env.robot_spec.actuation == "tendon":
        return np.linalg.solve(env.agent.tendon_jacobian(env.data).T, tau) / gear
    return tau / gear


def phase_controller(env: Env, phases: list[Phase]) -> Controller:
    """Operational-space PD through ``phases`` (see the module docstring)."""
    m, d = env.model, env.data
    jac = np.zeros((3, m.nv))
    dofs = env._robot_dadr
    kp, kd = OS_GAINS

    def control(t: int, x: np.ndarray) -> np.ndarray:
        targets = [p for start, p in phases if t >= start * env.T][-1]
        tau = -JOINT_DAMPING * d.qvel[dofs]
        for name, target in targets.items():
            target = target() if callable(target) else target
            sid = m.site(name).id
            mujoco.mj_jacSite(m, d, jac, None, sid)
            J = jac[:2, dofs]
            force = kp * (target[:2] - d.site_xpos[sid, :2]) - kd * (J @ d.qvel[dofs])
            tau = tau + J.T @ force
        return np.clip(torques_to_action(env, tau), -3.0, 3.0)

    return control


def inverse_kinematics(env: Env, targets: dict[str, tuple[np.ndarray, float]], q0: np.ndarray,
                       iters: int = 60, damping: float = 1e-3) -> np.ndarray:
    """Joint angles (within the limits) that bring each named site to its world target in the
    plane, weighted least squares (``targets[name] = (position, weight)``), by damped
    Gauss-Newton from ``q0`` on a scratch copy of the model's data."""
    m, dofs = env.model, env._robot_dadr
    scratch, jac = mujoco.MjData(m), np.zeros((3, m.nv))
    lo, hi = _joint_box(env)
    q = np.array(q0, dtype=float)
    for _ in range(iters):
        scratch.qpos[env._robot_qadr] = q
        mujoco.mj_kinematics(m, scratch)
        mujoco.mj_comPos(m, scratch)
        rows, res = [], []
        for name, (target, w) in targets.items():
            sid = m.site(name).id
            mujoco.mj_jacSite(m, scratch, jac, None, sid)
            rows.append(w * jac[:2, dofs])
            res.append(w * (target[:2] - scratch.site_xpos[sid, :2]))
        J, r = np.vstack(rows), np.concatenate(res)
        step = np.linalg.solve(J.T @ J + damping * np.eye(len(q)), J.T @ r)
        q = np.clip(q + step, lo + 0.02, hi - 0.02)
    return q


def joint_path_controller(env: Env, times: np.ndarray, path: np.ndarray) -> Controller:
    """Joint-space PD (``JOINT_GAINS``) to the joint path ``path`` ``[K, n]``, linearly
    interpolated between the episode fractions ``times`` ``[K]`` and held at both ends."""
    d, dofs = env.data, env._robot_dadr
    kp, kd = JOINT_GAINS
    steps = np.arange(env.T) / env.T
    plan = np.stack([np.interp(steps, times, path[:, j]) for j in range(path.shape[1])], 1)

    def control(t: int, x: np.ndarray) -> np.ndarray:
        tau = kp * (plan[t] - d.qpos[dofs]) - kd * d.qvel[dofs]
        return np.clip(torques_to_action(env, tau), -3.0, 3.0)

    return control


def scripted_controller(env: Env, condition: int) -> Controller:
    """A controller that solves ``env.task`` in ``condition`` using the known geometry."""
    place = env.task_spec.placements[condition]

    def local(x: float, y: float = 0.0) -> np.ndarray:
        return anchor_to_world(place, np.array([x, y, 0.0]))

    script = SCRIPTS[env.task](env, condition, local)
    return script if callable(script) else phase_controller(env, script)


def _reach(env: Env, c: int, local: Callable) -> list[Phase]:
    return [(0.0, {"ee": env.marker("target", c)})]


# How far (m) the push aims the ee into the block's far side: at 3 cm arm4 pushed too slowly
# to arrive in conditions 3 and 6; at 5 cm arm3's ee slid off the block in condition 7.
PUSH_PRESS = 0.045


def _push(env: Env, c: int, local: Callable) -> list[Phase]:
    """Behind the block on the line to the goal, then press it goalward (push, blockpush)."""
    block, goal = env.marker("block", c), env.marker("goal", c)
    u = (goal - block) / np.linalg.norm(goal - block)
    site = env.data.site("block")

    def behind_block() -> np.ndarray:
        """A point on the block's side opposite the goal, pressed in by up to ``PUSH_PRESS``
        while the block is away from the goal: pushes it there and re-aims as it drifts
        sideways."""
        d = goal - site.xpos
        dist = np.linalg.norm(d)
        if dist < 0.02:  # there: back off along the original direction
            return site.xpos - 0.07 * u
        return site.xpos - (0.06 - min(dist, PUSH_PRESS)) * d / dist

    return [(0.0, {"ee": block - 0.12 * u}), (0.3, {"ee": block - 0.07 * u}),
            (0.4, {"ee": behind_block})]


PEG_DEPTHS = np.linspace(-0.04, 0.08, 7)  # peg tip along the slot axis, mouth at 0 (m)
PEG_EE_WEIGHT = 0.2  # how much the IK holds the peg's back end on the axis (the tip: 1)


def _peg(env: Env, c: int, local: Callable) -> Controller:
    """Slide the peg in along the slot's axis through IK poses, the tip held on the axis and
    the back end loosely (arm3 cannot hold the peg straight in front of the mouth: its elbow
    and wrist limits; the slot's clearance lets it enter tilted and straighten)."""
    q, path = np.array(env.robot_spec.home), []
    for s in PEG_DEPTHS:
        q = inverse_kinematics(env, {"peg_tip": (local(s), 1.0),
                                     "ee": (local(s - PEG_LENGTH), PEG_EE_WEIGHT)}, q)
        path.append(q)
    return joint_path_controller(env, np.linspace(0.3, 0.75, len(path)), np.array(path))


def _button(env: Env, c: int, local: Callable) -> list[Phase]:
    return [(0.0, {"ee": local(-0.08)}), (0.3, {"ee": local(0.03)}),
            (0.5, {"ee": local(0.06 + BUTTON_GOAL - 0.02 + 0.01)})]


PULL_SHORT = 0.07  # the drag aims the ee this far short of the goal: the ee and block overshoot


def _pull(env: Env, c: int, local: Callable) -> list[Phase]:
    """Around the block by the via point, onto its far face, then drag it inward."""
    return [(0.0, {"ee": env.marker("via", c)}), (0.35, {"ee": local(0.055, 0.0)}),
            (0.5, {"ee": local(PULL_GOAL + 0.045 + PULL_SHORT, 0.0)})]


SCRIPTS: dict[str, Callable[[Env, int, Callable], list[Phase] | Controller]] = {
    "reach": _reach, "push": _push, "peg": _peg, "button": _button, "pull": _pull,
    "blockpush": _push,
}
