"""Env episode throughput against raw ``mujoco.rollout`` (one thread) on the same model, in the
same run, alternating, best of ``--repeats`` each. Prints physics steps per second and the ratio
for each robot (arm3, arm4: button; tendon3: pull), for both ways an env runs a linear-Gaussian
policy's noisy episode (points and their Jacobians recorded):

- ``rollout_linear``: the path the optimiser's sampler uses (``u = (K x + k) + chol·noise``, the
  open-loop part precomputed, no Python controller);
- ``rollout``: the generic path, a Python controller ``policy.act(t, x, noise[t])`` per step.

The raw rollout replays the very episodes the env ran: the same initial states and the actions
the controller chose, held for the substeps. Both then do the same physics (the same contacts),
so the ratio measures the env's own overhead: stepping, state, points, Jacobians, controller.
Times are this process's CPU seconds (``--wall``: wall-clock), so that other processes on a
shared machine slow neither side.

    .venv/bin/python benchmarks/env_throughput.py [--episodes 40 --repeats 5]
"""

from __future__ import annotations

import argparse
import time

import mujoco
import mujoco.rollout
import numpy as np

from common.envs import Env, make_env
from common.trajopt.policy import LinearGaussianPolicy, sample_noise

CLOCK = [time.process_time]  # CPU seconds of this process: robust to other processes' load

PAIRS = (("arm3", "button"), ("arm4", "button"), ("tendon3", "pull"))
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def policy_for(env: Env) -> LinearGaussianPolicy:
    """A fixed random linear-Gaussian policy of the env's sizes (small gains, unit noise)."""
    rng = np.random.default_rng(0)
    T, dU, dX = env.T, env.dU, env.dX
    return LinearGaussianPolicy.from_covariance(0.1 * rng.normal(size=(T, dU, dX)),
                                                0.1 * rng.normal(size=(T, dU)),
                                                np.tile(0.1 * np.eye(dU), (T, 1, 1)))


def env_run(env: Env, episodes: int, fast: bool) -> tuple[float, list[np.ndarray]]:
    """Seconds for ``episodes`` noisy episodes of :func:`policy_for` (cycling through the
    conditions, noise drawn beforehand), through ``rollout_linear`` if ``fast`` else through
    ``rollout``; and each episode's actions."""
    pol = policy_for(env)
    noise = [sample_noise(np.random.default_rng(i), env.T, env.dU) for i in range(episodes)]
    start = CLOCK[0]()
    if fast:
        trajs = [env.rollout_linear(i % env.n_conditions, pol.K, pol.k,
                                    pol.noise_terms(noise[i]), seed=i) for i in range(episodes)]
    else:
        trajs = [env.rollout(i % env.n_conditions,
                             lambda t, x, z=noise[i]: pol.act(t, x, z[t]), seed=i)
                 for i in range(episodes)]
    return CLOCK[0]() - start, [tr.U for tr in trajs]


def raw_run(env: Env, actions: list[np.ndarray]) -> float:
    """Seconds for ``mujoco.rollout`` to replay the episodes whose actions are ``actions``,
    one call per condition (each condition moves the task in the model)."""
    data, sub, seconds = mujoco.MjData(env.model), env.config.substeps, 0.0
    for c in range(env.n_conditions):
        ids = range(c, len(actions), env.n_conditions)
        states = []
        for i in ids:
            env.reset(c, seed=i)
            states.append(np.empty(mujoco.mj_stateSize(env.model, FULL)))
            mujoco.mj_getState(env.model, env.data, states[-1], FULL)
        control = np.stack([np.repeat(actions[i], sub, axis=0) for i in ids])
        start = CLOCK[0]()
        mujoco.rollout.rollout(env.model, data, np.stack(states), control)
        seconds += CLOCK[0]() - start
    return seconds


def measure(robot: str, task: str, episodes: int, repeats: int
            ) -> tuple[float, float, float, int]:
    """Best physics steps/s of ``rollout_linear``, ``rollout`` and the raw replay (runs
    alternating), and the substeps per env step."""
    env = make_env(robot, task)
    steps = episodes * env.T * env.config.substeps
    env_run(env, 2, True)  # warm up
    env_run(env, 2, False)
    best = {"fast": 0.0, "generic": 0.0, "raw": 0.0}
    for _ in range(repeats):  # alternate, so that load from other processes hits all three
        seconds, actions = env_run(env, episodes, True)
        best["fast"] = max(best["fast"], steps / seconds)
        best["raw"] = max(best["raw"], steps / raw_run(env, actions))
        seconds, _ = env_run(env, episodes, False)
        best["generic"] = max(best["generic"], steps / seconds)
    return best["fast"], best["generic"], best["raw"], env.config.substeps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--repeats", type=int, default=5, help="alternating runs; best of each")
    p.add_argument("--wall", action="store_true", help="time wall-clock seconds, not CPU")
    a = p.parse_args()
    if a.wall:
        CLOCK[0] = time.perf_counter
    for robot, task in PAIRS:
        fast, generic, raw, sub = measure(robot, task, a.episodes, a.repeats)
        print(f"{robot:8s} x {task:6s}: mujoco.rollout {raw:9,.0f} physics steps/s; "
              f"rollout_linear {fast:9,.0f} ({fast / sub:7,.0f} env steps/s) {fast / raw:4.0%}; "
              f"rollout {generic:9,.0f} {generic / raw:4.0%}")


if __name__ == "__main__":
    main()
