"""An observed environment's state is the robot's and the task's state with the features of
each step's frame appended: the frames are those of the states, the physics are the wrapped
env's, and costs and success read the physical part."""

from __future__ import annotations

import numpy as np
import pytest

from common.envs import make_env
from common.envs.observed import ObservedEnv

SIZE = (12, 16)   # (height, width): tiny frames, quick


def _mean_colour(frames: np.ndarray) -> np.ndarray:
    """A featurizer that is easy to check: the frames' mean red, green and blue."""
    return frames.reshape(len(frames), -1, 3).mean(axis=1)


@pytest.fixture(scope="module")
def pair():
    env = make_env("arm4", "push", T=12)
    return env, ObservedEnv(make_env("arm4", "push", T=12), _mean_colour, 3, SIZE, "top")


def test_layout(pair):
    env, obs = pair
    assert obs.dX == env.dX + 3 and obs.feature_slice == slice(env.dX, env.dX + 3)
    assert (obs.dU, obs.T, obs.agent_slice) == (env.dU, env.T, env.agent_slice)
    x0 = obs.x0(4)
    np.testing.assert_array_equal(x0[: env.dX], env.x0(4))
    assert x0.shape == (obs.dX,) and np.all(x0[env.dX:] > 0)


def test_rollout_keeps_the_physics_and_observes_each_state(pair):
    env, obs = pair
    rng = np.random.default_rng(0)
    K = np.zeros((obs.T, obs.dU, obs.dX))
    k, offsets = rng.normal(0, 1, (obs.T, obs.dU)), rng.normal(0, 0.3, (obs.T, obs.dU))
    seen = obs.rollout_linear(5, K, k, offsets, seed=3)
    plain = env.rollout_linear(5, K[:, :, : env.dX], k, offsets, seed=3)
    np.testing.assert_allclose(seen.X[:, : env.dX], plain.X, rtol=0, atol=1e-12)
    assert seen.point_jac.shape == (*plain.point_jac.shape[:3], obs.dX)
    np.testing.assert_array_equal(seen.point_jac[..., env.dX:], 0.0)
    env.reset(5)
    for t in (0, 6, 11):   # the features are those of the frame of that step's state
        env.set_state(plain.X[t])
        frame = env.render(SIZE[1], SIZE[0], "top")
        np.testing.assert_allclose(seen.X[t, env.dX:], _mean_colour(frame[None])[0])
    assert obs.success(seen) == env.success(plain)
    a, b = obs.cost("sparse", 5).expand(seen), env.cost("sparse", 5).expand(plain)
    np.testing.assert_allclose(a.l, b.l)
    assert a.lxx.shape == (obs.T, obs.dX, obs.dX)


def test_features_act_on_the_policy(pair):
    """A gain on the features changes the actions: the policy sees them."""
    _, obs = pair
    K = np.zeros((obs.T, obs.dU, obs.dX))
    zeros = np.zeros((obs.T, obs.dU))
    K[:, 0, obs.feature_slice] = 0.01
    moved = obs.rollout_linear(4, K, zeros, zeros)
    assert np.abs(moved.U[:, 0]).min() > 0


def test_refuses_a_featurizer_of_the_wrong_size():
    obs = ObservedEnv(make_env("arm4", "push", T=4), _mean_colour, 5, SIZE, "top")
    with pytest.raises(ValueError, match="featurize gave shape"):
        obs.reset(4)
