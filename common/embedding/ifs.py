"""The paper's method (§3): MLP embeddings f, g with decoders, trained end to end.

Loss per pair (s_S, s_T) of normalised states, averaged over a minibatch:
    w_ae_S ‖s_S − Dec_S(f(s_S))‖² + w_ae_T ‖s_T − Dec_T(g(s_T))‖² + w_sim ‖f(s_S) − g(s_T)‖².
f and g have untied weights and different input sizes. One fit trains on the pairing it is
given; the EM of §3.2.2 (re-pair by DTW in the learned space, fit again) is every method's,
:func:`common.embedding.factory.fit_embedding_em`.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from common.embedding.data import ProxyData
from common.embedding.embedding import FitResult, MappedEmbedding
from common.embedding.maps import MLPMap, init_mlp
from common.embedding.normalize import Normalizer
from common.embedding.pairing import Pairing, mean_step_offset, paired_states
from common.embedding.training import (
    AdamSchedule,
    EpochLog,
    mean_sq_dist,
    mlp_train_forward,
    train_adam,
)


@dataclass(frozen=True)
class IFSConfig:
    """Hyper-parameters of the learned invariant feature space.

    hidden: hidden layer sizes of f and of g (ReLU), before the linear feature layer; the
        default with feature_dim 60 is the authors' x → 60 → 60 → 60.
    feature_dim: size of the shared feature space.
    decoder_hidden: hidden layer sizes of Dec_S and Dec_T (features → hidden → state).
    epochs, batch_size, lr: Adam schedule (a batch_size ≥ the pairs trains full batch).
    holdout: share of the pairs, in [0, 1), held out (seeded) for an early stop on their loss;
        0 (the default) trains all `epochs` on all pairs.
    eval_every: with a holdout, epochs between evaluations of the held-out loss.
    patience: with a holdout, evaluations without a relative improvement of more than `tol`
        after which training stops.
    tol: relative improvement of the held-out loss that counts as progress.
    w_ae_S, w_ae_T, w_sim: weights of the two autoencoder terms and of the similarity term.
    """

    hidden: tuple[int, ...] = (60, 60)
    feature_dim: int = 60
    decoder_hidden: tuple[int, ...] = (60,)
    epochs: int = 200
    batch_size: int = 256
    lr: float = 1e-3
    holdout: float = 0.0
    eval_every: int = 5
    patience: int = 3
    tol: float = 1e-3
    w_ae_S: float = 1.0
    w_ae_T: float = 1.0
    w_sim: float = 1.0


@dataclass
class _Nets:
    """Trainable tensors of f, g, Dec_S, Dec_T as (weights, biases) lists."""

    f: tuple[list[torch.Tensor], list[torch.Tensor]]
    g: tuple[list[torch.Tensor], list[torch.Tensor]]
    dec_S: tuple[list[torch.Tensor], list[torch.Tensor]]
    dec_T: tuple[list[torch.Tensor], list[torch.Tensor]]

    def parameters(self) -> list[torch.Tensor]:
        return [t for w, b in (self.f, self.g, self.dec_S, self.dec_T) for t in (*w, *b)]


def _init_nets(d_S: int, d_T: int, cfg: IFSConfig, gen: torch.Generator) -> _Nets:
    enc = lambda d: init_mlp([d, *cfg.hidden, cfg.feature_dim], gen)  # noqa: E731
    dec = lambda d: init_mlp([cfg.feature_dim, *cfg.decoder_hidden, d], gen)  # noqa: E731
    return _Nets(enc(d_S), enc(d_T), dec(d_S), dec(d_T))


def _loss_fn(nets: _Nets):
    def terms(xs: torch.Tensor, xt: torch.Tensor) -> dict[str, torch.Tensor]:
        fs, gt = mlp_train_forward(*nets.f, xs), mlp_train_forward(*nets.g, xt)
        return {"ae_S": mean_sq_dist(mlp_train_forward(*nets.dec_S, fs), xs),
                "ae_T": mean_sq_dist(mlp_train_forward(*nets.dec_T, gt), xt),
                "sim": mean_sq_dist(fs, gt)}
    return terms


def _embedding(nets: _Nets, norm_S: Normalizer, norm_T: Normalizer, version: int
               ) -> MappedEmbedding:
    return MappedEmbedding("ifs", norm_S, MLPMap.from_tensors(*nets.f),
                           norm_T, MLPMap.from_tensors(*nets.g), {"pairing_version": version})


def _train(nets: _Nets, data: ProxyData, pairing: Pairing, norms: tuple, cfg: IFSConfig,
           gen: torch.Generator) -> list[EpochLog]:
    xs, xt = paired_states(data, pairing)
    zs = torch.as_tensor(norms[0](xs), dtype=torch.float32)
    zt = torch.as_tensor(norms[1](xt), dtype=torch.float32)
    weights = {"ae_S": cfg.w_ae_S, "ae_T": cfg.w_ae_T, "sim": cfg.w_sim}
    schedule = AdamSchedule(cfg.epochs, cfg.batch_size, cfg.lr, cfg.holdout, cfg.eval_every,
                            cfg.patience, cfg.tol)
    return train_adam(nets.parameters(), _loss_fn(nets), weights, (zs, zt), schedule, gen)


def fit_ifs(data: ProxyData, pairing: Pairing, cfg: IFSConfig, seed: int,
            norms: tuple[Normalizer, Normalizer]) -> FitResult:
    """Train f, g (and decoders) on `pairing` from initial weights drawn with `seed`."""
    gen = torch.Generator().manual_seed(seed)
    nets = _init_nets(data.source_dim, data.target_dim, cfg, gen)
    logs = _train(nets, data, pairing, norms, cfg, gen)
    info = {"final_loss": logs[-1].loss if logs else float("nan"),
            "mean_step_offset": mean_step_offset(pairing), "epochs_run": len(logs)}
    return FitResult(_embedding(nets, *norms, pairing.version), pairing, tuple(logs), info)
