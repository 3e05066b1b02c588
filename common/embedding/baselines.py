"""Simple baselines of paper §5.1 behind the common interface: random projections, direct
mapping, and no transfer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from common.embedding.data import ProxyData
from common.embedding.embedding import FitResult, MappedEmbedding
from common.embedding.maps import LinearMap, MLPMap, init_mlp
from common.embedding.normalize import Normalizer
from common.embedding.pairing import Pairing, paired_states
from common.embedding.training import AdamSchedule, mean_sq_dist, mlp_train_forward, train_adam


@dataclass(frozen=True)
class RandomConfig:
    """feature_dim: size of the shared random space (None: min(d_S, d_T))."""

    feature_dim: int | None = None


def fit_random(data: ProxyData, pairing: Pairing, cfg: RandomConfig, seed: int,
               norms: tuple[Normalizer, Normalizer]) -> FitResult:
    """f, g = independent Gaussian projections (entries N(0, 1/d)) of the normalised states."""
    rng = np.random.default_rng(seed)
    d_S, d_T = data.source_dim, data.target_dim
    k = cfg.feature_dim or min(d_S, d_T)
    A = rng.standard_normal((d_S, k)) / np.sqrt(d_S)
    B = rng.standard_normal((d_T, k)) / np.sqrt(d_T)
    emb = MappedEmbedding("random", norms[0], LinearMap(A, np.zeros(k)),
                          norms[1], LinearMap(B, np.zeros(k)), {"pairing_version": -1})
    return FitResult(emb, pairing, (), {})


def fit_none(data: ProxyData, pairing: Pairing, norms: tuple[Normalizer, Normalizer]
             ) -> FitResult:
    """No transfer: a zero-size feature space, so the transfer term vanishes identically."""
    empty = lambda d: LinearMap(np.zeros((d, 0)), np.zeros(0))  # noqa: E731
    emb = MappedEmbedding("none", norms[0], empty(data.source_dim),
                          norms[1], empty(data.target_dim), {"pairing_version": -1})
    return FitResult(emb, pairing, (), {})


@dataclass(frozen=True)
class DirectConfig:
    """Direct mapping M: normalised s_S -> normalised s_T, an MLP trained on the pairs.

    hidden: hidden layer sizes (ReLU). epochs, batch_size, lr: the Adam schedule."""

    hidden: tuple[int, ...] = (60, 60, 60)
    epochs: int = 200
    batch_size: int = 256
    lr: float = 1e-3


def fit_direct(data: ProxyData, pairing: Pairing, cfg: DirectConfig, seed: int,
               norms: tuple[Normalizer, Normalizer]) -> FitResult:
    """Fit M on the pairs by squared error; f = M (into the target's normalised state space),
    g = the target's normalisation, so ‖f(s_S) − g(s_T)‖ makes the target track M(s_S)."""
    xs, xt = paired_states(data, pairing)
    zs = torch.as_tensor(norms[0](xs), dtype=torch.float32)
    zt = torch.as_tensor(norms[1](xt), dtype=torch.float32)
    gen = torch.Generator().manual_seed(seed)
    W, b = init_mlp([data.source_dim, *cfg.hidden, data.target_dim], gen)

    def terms(xs: torch.Tensor, xt: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"mse": mean_sq_dist(mlp_train_forward(W, b, xs), xt)}

    schedule = AdamSchedule(cfg.epochs, cfg.batch_size, cfg.lr)
    logs = train_adam([*W, *b], terms, {"mse": 1.0}, (zs, zt), schedule, gen)
    emb = MappedEmbedding("direct", norms[0], MLPMap.from_tensors(W, b),
                          norms[1], LinearMap.identity(data.target_dim),
                          {"pairing_version": pairing.version})
    return FitResult(emb, pairing, tuple(logs), {"final_loss": logs[-1].loss})
