"""The environment interface the optimiser needs, and seeded sampling of a policy on it.

Every episode's noise comes from its own generator seeded by (seed, iteration, condition,
sample), so any episode can be replayed alone and the samples do not depend on the order in
which conditions are run.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from common.costs import Cost
from common.trajectory import Trajectory
from common.trajopt.policy import LinearGaussianPolicy, sample_noise


class Env(Protocol):
    """What :mod:`common.trajopt` uses of a task environment (``common.envs`` implements it).

    Attributes:
        T, dX, dU, dt: horizon, state and action sizes, seconds per step.
        train_conditions, test_conditions: condition indices of the two splits.
    """

    T: int
    dX: int
    dU: int
    dt: float
    train_conditions: tuple[int, ...]
    test_conditions: tuple[int, ...]

    def reset(self, condition: int, seed: int = 0) -> np.ndarray:
        """Reset to ``condition`` and return the initial state."""
        ...

    def x0(self, condition: int) -> np.ndarray:
        """The nominal initial state of ``condition``."""
        ...

    def rollout(self, condition: int, controller: Callable[[int, np.ndarray], np.ndarray],
                seed: int = 0) -> Trajectory:
        """One episode of ``condition`` under ``controller(t, x) -> u``. An env may also offer
        ``rollout_linear(condition, K, k, offsets, seed)``, the same episode under
        ``u_t = (K_t x_t + k_t) + offsets_t`` without a Python controller (``common.envs`` does):
        :func:`sample_condition` then uses it."""
        ...

    def cost(self, kind: str, condition: int) -> Cost:
        """The task's ``"shaped"`` or ``"sparse"`` cost for ``condition``."""
        ...

    def success(self, traj: Trajectory) -> bool:
        """Whether the episode achieved the task."""
        ...


class NonFiniteSampleError(ValueError):
    """A sample holds NaN or inf states or actions (a simulator blow-up, a bad controller)."""


def episode_seed(seed: int, iteration: int, condition: int, sample: int) -> int:
    """A 63-bit seed unique to one episode, derived with numpy's ``SeedSequence``."""
    ss = np.random.SeedSequence([seed, iteration, condition, sample])
    return int(ss.generate_state(2, np.uint32).astype(np.uint64) @ np.array([1, 2**31], np.uint64))


def sample_condition(
    env: Env,
    policy: LinearGaussianPolicy,
    condition: int,
    num_samples: int,
    seed: int,
    iteration: int,
    smooth_sigma: float = 0.0,
) -> list[Trajectory]:
    """``num_samples`` noisy episodes of ``policy`` in ``condition``, each refused if not finite."""
    fast = getattr(env, "rollout_linear", None)
    trajs = []
    for n in range(num_samples):
        s = episode_seed(seed, iteration, condition, n)
        noise = sample_noise(np.random.default_rng(s), env.T, env.dU, smooth_sigma)
        if fast is not None:  # the same episode as the controller below, bit for bit
            trajs.append(fast(condition, policy.K, policy.k, policy.noise_terms(noise), seed=s))
            continue

        def controller(t: int, x: np.ndarray, noise: np.ndarray = noise) -> np.ndarray:
            return policy.act(t, x, noise[t])

        trajs.append(env.rollout(condition, controller, seed=s))
    check_finite(trajs)
    return trajs


def check_finite(trajs: Sequence[Trajectory]) -> None:
    """Raise :class:`NonFiniteSampleError` naming the first sample and step with NaN/inf."""
    for n, tr in enumerate(trajs):
        for name, arr in (("X", tr.X), ("U", tr.U)):
            bad = ~np.all(np.isfinite(arr), axis=1)
            if np.any(bad):
                t = int(np.argmax(bad))
                raise NonFiniteSampleError(
                    f"sample {n} of condition {tr.condition} (seed {tr.seed}) has NaN/inf in "
                    f"{name} at step {t}: refusing it (simulator blow-up or bad controller?)")
