"""One robot doing one task: reset, step, points with Jacobians, fast rollouts, costs, success.

Usage::

    env = make_env("arm3", "button")
    traj = env.rollout(env.test_conditions[0], lambda t, x: np.zeros(env.dU), seed=0)
    expansion = env.cost("shaped", traj.condition).expand(traj)
    env.success(traj)

State ``x = [s_r, s_env]``: ``s_r`` the agent part (``[q, qdot]`` for torque arms,
``[ten_length, ten_velocity]`` for tendon3; ``position_slice``/``velocity_slice`` index its two
halves), ``s_env`` the task's object joints ``[q_obj, qdot_obj]`` (empty for reach and peg).
An action is held for ``substeps`` physics steps of ``dt / substeps`` seconds.

Invariant: ``self.data`` always holds the position and velocity stages of the current state
(:func:`mujoco.mj_step1` has run), so reading ``x``, points and Jacobians costs no extra physics.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from common.costs import Cost
from common.envs import objectives
from common.envs.model import ANCHOR, anchor_pose, build_model, joint_dofs, place_task
from common.envs.points import PointRecorder
from common.envs.render import WORKSPACE_CAMERA, Camera
from common.envs.robots import ROBOTS, RobotSpec
from common.envs.state import JointState, TendonState
from common.envs.tasks import PAIRS, TASKS, TEST_CONDITIONS, TRAIN_CONDITIONS, TaskSpec
from common.trajectory import Trajectory

Controller = Callable[[int, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class EnvConfig:
    """What makes an environment.

    Attributes:
        robot: a name in ``ROBOTS``.
        task: a name in ``TASKS``.
        T: steps per episode.
        dt: seconds per step (an action is held that long).
        substeps: physics steps per step (timestep = dt / substeps).
        x0_noise: std of the Gaussian noise (rad) added to the home joint angles at reset,
            drawn from the episode's seed.
    """

    robot: str
    task: str
    T: int = 100
    dt: float = 0.05
    substeps: int = 5
    x0_noise: float = 0.01

    def __post_init__(self) -> None:
        _check_choice("robot", self.robot, ROBOTS)
        _check_choice("task", self.task, TASKS)
        if (self.robot, self.task) not in PAIRS:
            raise ValueError(f"unsupported pair ({self.robot!r}, {self.task!r}); "
                             f"valid pairs: {list(PAIRS)}")
        if self.T < 1 or self.substeps < 1 or self.dt <= 0 or self.x0_noise < 0:
            raise ValueError(f"need T >= 1, substeps >= 1, dt > 0, x0_noise >= 0: {self}")


def _check_choice(what: str, name: str, choices: dict) -> None:
    if name not in choices:
        raise ValueError(f"unknown {what} {name!r}; choose one of {sorted(choices)}")


class Env:
    """A MuJoCo robot × task environment with the interface the trajectory optimiser uses."""

    def __init__(self, config: EnvConfig) -> None:
        self.config = config
        self.robot_spec: RobotSpec = ROBOTS[config.robot]
        self.task_spec: TaskSpec = TASKS[config.task]
        self.model = build_model(self.robot_spec, self.task_spec, config.dt / config.substeps)
        self.data = mujoco.MjData(self.model)
        self._init_layout()
        self._markers = tuple(self._marker_positions(c) for c in range(self.n_conditions))
        anchor = self.model.body(ANCHOR)  # reset writes each condition's pose into these views
        self._anchor = (anchor.pos, anchor.quat)
        self._poses = tuple(anchor_pose(p) for p in self.task_spec.placements)
        self._camera = Camera(self.model)
        self._state_scratch = mujoco.MjData(self.model)  # render_states' stored states
        self.reset(0)

    # -- layout -------------------------------------------------------------------------------

    def _init_layout(self) -> None:
        m, robot, task = self.model, self.robot_spec, self.task_spec
        rq, rd = joint_dofs(m, robot.joints)
        oq, od = joint_dofs(m, task.object_joints)
        na, no = len(rq), len(oq)
        if m.nq != m.nv or not np.array_equal(np.r_[rq, oq], np.arange(na + no)) \
                or not np.array_equal(np.r_[rd, od], np.arange(m.nv)):
            raise ValueError("expected 1-dof joints, the robot's first, then the objects'")
        self.agent = TendonState(m, rq, rd) if robot.actuation == "tendon" else JointState(na)
        self._robot_qadr, self._robot_dadr = slice(0, na), slice(0, na)
        self._obj_qadr, self._obj_dadr = slice(na, na + no), slice(na, na + no)
        self._obj_pos_end = 2 * na + no
        self.agent_slice = slice(0, 2 * na)
        self.env_slice = slice(2 * na, 2 * na + 2 * no)
        self.position_slice = slice(0, na)
        self.velocity_slice = slice(na, 2 * na)
        self.dX, self.dU = 2 * na + 2 * no, m.nu
        self.joint_index = {j: 2 * na + i for i, j in enumerate(task.object_joints)}
        self.point_names = task.points
        self._point_ids = np.array([m.site(n).id for n in task.points], dtype=int)
        self._sense_current = self._sensor(self.data)
        self._ctrl = self.data.ctrl
        self._step_points = self._recorder(1)
        self._rollout_points = self._recorder(self.config.T)

    def _recorder(self, T: int) -> PointRecorder:
        return PointRecorder(self.model, self.data, self._point_ids, self.agent, T)

    def _sensor(self, data: mujoco.MjData) -> Callable[[np.ndarray], None]:
        """A function writing the state ``x`` of ``data`` into its argument ``[dX]``: its
        source views are bound once, so a call is a few slice copies."""
        sources = (*self.agent.sources(data), data.qpos[self._obj_qadr],
                   data.qvel[self._obj_dadr])
        sources = tuple(v for v in sources if v.size)
        ends = np.cumsum([v.size for v in sources]).tolist()
        pairs = tuple((slice(end - v.size, end), v) for end, v in zip(ends, sources, strict=True))

        def sense(out: np.ndarray) -> None:
            for dest, src in pairs:
                out[dest] = src

        return sense

    def _marker_positions(self, condition: int) -> dict[str, np.ndarray]:
        """World positions of every site at condition ``condition``'s placement, at x0."""
        place_task(self.model, self.task_spec.placements[condition])
        scratch = mujoco.MjData(self.model)
        self._load_home(scratch, None)
        mujoco.mj_kinematics(self.model, scratch)
        names = (self.model.site(i).name for i in range(self.model.nsite))
        return {n: scratch.site(n).xpos.copy() for n in names}

    @property
    def robot(self) -> str:
        return self.config.robot

    @property
    def task(self) -> str:
        return self.config.task

    @property
    def T(self) -> int:
        return self.config.T

    @property
    def dt(self) -> float:
        return self.config.dt

    @property
    def n_conditions(self) -> int:
        return len(self.task_spec.placements)

    @property
    def train_conditions(self) -> tuple[int, ...]:
        return TRAIN_CONDITIONS

    @property
    def test_conditions(self) -> tuple[int, ...]:
        return TEST_CONDITIONS

    @property
    def condition(self) -> int:
        """The condition of the current episode."""
        return self._condition

    # -- episode ------------------------------------------------------------------------------

    def _load_home(self, data: mujoco.MjData, rng: np.random.Generator | None) -> None:
        """Reset ``data`` to the home pose (plus noise from ``rng``), everything at rest."""
        mujoco.mj_resetData(self.model, data)
        q = np.array(self.robot_spec.home)
        if rng is not None and self.config.x0_noise > 0:
            q = q + rng.normal(0.0, self.config.x0_noise, q.shape)
        data.qpos[self._robot_qadr] = q
        mujoco.mj_step1(self.model, data)

    def _check_condition(self, condition: int) -> int:
        if not 0 <= int(condition) < self.n_conditions or int(condition) != condition:
            raise ValueError(f"condition must be an int in [0, {self.n_conditions}), "
                             f"got {condition!r}")
        return int(condition)

    def reset(self, condition: int, seed: int = 0) -> np.ndarray:
        """Start an episode of ``condition``; the initial state depends only on
        ``(condition, seed)``. Returns ``x0``."""
        self._condition = self._check_condition(condition)
        pos, quat = self._poses[self._condition]  # place_task, its arrays computed once
        self._anchor[0][:], self._anchor[1][:] = pos, quat
        self._load_home(self.data, np.random.default_rng([int(seed), self._condition]))
        return self.state()

    def x0(self, condition: int) -> np.ndarray:
        """The noise-free initial state of ``condition`` (the same home pose in all)."""
        self._check_condition(condition)
        scratch = mujoco.MjData(self.model)
        self._load_home(scratch, None)
        x = np.empty(self.dX)
        self._sensor(scratch)(x)
        return x

    initial_state = x0

    def state(self) -> np.ndarray:
        """The current state ``x`` (a fresh array)."""
        x = np.empty(self.dX)
        self._sense_current(x)
        return x

    def set_state(self, x: np.ndarray) -> None:
        """Put the simulator in state ``x`` (for tendon3 this solves for the joint angles)."""
        self._write_state(self.data, self._checked(x, self.dX, "state"))
        mujoco.mj_step1(self.model, self.data)

    def _write_state(self, data: mujoco.MjData, x: np.ndarray) -> None:
        """Write ``x`` into ``data``'s qpos and qvel (tendon3: Newton from ``data``'s joint
        angles); nothing derived is computed."""
        data.qpos[self._obj_qadr] = x[self.env_slice.start : self._obj_pos_end]
        data.qvel[self._obj_dadr] = x[self._obj_pos_end :]
        self.agent.write(self.model, data, x[self.agent_slice])

    @staticmethod
    def _checked(v: np.ndarray, n: int, what: str) -> np.ndarray:
        """``v`` as a float array of shape ``(n,)``; ValueError if not that, or not finite."""
        if type(v) is not np.ndarray or v.dtype != np.float64:
            v = np.asarray(v, dtype=float)
        if v.shape != (n,):
            raise ValueError(f"{what} must have shape ({n},), got {v.shape}")
        if not math.isfinite(v @ v) and not np.isfinite(v).all():  # v @ v: fast path
            raise ValueError(f"{what} must be finite, got {v}")
        return v

    def _advance(self, u: np.ndarray) -> None:
        """Apply ``u`` for ``substeps`` physics steps; restores the invariant."""
        m, d = self.model, self.data
        self._ctrl[:] = u
        mujoco.mj_step2(m, d)
        if self.config.substeps > 1:
            mujoco.mj_step(m, d, nstep=self.config.substeps - 1)
        mujoco.mj_step1(m, d)

    def step(self, u: np.ndarray) -> np.ndarray:
        """Apply action ``u`` ``[dU]`` for one step; returns the next state. A wrong shape or a
        non-finite value raises ValueError before anything changes."""
        self._advance(self._checked(u, self.dU, "action"))
        return self.state()

    # -- points -------------------------------------------------------------------------------

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions ``[P, 3]`` of ``point_names`` and their Jacobians w.r.t. x ``[P, 3, dX]``."""
        self._step_points.record(0)
        pos, jac = self._step_points.assemble(self.dX)
        return pos[0], jac[0]

    def marker(self, name: str, condition: int) -> np.ndarray:
        """World position of the task site ``name`` (a target, goal, slot...) in ``condition``."""
        return self._markers[self._check_condition(condition)][name].copy()

    # -- episodes, costs ------------------------------------------------------------------------

    def rollout(self, condition: int, controller: Controller, seed: int = 0) -> Trajectory:
        """Run ``T`` steps of ``controller(t, x) -> u`` from ``reset(condition, seed)``.

        The loop only copies: the state and the point records go into preallocated buffers
        (:class:`PointRecorder`), whose Jacobians are assembled for all steps at the end."""
        T, dU = self.T, self.dU
        X, U = np.empty((T, self.dX)), np.empty((T, dU))
        self.reset(condition, seed)
        sense, record, checked, advance = (self._sense_current, self._rollout_points.record,
                                           self._checked, self._advance)
        for t in range(T):
            x = X[t]
            sense(x)
            record(t)
            u = U[t] = checked(controller(t, x.copy()), dU, "action")
            advance(u)
        pts, jac = self._rollout_points.assemble(self.dX)
        return Trajectory(X, U, pts, jac, self.point_names, self._condition, int(seed))

    def rollout_linear(self, condition: int, K: np.ndarray, k: np.ndarray, offsets: np.ndarray,
                       seed: int = 0) -> Trajectory:
        """:meth:`rollout` under ``u_t = (K_t x_t + k_t) + offsets_t``, the sampler's fast path.

        ``K [T, dU, dX]``, ``k`` and ``offsets [T, dU]`` (a linear-Gaussian policy's gains,
        offsets and noise terms ``chol_t·ε_t``). The same floating-point operations in the same
        order as :meth:`rollout` with the controller ``K[t] @ x + k[t] + offsets[t]``, so the
        episode is bit-identical to it; the loop has no closure, no copy and no per-step check:
        the actions' finiteness is checked once at the end (ValueError naming the first bad
        step), and a non-finite ``K``, ``k`` or ``offsets`` is refused before anything runs."""
        T, dU, dX = self.T, self.dU, self.dX
        K, k, offsets = _linear_terms(K, k, offsets, T, dU, dX)
        X, U = np.empty((T, dX)), np.empty((T, dU))
        self.reset(condition, seed)
        m, d = self.model, self.data
        sense, record = self._sense_current, self._rollout_points.record
        ctrl, step1, step2, step = self._ctrl, mujoco.mj_step1, mujoco.mj_step2, mujoco.mj_step
        more = self.config.substeps - 1
        for t in range(T):
            x = X[t]
            sense(x)
            record(t)
            K[t].dot(x, ctrl)  # the action straight into ctrl (the gemv of K[t] @ x, cheaper)
            ctrl += k[t]
            ctrl += offsets[t]
            step2(m, d)
            if more:
                step(m, d, more)
            step1(m, d)
        # the actions again, all steps at once: a stacked product is one gemv per step, as above
        np.add(np.matmul(K, X[:, :, None], out=U[:, :, None])[:, :, 0], k, out=U)
        U += offsets
        if not math.isfinite(U.sum()) and not np.isfinite(U).all():
            bad = int(np.argmax(~np.isfinite(U).all(axis=1)))
            raise ValueError(f"action must be finite, got {U[bad]} at step {bad}")
        pts, jac = self._rollout_points.assemble(dX)
        return Trajectory(X, U, pts, jac, self.point_names, self._condition, int(seed))

    def cost(self, kind: str, condition: int, *,
             action_weight: float = objectives.ACTION_WEIGHT) -> Cost:
        """The ``"shaped"`` or ``"sparse"`` cost of ``condition`` (proxy tasks: both the same)."""
        terms = self.task_spec.terms(kind)
        markers = self._markers[self._check_condition(condition)]
        return objectives.build_cost(terms, markers, self.joint_index, action_weight)

    def success(self, traj: Trajectory) -> bool:
        """Whether the episode ended within the task's tolerance of its goal."""
        markers = self._markers[self._check_condition(traj.condition)]
        return objectives.succeeded(self.task_spec.success, traj, markers, self.joint_index)

    def render(self, width: int = 64, height: int = 64, camera: str = "top") -> np.ndarray:
        """``[height, width, 3]`` uint8 image of the current state (offscreen)."""
        return self._camera.render(self.data.qpos, self.data.qvel, width, height, camera)

    def render_states(self, X: np.ndarray, condition: int, width: int = 64, height: int = 64,
                      camera: str = WORKSPACE_CAMERA) -> np.ndarray:
        """``[N, height, width, 3]`` uint8 images of stored states ``X`` ``[N, dX]`` of
        ``condition`` (a trajectory's ``X`` and ``condition``), so that cached episodes can be
        rendered later: the same pixels as :meth:`render` live in those states.

        The condition places the task's objects (the anchor is part of the model, not of
        ``x``): it is set for the call and put back, and the states go through a scratch
        ``MjData``, so the current episode is untouched. tendon3's joint angles are solved
        from each state's tendon lengths, starting from the home pose every time (the same
        frame for the same state, whatever was rendered before)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.dX:
            raise ValueError(f"states must have shape (N, {self.dX}), got {X.shape}")
        if not np.isfinite(X).all():
            raise ValueError("states must be finite")
        condition = self._check_condition(condition)
        scratch = self._state_scratch
        frames = np.empty((len(X), height, width, 3), dtype=np.uint8)
        pos, quat = self._anchor
        kept = pos.copy(), quat.copy()
        pos[:], quat[:] = self._poses[condition]
        try:
            for x, frame in zip(X, frames, strict=True):
                scratch.qpos[self._robot_qadr] = self.robot_spec.home
                self._write_state(scratch, x)
                self._camera.render(scratch.qpos, scratch.qvel, width, height, camera, out=frame)
        finally:
            pos[:], quat[:] = kept
        return frames


def _linear_terms(K: np.ndarray, k: np.ndarray, offsets: np.ndarray, T: int, dU: int,
                  dX: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``K, k, offsets`` as float arrays of shapes ``[T, dU, dX]``, ``[T, dU]``, ``[T, dU]``;
    ValueError if not those shapes or not finite."""
    out = []
    for name, v, shape in (("K", K, (T, dU, dX)), ("k", k, (T, dU)), ("offsets", offsets, (T, dU))):
        v = np.asarray(v, dtype=float)
        if v.shape != shape:
            raise ValueError(f"{name} must have shape {shape}, got {v.shape}")
        if not np.isfinite(v).all():
            raise ValueError(f"{name} must be finite")
        out.append(v)
    return out[0], out[1], out[2]


def make_env(robot: str, task: str, *, T: int = 100, dt: float = 0.05, substeps: int = 5,
             x0_noise: float = 0.01) -> Env:
    """The environment of ``robot`` doing ``task`` (see :data:`PAIRS` for valid pairs)."""
    return Env(EnvConfig(robot, task, T, dt, substeps, x0_noise))
