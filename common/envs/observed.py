"""An environment whose state carries what a camera sees: ``x̃ = [x, φ(frame(x))]``.

The paper's image experiment (§5.4) gives the target's trajectory optimiser the robot's own
state plus the feature points of the frame rendered at each step: the policy acts on them, the
dynamics fit sees them as state, and the transfer cost ``½‖φ_t − f̄_t‖²`` on those coordinates
is exactly quadratic. :class:`ObservedEnv` wraps an :class:`~common.envs.env.Env` so, with any
``featurize(frames) -> features`` (the embedding's g on pixels); it knows nothing of how the
features are made, so the maths of the embedding stay out of the environments.

Each step renders one frame (``Env.render``, its own scratch ``MjData``, so the episode's
physics are untouched) and runs ``featurize`` on it; the costs and success tests are the
wrapped env's, which read the physical part of the state and the points (their Jacobians get
zero columns for the features: no task cost depends on them).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from common.costs import Cost
from common.envs.env import Controller, Env
from common.trajectory import Trajectory

Featurize = Callable[[np.ndarray], np.ndarray]
"""uint8 frames ``[B, H, W, 3]`` → features ``[B, k]``."""


class ObservedEnv:
    """``env`` with ``k`` features of the frame of each state appended to the state.

    Attributes match :class:`~common.envs.env.Env`'s where the optimiser, the views and the
    costs read them; ``feature_slice`` indexes the features in ``x̃``, ``size`` is the frames'
    ``(height, width)`` and ``camera`` the camera rendering them.
    """

    def __init__(self, env: Env, featurize: Featurize, feature_dim: int,
                 size: tuple[int, int], camera: str) -> None:
        if feature_dim < 1:
            raise ValueError(f"feature_dim must be >= 1, got {feature_dim}")
        self.env, self.featurize, self.size, self.camera = env, featurize, size, camera
        self.dX = env.dX + feature_dim
        self.feature_slice = slice(env.dX, self.dX)
        for name in ("T", "dU", "dt", "train_conditions", "test_conditions", "agent_slice",
                     "env_slice", "position_slice", "velocity_slice", "joint_index",
                     "point_names", "robot_spec", "task_spec", "robot", "task", "n_conditions",
                     "config", "model", "data"):
            setattr(self, name, getattr(env, name))

    @property
    def feature_dim(self) -> int:
        return self.dX - self.env.dX

    @property
    def condition(self) -> int:
        return self.env.condition

    def frame(self) -> np.ndarray:
        """``[H, W, 3]`` uint8 frame of the wrapped env's current state."""
        height, width = self.size
        return self.env.render(width, height, self.camera)

    def features(self, frames: np.ndarray) -> np.ndarray:
        """Features ``[B, k]`` of uint8 frames ``[B, H, W, 3]`` (float64, checked)."""
        phi = np.asarray(self.featurize(frames), dtype=np.float64)
        if phi.shape != (len(frames), self.feature_dim):
            raise ValueError(f"featurize gave shape {phi.shape}, expected "
                             f"{(len(frames), self.feature_dim)}")
        return phi

    def observe(self, x: np.ndarray) -> np.ndarray:
        """``x̃ = [x, φ]`` of the wrapped env's current state ``x``."""
        return np.concatenate([x, self.features(self.frame()[None])[0]])

    def reset(self, condition: int, seed: int = 0) -> np.ndarray:
        return self.observe(self.env.reset(condition, seed))

    def x0(self, condition: int) -> np.ndarray:
        """The noise-free initial state of ``condition``, its frame's features appended."""
        x0 = self.env.x0(condition)
        self.env.reset(condition)
        self.env.set_state(x0)
        return self.observe(x0)

    initial_state = x0

    def set_state(self, x: np.ndarray) -> None:
        """Put the simulator in the physical part of ``x`` (the features follow from it)."""
        self.env.set_state(np.asarray(x, dtype=float)[: self.env.dX])

    def state(self) -> np.ndarray:
        return self.observe(self.env.state())

    def step(self, u: np.ndarray) -> np.ndarray:
        return self.observe(self.env.step(u))

    def render(self, width: int = 64, height: int = 64, camera: str = "top") -> np.ndarray:
        return self.env.render(width, height, camera)

    def pd_indices(self) -> tuple[np.ndarray, np.ndarray]:
        """The actuated positions and velocities (the wrapped env's ``[q, q̇]`` layout)."""
        dU = self.env.dU
        return np.arange(dU), dU + np.arange(dU)

    def rollout(self, condition: int, controller: Controller, seed: int = 0) -> Trajectory:
        """``T`` steps of ``controller(t, x̃) -> u`` from ``reset(condition, seed)``: a frame
        rendered and featurised at every step, before the action is chosen."""
        phis = np.empty((self.T, self.feature_dim))

        def act(t: int, x: np.ndarray) -> np.ndarray:
            phis[t] = self.features(self.frame()[None])[0]
            return controller(t, np.concatenate([x, phis[t]]))

        return self.observed(self.env.rollout(condition, act, seed), phis)

    def rollout_linear(self, condition: int, K: np.ndarray, k: np.ndarray, offsets: np.ndarray,
                       seed: int = 0) -> Trajectory:
        """:meth:`rollout` under ``u_t = K_t x̃_t + k_t + offsets_t`` (the sampler's path)."""
        K, k, offsets = (np.asarray(a, dtype=float) for a in (K, k, offsets))
        if K.shape != (self.T, self.dU, self.dX):
            raise ValueError(f"K must have shape {(self.T, self.dU, self.dX)}, got {K.shape}")
        return self.rollout(condition, lambda t, x: K[t] @ x + k[t] + offsets[t], seed)

    def observed(self, traj: Trajectory, phis: np.ndarray) -> Trajectory:
        """The wrapped env's episode ``traj`` with the features ``phis [T, k]`` of its steps
        appended to its states (and zero columns to its points' Jacobians)."""
        pad = np.zeros((*traj.point_jac.shape[:3], self.feature_dim))
        return Trajectory(np.concatenate([traj.X, phis], axis=1), traj.U, traj.points,
                          np.concatenate([traj.point_jac, pad], axis=3), traj.point_names,
                          traj.condition, traj.seed)

    def cost(self, kind: str, condition: int) -> Cost:
        """The wrapped task's ``"shaped"`` or ``"sparse"`` cost (it reads ``x̃``'s physical
        part and the points, so it expands in ``x̃`` as it is)."""
        return self.env.cost(kind, condition)

    def success(self, traj: Trajectory) -> bool:
        return self.env.success(traj)
