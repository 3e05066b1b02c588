"""Kernel CCA with regularisation (paper §5.1: linear, quadratic and RBF kernels).

On a random subsample of n pairs (kernels are n × n), with double-centred kernels K_x, K_y and
ridge κ: maximise αᵀK_xK_yβ subject to ‖(K_x + κI)α‖ = ‖(K_y + κI)β‖ = 1. With
u = (K_x + κI)α and R_x = K_x(K_x + κI)^{-1} this is the SVD of R_x R_y: its singular values are
the regularised canonical correlations and α = (K_x + κI)^{-1}u. κ = reg · trace(K)/n, so `reg`
does not depend on the kernel's scale. A new state projects through its centred kernel row
against the subsample (`KernelMap`), which torch differentiates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from common.embedding.data import ProxyData
from common.embedding.embedding import FitResult, MappedEmbedding
from common.embedding.kernels import KernelSpec, kernel, median_gamma
from common.embedding.linalg import fix_signs, sym
from common.embedding.maps import KernelMap
from common.embedding.normalize import Normalizer
from common.embedding.pairing import Pairing, paired_states


@dataclass(frozen=True)
class KCCAConfig:
    """feature_dim: canonical directions kept (None: min(d_S, d_T), as for CCA).
    n_subsample: pairs used to build the n × n kernels (all if fewer).
    reg: ridge κ relative to the mean kernel eigenvalue.
    gamma: RBF width in normalised units (None: median heuristic per robot).
    coef0: constant of the quadratic kernel (x·y/d + coef0)²."""

    feature_dim: int | None = None
    n_subsample: int = 600
    reg: float = 0.1
    gamma: float | None = None
    coef0: float = 1.0


@dataclass(frozen=True, eq=False)
class _Side:
    """One robot's centred kernel and its eigendecomposition."""

    basis: np.ndarray
    spec: KernelSpec
    col_mean: np.ndarray
    all_mean: float
    U: np.ndarray
    lam: np.ndarray
    kappa: float

    @staticmethod
    def build(z: np.ndarray, spec: KernelSpec, reg: float) -> _Side:
        zt = torch.as_tensor(z, dtype=torch.float64)
        K = kernel(spec, zt, zt).numpy()
        col = K.mean(0)
        lam, U = np.linalg.eigh(sym(K - col[None, :] - col[:, None] + K.mean()))
        lam = np.maximum(lam, 0.0)
        return _Side(z, spec, col, float(K.mean()), U, lam, reg * float(lam.mean()) + 1e-12)

    def shrink(self) -> np.ndarray:
        """R = K(K + κI)^{-1}."""
        return (self.U * (self.lam / (self.lam + self.kappa))) @ self.U.T

    def feature_map(self, u: np.ndarray) -> KernelMap:
        """α = (K + κI)^{-1}u, scaled so the training features have unit variance."""
        alpha = (self.U / (self.lam + self.kappa)) @ (self.U.T @ u)
        train = (self.U * self.lam) @ (self.U.T @ alpha)
        alpha = alpha / np.maximum(train.std(0), 1e-12)
        return KernelMap(self.basis, alpha, self.col_mean, self.all_mean, self.spec)


def _spec(kind: str, z: np.ndarray, cfg: KCCAConfig) -> KernelSpec:
    """The kernel; the median heuristic only for an RBF kernel's unset width (the others have
    none, and its [n, n, d] differences do not fit in memory for pixels)."""
    if kind != "rbf":
        return KernelSpec(kind, 1.0, cfg.coef0)
    return KernelSpec(kind, cfg.gamma if cfg.gamma is not None else median_gamma(z), cfg.coef0)


def fit_kcca(kind: str, data: ProxyData, pairing: Pairing, cfg: KCCAConfig, seed: int,
             norms: tuple[Normalizer, Normalizer]) -> FitResult:
    """Kernel CCA with kernel `kind` ("linear", "quad", "rbf") on a subsample of the pairs."""
    xs, xt = paired_states(data, pairing)
    rng = np.random.default_rng(seed)
    idx = np.sort(rng.choice(len(xs), size=min(cfg.n_subsample, len(xs)), replace=False))
    zs, zt = norms[0](xs[idx]), norms[1](xt[idx])
    S = _Side.build(zs, _spec(kind, zs, cfg), cfg.reg)
    T = _Side.build(zt, _spec(kind, zt, cfg), cfg.reg)
    k = cfg.feature_dim or min(data.source_dim, data.target_dim)
    U, s, Vt = np.linalg.svd(S.shrink() @ T.shrink())
    u, v = fix_signs(U[:, :k], Vt[:k].T)
    emb = MappedEmbedding(f"kcca-{kind}", norms[0], S.feature_map(u), norms[1], T.feature_map(v),
                          {"pairing_version": pairing.version})
    return FitResult(emb, pairing, (), {"correlations": tuple(float(c) for c in s[:k])})
