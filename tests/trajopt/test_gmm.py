"""The mixture's matrix-product EM steps against the direct per-cluster formulas."""

import numpy as np

from common.trajopt.gmm import GMM, SecondMoments, _m_step, fit_gmm, logsumexp


def _direct_log_joint(gmm: GMM, data: np.ndarray) -> np.ndarray:
    out = np.empty((len(data), gmm.K))
    for k in range(gmm.K):
        diff = data - gmm.mu[k]
        sol = np.linalg.solve(gmm.sigma[k], diff.T).T
        _, logdet = np.linalg.slogdet(gmm.sigma[k])
        out[:, k] = (-0.5 * np.sum(diff * sol, axis=1) - 0.5 * logdet
                     - 0.5 * data.shape[1] * np.log(2 * np.pi) + gmm.logmass[k])
    return out


def _data(rng: np.random.Generator, offset: float = 3.0) -> np.ndarray:
    parts = [offset * k + rng.standard_normal((200, 6)) @ rng.standard_normal((6, 6))
             for k in range(3)]
    return np.concatenate(parts)


def test_log_joint_equals_the_direct_form():
    rng = np.random.default_rng(0)
    data = _data(rng)
    gmm = fit_gmm(data, 3, rng, max_iterations=5)
    np.testing.assert_allclose(gmm.log_joint(data), _direct_log_joint(gmm, data),
                               rtol=1e-9, atol=1e-8)


def test_m_step_equals_the_weighted_covariances():
    rng = np.random.default_rng(1)
    data = _data(rng)
    logw = np.log(rng.dirichlet(np.ones(4), size=len(data)))
    m = SecondMoments.of(data)
    fit = _m_step(m, logw, reg=1e-6)
    w = np.exp(logw - logsumexp(logw, axis=0))
    for k in range(4):
        mu = w[:, k] @ data
        diff = data - mu
        sigma = (diff * w[:, k:k + 1]).T @ diff + 1e-6 * np.eye(6)
        np.testing.assert_allclose(fit.mu[k] + m.center, mu, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(fit.sigma[k], sigma, rtol=1e-9, atol=1e-10)


def test_far_tight_clusters_take_the_direct_path():
    """Points 1e6 away from the rest, all equal: the expanded forms would cancel to noise
    larger than reg; the mixture stays finite and positive definite."""
    rng = np.random.default_rng(2)
    data = np.concatenate([rng.standard_normal((300, 3)), np.full((20, 3), 1e6)])
    gmm = fit_gmm(data, 2, rng)
    assert np.all(np.linalg.eigvalsh(gmm.sigma) > 0)
    np.testing.assert_allclose(gmm.log_joint(data), _direct_log_joint(gmm, data),
                               rtol=1e-6, atol=1e-3)
