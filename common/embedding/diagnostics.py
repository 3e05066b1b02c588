"""Checks of a learned feature space on held-out pairs: are paired states close, is the space
collapsed, and does it still carry a task quantity (e.g. the end-effector position)?"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from common.embedding.embedding import Embedding


@dataclass(frozen=True)
class AlignmentReport:
    """Mean ‖f(s_S) − g(s_T)‖ over true pairs and over shuffled pairs; ratio = paired/unpaired
    (≪ 1 for a useful space, ≈ 1 for an uninformative one)."""

    paired: float
    unpaired: float
    ratio: float


def alignment_report(emb: Embedding, xs: np.ndarray, xt: np.ndarray, seed: int = 0
                     ) -> AlignmentReport:
    """Compare paired against randomly re-paired distances on rows xs [N, d_S] ~ xt [N, d_T]."""
    fs, gt = emb.f(xs), emb.g(xt)
    perm = np.random.default_rng(seed).permutation(len(xt))
    paired = float(np.linalg.norm(fs - gt, axis=1).mean())
    unpaired = float(np.linalg.norm(fs - gt[perm], axis=1).mean())
    return AlignmentReport(paired, unpaired, paired / max(unpaired, 1e-300))


@dataclass(frozen=True)
class FeatureSpread:
    """Total and smallest per-dimension variance, and the effective rank (Σλ)²/Σλ² of the
    feature covariance: a collapsed space has total variance ≈ 0 or effective rank ≈ 1."""

    total_variance: float
    min_variance: float
    effective_rank: float


def feature_spread(features: np.ndarray) -> FeatureSpread:
    """Spread of features [N, k]."""
    var = features.var(axis=0)
    lam = np.clip(np.linalg.eigvalsh(np.cov(features, rowvar=False).reshape(
        features.shape[1], features.shape[1])), 0.0, None)
    rank = float(lam.sum() ** 2 / max((lam * lam).sum(), 1e-300))
    return FeatureSpread(float(var.sum()), float(var.min()), rank)


@dataclass(frozen=True)
class ProbeResult:
    """Held-out error of a ridge regression from features to a quantity: RMSE over all outputs
    and R² averaged over outputs (1 = perfect, 0 = no better than the mean)."""

    rmse: float
    r2: float


def _with_bias(z: np.ndarray) -> np.ndarray:
    return np.concatenate([z, np.ones((len(z), 1))], axis=1)


def ridge_probe(feat_train: np.ndarray, y_train: np.ndarray, feat_test: np.ndarray,
                y_test: np.ndarray, reg: float = 1e-3) -> ProbeResult:
    """Fit y ≈ [z, 1] W by ridge on standardised features, report error on the test set."""
    y_train, y_test = y_train.reshape(len(y_train), -1), y_test.reshape(len(y_test), -1)
    mu, sd = feat_train.mean(0), np.maximum(feat_train.std(0), 1e-12)
    Ztr, Zte = _with_bias((feat_train - mu) / sd), _with_bias((feat_test - mu) / sd)
    ridge = reg * len(Ztr) * np.diag(np.r_[np.ones(Ztr.shape[1] - 1), 0.0])
    W = np.linalg.solve(Ztr.T @ Ztr + ridge, Ztr.T @ y_train)
    err = y_test - Zte @ W
    sst = ((y_test - y_test.mean(0)) ** 2).sum(0)
    r2 = float(np.mean(1.0 - (err ** 2).sum(0) / np.maximum(sst, 1e-300)))
    return ProbeResult(float(np.sqrt((err ** 2).mean())), r2)


def probe_r2(train_features: np.ndarray, train_targets: np.ndarray, test_features: np.ndarray,
             test_targets: np.ndarray, ridge: float = 1e-3) -> float:
    """Held-out R² (averaged over the targets' dimensions) of :func:`ridge_probe` from features
    to a quantity, e.g. the end-effector position from an image embedding's feature points:
    near 1 when the features carry it linearly, near 0 (or below) when they do not."""
    return ridge_probe(train_features, train_targets, test_features, test_targets, ridge).r2
