"""The sampler's fast path, ``Env.rollout_linear``, runs the very episode that ``Env.rollout``
runs with ``policy.act`` as controller, bit for bit (states, actions, points, Jacobians), on
every robot × task; the recorded Jacobians equal ``mj_jacSite``'s bit for bit; bad input is
refused before anything runs, a non-finite action after the episode."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from common.envs import PAIRS, make_env
from common.envs.points import PointRecorder
from common.trajopt.policy import LinearGaussianPolicy, init_pd, sample_noise
from common.trajopt.sampling import NonFiniteSampleError, check_finite, sample_condition

FIELDS = ("X", "U", "points", "point_jac")


@pytest.fixture(scope="module", params=PAIRS, ids=lambda p: f"{p[0]}-{p[1]}")
def env(request):
    return make_env(*request.param, T=30)


def _policy(env, seed: int) -> LinearGaussianPolicy:
    """A PD policy toward x0 with random extra gains: the arm moves, the episode stays finite."""
    pd = init_pd(env.x0(0), env.T, np.arange(env.dU), env.dU + np.arange(env.dU), init_var=0.5)
    rng = np.random.default_rng(seed)
    return LinearGaussianPolicy.from_covariance(pd.K + rng.normal(0, 0.3, pd.K.shape),
                                                pd.k + rng.normal(0, 0.3, pd.k.shape),
                                                pd.pol_covar)


def _same_bits(a, b) -> None:
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.dtype == y.dtype and x.shape == y.shape, f
        assert x.tobytes() == y.tobytes(), f"{f} differs"
    assert (a.condition, a.seed, a.point_names) == (b.condition, b.seed, b.point_names)


@pytest.mark.parametrize("seed", [0, 7])
def test_fast_path_is_the_controller_path_bit_for_bit(env, seed):
    pol = _policy(env, seed)
    noise = sample_noise(np.random.default_rng(seed), env.T, env.dU, smooth_sigma=2.0)
    cond = seed % env.n_conditions
    fast = env.rollout_linear(cond, pol.K, pol.k, pol.noise_terms(noise), seed=seed)
    slow = env.rollout(cond, lambda t, x: pol.act(t, x, noise[t]), seed=seed)
    _same_bits(fast, slow)
    assert np.ptp(fast.X[:, env.position_slice], axis=0).min() > 1e-4  # the arm moved


def test_recorded_jacobians_are_mj_jacsite_bit_for_bit(env):
    m, d = env.model, env.data
    rng = np.random.default_rng(1)
    for _ in range(3):
        env.reset(int(rng.integers(env.n_conditions)), seed=int(rng.integers(100)))
        d.qpos[:] += rng.normal(0, 0.4, m.nq)
        mujoco.mj_step1(m, d)
        rec = env._step_points
        rec.record(0)
        ours = rec.joint_jacobians(1)[0]
        for p, sid in enumerate(env._point_ids):
            ref = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, ref, None, int(sid))
            assert ours[p].tobytes() == ref.tobytes()


def test_one_window_copy_per_step_records_what_array_copies_do(env):
    rec = env._rollout_points
    assert rec._window is not None  # every shipped model takes the one-copy path
    plain = PointRecorder(env.model, env.data, env._point_ids, env.agent, env.T, window=False)
    env.reset(1, seed=4)
    for t in range(env.T):
        rec.record(t)
        plain.record(t)
        env.step(np.full(env.dU, 0.5 * np.sin(t)))
    for a, b in zip(rec.assemble(env.dX), plain.assemble(env.dX), strict=True):
        assert a.tobytes() == b.tobytes()


def test_sampler_takes_the_fast_path_and_gets_the_same_samples():
    env = make_env("arm4", "button", T=30)

    class ControllerOnly:  # the env without its fast path: the sampler falls back to rollout
        def __getattr__(self, name):
            if name == "rollout_linear":
                raise AttributeError(name)
            return getattr(env, name)

    pol = _policy(env, 3)
    fast = sample_condition(env, pol, 2, 2, seed=5, iteration=1, smooth_sigma=1.0)
    slow = sample_condition(ControllerOnly(), pol, 2, 2, seed=5, iteration=1, smooth_sigma=1.0)
    for a, b in zip(fast, slow, strict=True):
        _same_bits(a, b)


def test_bad_terms_are_refused_before_anything_runs():
    env = make_env("arm3", "button", T=10)
    pol = _policy(env, 0)
    e = np.zeros((env.T, env.dU))
    env.reset(3, seed=2)
    env.step(np.ones(env.dU))
    x = env.state()
    nan_k = pol.k.copy()
    nan_k[4, 1] = np.nan
    for K, k, off, match in ((pol.K[:, :, :-1], pol.k, e, "K must have shape"),
                             (pol.K, pol.k[:-1], e, "k must have shape"),
                             (pol.K, nan_k, e, "k must be finite"),
                             (pol.K, pol.k, e + np.inf, "offsets must be finite")):
        with pytest.raises(ValueError, match=match):
            env.rollout_linear(0, K, k, off)
        np.testing.assert_array_equal(env.state(), x)  # the episode in progress is untouched
    with pytest.raises(ValueError, match="noise must have shape"):
        pol.noise_terms(np.zeros((env.T, env.dU + 1)))


@pytest.mark.filterwarnings("ignore:overflow:RuntimeWarning", "ignore:invalid:RuntimeWarning")
def test_a_non_finite_action_is_refused_with_its_step(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the unstable step to ./MUJOCO_LOG.TXT
    env = make_env("arm3", "button", T=10)
    K = np.zeros((env.T, env.dU, env.dX))
    K[6] = 1e308  # finite gains whose action overflows at step 6
    with pytest.raises(ValueError, match="action must be finite.*at step 6"):
        env.rollout_linear(0, K, np.zeros((env.T, env.dU)), np.zeros((env.T, env.dU)))
    traj = env.rollout_linear(0, 0 * K, np.zeros((env.T, env.dU)), np.zeros((env.T, env.dU)))
    check_finite([traj])  # the env still runs episodes afterwards
    traj.X[4, 0] = np.nan
    with pytest.raises(NonFiniteSampleError, match="in X at step 4"):
        check_finite([traj])
