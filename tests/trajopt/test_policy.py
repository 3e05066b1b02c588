"""Linear-Gaussian policies, their initialisations and the seeded exploration noise."""

import numpy as np
import pytest

from common.trajopt.policy import (
    LinearGaussianPolicy,
    double_integrator,
    init_lqr,
    init_pd,
    init_tracking,
    sample_noise,
)


def test_policy_is_frozen_and_consistent():
    rng = np.random.default_rng(0)
    L = rng.standard_normal((5, 2, 2))
    cov = L @ np.swapaxes(L, 1, 2) + 0.1 * np.eye(2)
    pol = LinearGaussianPolicy.from_covariance(rng.standard_normal((5, 2, 3)), np.ones((5, 2)), cov)
    np.testing.assert_allclose(pol.chol_pol_covar @ np.swapaxes(pol.chol_pol_covar, 1, 2), cov)
    np.testing.assert_allclose(pol.inv_pol_covar @ cov, np.broadcast_to(np.eye(2), cov.shape),
                               atol=1e-10)
    with pytest.raises(ValueError):
        pol.K[0, 0, 0] = 1.0
    x, z = rng.standard_normal(3), rng.standard_normal(2)
    np.testing.assert_allclose(pol.act(1, x, z), pol.K[1] @ x + 1 + pol.chol_pol_covar[1] @ z)
    with pytest.raises(ValueError, match="k must be"):
        LinearGaussianPolicy(pol.K, pol.k[:, :1], pol.pol_covar, pol.chol_pol_covar,
                             pol.inv_pol_covar)


def test_pd_init_drives_to_x0():
    x0 = np.array([0.3, -0.2, 0.0, 0.0])
    pol = init_pd(x0, T=10, pos_idx=[0, 1], vel_idx=[2, 3], init_var=2.0)
    np.testing.assert_allclose(pol.act(0, x0), 0.0, atol=1e-12)
    x = x0 + np.array([0.1, 0.0, 1.0, 0.0])
    np.testing.assert_allclose(pol.act(3, x), [-10 * 0.1 - 10 * 0.01 * 1.0, 0.0])
    np.testing.assert_allclose(pol.pol_covar[0], 2.0 * np.eye(2))


def test_tracking_init_follows_its_reference():
    rng = np.random.default_rng(1)
    X_ref = rng.standard_normal((6, 5))   # [q0, q1, qd0, qd1, a task entry] per step
    pol = init_tracking(X_ref, pos_idx=[0, 1], vel_idx=[2, 3], init_var=0.5, pos_gains=4.0,
                        vel_gains_mult=0.1)
    for t in range(6):   # no action on the reference, the PD law off it, the task entry ignored
        np.testing.assert_allclose(pol.act(t, X_ref[t]), 0.0, atol=1e-12)
        dx = np.array([0.1, -0.2, 0.5, 0.0, 9.0])
        np.testing.assert_allclose(pol.act(t, X_ref[t] + dx), [-0.4 - 0.2, 0.8], atol=1e-12)
    np.testing.assert_allclose(pol.pol_covar, np.broadcast_to(0.5 * np.eye(2), (6, 2, 2)))
    x0 = X_ref[0]   # a constant reference is the PD initialisation
    held = init_pd(x0, 6, [0, 1], [2, 3], 0.5, 4.0, 0.1)
    tracked = init_tracking(np.tile(x0, (6, 1)), [0, 1], [2, 3], 0.5, 4.0, 0.1)
    np.testing.assert_allclose(tracked.K, held.K)
    np.testing.assert_allclose(tracked.k, held.k, atol=1e-12)


def test_lqr_init_stabilises_the_double_integrator():
    x0 = np.array([0.5, -0.5, 0.0, 0.0, 7.0])  # one extra, unactuated state entry
    T, dt = 50, 0.05
    pol = init_lqr(x0, T, dU=2, dt=dt, init_var=0.5)
    F = double_integrator(5, 2, dt)
    x = x0 + np.array([0.2, 0.1, 0.0, 0.0, 0.0])
    for t in range(T - 1):
        x = F @ np.concatenate([x, pol.act(t, x)])
    assert np.all(np.isfinite(pol.K)) and np.linalg.norm(x[:2] - x0[:2]) < 0.2
    assert np.all(np.linalg.eigvalsh(pol.pol_covar) > 0)


def test_noise_is_seeded_and_unit_variance():
    a = sample_noise(np.random.default_rng(3), 100, 2, smooth_sigma=2.0)
    b = sample_noise(np.random.default_rng(3), 100, 2, smooth_sigma=2.0)
    w = sample_noise(np.random.default_rng(3), 100, 2)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(np.var(a, axis=0), np.var(w, axis=0))
    lag1 = lambda n: np.mean([np.corrcoef(n[:-1, i], n[1:, i])[0, 1] for i in range(2)])  # noqa: E731
    assert lag1(a) > 0.8 and abs(lag1(w)) < 0.3


def test_noise_terms_are_acts_open_loop_part_bit_for_bit():
    rng = np.random.default_rng(5)
    L = rng.standard_normal((7, 3, 3))
    cov = L @ np.swapaxes(L, 1, 2) + 0.1 * np.eye(3)
    pol = LinearGaussianPolicy.from_covariance(rng.standard_normal((7, 3, 4)),
                                               rng.standard_normal((7, 3)), cov)
    noise, x = rng.standard_normal((7, 3)), rng.standard_normal(4)
    terms = pol.noise_terms(noise)
    for t in range(7):
        assert ((pol.K[t] @ x + pol.k[t]) + terms[t]).tobytes() == pol.act(t, x, noise[t]).tobytes()
    with pytest.raises(ValueError, match="noise must have shape"):
        pol.noise_terms(noise[:-1])


@pytest.mark.parametrize("sigma", [0.1, 0.3, 2.0, 30.0])
def test_smooth_noise_pads_as_np_pad_symmetric(sigma):
    T, dU = 40, 3
    raw = np.random.default_rng(2).standard_normal((T, dU))
    radius = int(4 * sigma + 0.5)
    padded = np.pad(raw, ((radius, radius), (0, 0)), mode="symmetric")
    s = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (s / sigma) ** 2)
    kernel /= kernel.sum()
    smooth = np.lib.stride_tricks.sliding_window_view(padded, 2 * radius + 1, axis=0)[:T] @ kernel
    want = smooth * np.sqrt(np.var(raw, axis=0) / np.maximum(np.var(smooth, axis=0), 1e-12))
    got = sample_noise(np.random.default_rng(2), T, dU, smooth_sigma=sigma)
    assert got.tobytes() == want.tobytes()
