"""A Gaussian mixture fitted by EM, the source of the dynamics prior.

Both EM steps are one matrix product each against the points' second moments, which are
computed once per fit: the E-step's Mahalanobis terms ``(x−μ)ᵀP(x−μ) = ⟨P, xxᵀ⟩ − 2μᵀPx + μᵀPμ``
and the M-step's covariances ``Σ_k = Σ_n w_nk x_n x_nᵀ − μ_kμ_kᵀ`` (only the upper triangle of
``xxᵀ``, on points centred on their mean, so the differences stay well conditioned). In log
space with log-sum-exp so that far-away points and empty clusters give no NaNs; covariances are
regularised by ``reg·I``. EM can warm-start from a previous mixture of the same size, which makes
the per-iteration refit of a slowly changing buffer cheap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def logsumexp(a: np.ndarray, axis: int, keepdims: bool = False) -> np.ndarray:
    """``log Σ exp(a)`` along ``axis``, stable for large or ``−inf`` entries."""
    amax = np.max(a, axis=axis, keepdims=True)
    amax = np.where(np.isfinite(amax), amax, 0.0)
    out = np.log(np.sum(np.exp(a - amax), axis=axis, keepdims=True)) + amax
    return out if keepdims else np.squeeze(out, axis=axis)


_ROUND_OFF = 8 * np.finfo(float).eps
"""Relative round-off of an expanded quadratic form (a few ulps per product, summed)."""


@dataclass(frozen=True, eq=False)
class SecondMoments:
    """Points centred on ``center`` and the upper triangle of each one's outer product, so that
    a quadratic form or a weighted covariance of all points is one matrix product.

    Attributes:
        points: ``[N, D]`` centred points; outer: ``[N, D(D+1)/2]`` their products ``x_i x_j``
        (``i ≤ j``); center: ``[D]``; rows, cols: the triangle's indices.
    """

    points: np.ndarray
    outer: np.ndarray
    center: np.ndarray
    rows: np.ndarray
    cols: np.ndarray

    @staticmethod
    def of(data: np.ndarray, center: np.ndarray | None = None) -> SecondMoments:
        """The moments of ``data [N, D]`` about ``center`` (default: its mean)."""
        c = data.mean(axis=0) if center is None else center
        x = data - c
        rows, cols = np.triu_indices(data.shape[1])
        return SecondMoments(x, x[:, rows] * x[:, cols], c, rows, cols)

    @property
    def D(self) -> int:
        return self.points.shape[1]

    @property
    def max_sq(self) -> float:
        """The largest squared norm of a centred point (scales the expansions' round-off)."""
        return float(np.max(np.sum(self.points * self.points, axis=1)))

    def pack(self, A: np.ndarray) -> np.ndarray:
        """Symmetric ``A [K, D, D]`` as the coefficients ``[K, D(D+1)/2]`` with which
        ``outer @ pack(A).T`` is ``xᵀAx`` (off-diagonal entries counted twice)."""
        scale = np.where(self.rows == self.cols, 1.0, 2.0)
        return A[:, self.rows, self.cols] * scale

    def unpack(self, packed: np.ndarray) -> np.ndarray:
        """Triangles ``[K, D(D+1)/2]`` back to symmetric matrices ``[K, D, D]``."""
        out = np.empty((packed.shape[0], self.D, self.D))
        out[:, self.rows, self.cols] = packed
        out[:, self.cols, self.rows] = packed
        return out


@dataclass(frozen=True, eq=False)
class GMM:
    """A fitted mixture: ``mu [K, D]``, ``sigma [K, D, D]``, ``logmass [K]``; ``N`` is the
    number of points it was fitted on."""

    mu: np.ndarray
    sigma: np.ndarray
    logmass: np.ndarray
    N: int

    @property
    def K(self) -> int:
        return self.mu.shape[0]

    def log_joint(self, data: np.ndarray, moments: SecondMoments | None = None) -> np.ndarray:
        """``log π_k + log N(x_n | μ_k, Σ_k)`` for every point and cluster, ``[N, K]``
        (``moments``: the points' precomputed :class:`SecondMoments`, as EM passes them).

        A cluster whose expanded form could lose more than ``1e-3`` to round-off (points or
        means far from the centre, relative to the cluster's width) is evaluated directly."""
        m = moments if moments is not None else SecondMoments.of(data)
        D = m.D
        L = np.linalg.cholesky(self.sigma)
        Linv = np.linalg.solve(L, np.broadcast_to(np.eye(D), L.shape))
        P = np.swapaxes(Linv, 1, 2) @ Linv  # precisions [K, D, D]
        mu = self.mu - m.center
        Pmu = np.einsum("kde,ke->kd", P, mu)
        maha = (m.outer @ m.pack(P).T - 2.0 * (m.points @ Pmu.T)
                + np.einsum("kd,kd->k", mu, Pmu))
        bound = _ROUND_OFF * (m.max_sq + np.sum(mu * mu, axis=1)) * np.trace(P, axis1=1, axis2=2)
        for k in np.flatnonzero(bound > 1e-3):
            z = (m.points - mu[k]) @ Linv[k].T
            maha[:, k] = np.einsum("nd,nd->n", z, z)
        logdet = 2.0 * np.sum(np.log(np.diagonal(L, axis1=1, axis2=2)), axis=1)
        return -0.5 * maha - 0.5 * (D * np.log(2 * np.pi) + logdet) + self.logmass

    def responsibilities(self, data: np.ndarray) -> np.ndarray:
        """Log posterior cluster probabilities per point, ``[N, K]``."""
        lj = self.log_joint(data)
        return lj - logsumexp(lj, axis=1, keepdims=True)

    def moments(self, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean ``[B, D]`` and covariance ``[B, D, D]`` of the mixture re-weighted by each row of
        ``weights [B, K]`` (rows sum to one): within- plus between-cluster spread."""
        mu = weights @ self.mu
        diff = self.mu[None] - mu[:, None]
        between = np.einsum("bk,bkd,bke->bde", weights, diff, diff)
        return mu, np.einsum("bk,kde->bde", weights, self.sigma) + between


def _initial(data: np.ndarray, K: int, rng: np.random.Generator, reg: float) -> GMM:
    """Means by k-means++ seeding (each next mean a point drawn with probability ∝ its squared
    distance to the nearest mean so far), each covariance the data's, equal masses."""
    N, D = data.shape
    scale = 1.0 / np.maximum(data.std(axis=0), 1e-12)  # distances in per-dimension units
    means = [data[rng.integers(N)]]
    d2 = np.sum(((data - means[0]) * scale) ** 2, axis=1)
    for _ in range(K - 1):
        total = d2.sum()
        i = rng.choice(N, p=d2 / total) if total > 0 else rng.integers(N)
        means.append(data[i])
        d2 = np.minimum(d2, np.sum(((data - data[i]) * scale) ** 2, axis=1))
    cov = np.cov(data, rowvar=False).reshape(D, D) + reg * np.eye(D)
    return GMM(np.array(means), np.tile(cov, (K, 1, 1)), np.full(K, -np.log(K)), N)


def _m_step(m: SecondMoments, logw: np.ndarray, reg: float) -> GMM:
    """Masses, means and regularised covariances from log responsibilities ``[N, K]`` (means
    in the moments' centred coordinates)."""
    N, K = logw.shape
    lognk = logsumexp(logw, axis=0)
    logmass = lognk - logsumexp(lognk, axis=0)
    w = np.exp(logw - lognk)  # each column sums to one
    # Clusters that lost (almost) all their points restart from the whole data set.
    dead = np.exp(logmass) < 1e-4 / K
    w[:, dead] = 1.0 / N
    mu = w.T @ m.points
    second = m.unpack(w.T @ m.outer)
    sigma = second - mu[:, :, None] * mu[:, None, :]
    # Where the difference could lose a tenth of reg to round-off, take it the direct way.
    bound = _ROUND_OFF * np.max(np.diagonal(second, axis1=1, axis2=2), axis=1)
    for k in np.flatnonzero(bound > 0.1 * reg):
        diff = m.points - mu[k]
        sigma[k] = (diff * w[:, k : k + 1]).T @ diff
    sigma = 0.5 * (sigma + np.swapaxes(sigma, 1, 2))
    return GMM(mu, sigma + reg * np.eye(m.D), logmass, N)


def fit_gmm(
    data: np.ndarray,
    K: int,
    rng: np.random.Generator,
    init: GMM | None = None,
    max_iterations: int = 100,
    tol: float = 1e-5,
    reg: float = 1e-6,
) -> GMM:
    """EM for a ``K``-cluster mixture on ``data [N, D]``.

    Starts from ``init`` when it has ``K`` clusters of the right size (warm start), else from
    random points drawn with ``rng``. Stops when the log-likelihood's relative change is below
    ``tol`` or it decreases, or after ``max_iterations``.
    """
    if not np.all(np.isfinite(data)):
        raise ValueError("GMM data contain NaN or inf")
    N, D = data.shape
    warm = init is not None and init.mu.shape == (K, D)
    gmm = GMM(init.mu, init.sigma, init.logmass, N) if warm else _initial(data, K, rng, reg)
    m = SecondMoments.of(data)
    prev_ll = -np.inf
    for _ in range(max_iterations):
        lj = gmm.log_joint(data, m)
        norm = logsumexp(lj, axis=1, keepdims=True)
        ll = float(np.sum(norm))
        if ll < prev_ll or abs(ll - prev_ll) < tol * abs(ll):
            break
        prev_ll = ll
        fit = _m_step(m, lj - norm, reg)
        gmm = GMM(fit.mu + m.center, fit.sigma, fit.logmass, N)
    return gmm
