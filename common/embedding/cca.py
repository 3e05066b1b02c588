"""Canonical correlation analysis (Hotelling 1936) with ridge regularisation (paper §5.1).

On paired, normalised states X [N, d_S], Y [N, d_T]: whiten each side with (C_xx + r·I)^{-1/2},
take the SVD of the whitened cross-covariance; the leading singular vectors give projections A, B
with unit-variance, maximally correlated features f = x A, g = y B; the singular values are the
canonical correlations. With `pca_dim`, each side is first reduced to its leading principal
components (the d × d covariances of 12,288 pixels are out of reach, and CCA on more directions
than pairs only finds spurious correlations of 1); the projections are composed back onto the
full input, so f and g stay linear maps of the normalised states.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.embedding.data import ProxyData
from common.embedding.embedding import FitResult, MappedEmbedding
from common.embedding.linalg import fix_signs, inv_sqrt_psd
from common.embedding.maps import LinearMap
from common.embedding.normalize import Normalizer
from common.embedding.pairing import Pairing, paired_states


@dataclass(frozen=True)
class CCAConfig:
    """feature_dim: number of canonical directions (None: min(d_S, d_T), the most there are).
    reg: ridge added to each normalised covariance (relative to unit variance).
    pca_dim: principal components of each side's centred, normalised states that CCA works in
        (None: all dimensions, no reduction; the image variant's default is 128)."""

    feature_dim: int | None = None
    reg: float = 1e-4
    pca_dim: int | None = None


def principal_axes(Z: np.ndarray, k: int) -> np.ndarray:
    """Orthonormal leading principal axes [d, ≤ k] of centred rows Z [N, d], those of a variance
    above 1e-10 of the largest (centring leaves at most N − 1). From the smaller of the two Gram
    matrices, so d ≫ N (pixels) costs O(N²d), not O(d³)."""
    n, d = Z.shape
    lam, V = np.linalg.eigh(Z.T @ Z if d <= n else Z @ Z.T)
    keep = lam[::-1][:k] > 1e-10 * max(float(lam[-1]), 1e-300)
    lam, V = lam[::-1][:k][keep], V[:, ::-1][:, :k][:, keep]
    return V if d <= n else Z.T @ V / np.sqrt(lam)


def cca(X: np.ndarray, Y: np.ndarray, k: int, reg: float
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Projections A [d_x, k], B [d_y, k] of centred X, Y and the k canonical correlations."""
    n = len(X)
    Wx = inv_sqrt_psd(X.T @ X / n + reg * np.eye(X.shape[1]))
    Wy = inv_sqrt_psd(Y.T @ Y / n + reg * np.eye(Y.shape[1]))
    U, s, Vt = np.linalg.svd(Wx @ (X.T @ Y / n) @ Wy)
    A, B = fix_signs(Wx @ U[:, :k], Wy @ Vt[:k].T)
    return A, B, s[:k]


def fit_cca(data: ProxyData, pairing: Pairing, cfg: CCAConfig,
            norms: tuple[Normalizer, Normalizer]) -> FitResult:
    """CCA on the paired states; f, g = the canonical projections of the normalised states."""
    xs, xt = paired_states(data, pairing)
    zs, zt = norms[0](xs), norms[1](xt)
    k = min(cfg.feature_dim or min(zs.shape[1], zt.shape[1]), zs.shape[1], zt.shape[1])
    ms, mt = zs.mean(0), zt.mean(0)
    if cfg.pca_dim is not None and cfg.pca_dim < max(zs.shape[1], zt.shape[1]):
        Ps, Pt = principal_axes(zs - ms, cfg.pca_dim), principal_axes(zt - mt, cfg.pca_dim)
        k = min(k, Ps.shape[1], Pt.shape[1])
        A, B, corr = cca((zs - ms) @ Ps, (zt - mt) @ Pt, k, cfg.reg)
        A, B = fix_signs(Ps @ A, Pt @ B)
    else:
        A, B, corr = cca(zs - ms, zt - mt, k, cfg.reg)
    emb = MappedEmbedding("cca", norms[0], LinearMap(A, -ms @ A), norms[1], LinearMap(B, -mt @ B),
                          {"pairing_version": pairing.version})
    return FitResult(emb, pairing, (), {"correlations": tuple(float(c) for c in corr)})
