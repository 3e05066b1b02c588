"""The image variant of the learned feature space (paper §5.4, DESIGN §3.3): f = g, one conv
net ending in a spatial softmax, applied to both robots' camera frames.

A frame is uint8 RGB ``[H, W, 3]`` from a fixed top-down camera; in `ProxyData` a trajectory of
frames is float64 ``[T, H·W·3]`` (row-major H, W, C, values 0–255), both robots' frames of one
size. Both sides are normalised by the same constant pixel scaling to [−1, 1]
(:func:`pixel_normalizer`). Loss per pair of normalised frames (x_S, x_T), batch means:

    w_ae_S·‖x_S − Dec_S(f(x_S))‖²/D + w_ae_T·‖x_T − Dec_T(f(x_T))‖²/D + w_sim·‖f(x_S) − f(x_T)‖²

with D = H·W·3, so each reconstruction is a per-pixel mean squared error in [−1, 1] units and
the similarity is summed over the 2K point coordinates (in (−0.5, 0.5)). The authors' loss
(½ sum of squares on 0–255 pixels + 1000·½‖Δf‖²) is this with w_sim = 1000/(127.5²·D) ≈ 4·10⁻⁶
at their 80×64 frames, where the similarity term barely weighs against the reconstructions.
We weigh them w_sim = 1 (ImageIFSConfig): on synthetic 48×48 frames of a 3- and a
4-link arm (2000 pairs, 30 epochs) w_sim = 0 left paired points apart (paired/unpaired distance
0.41, the source's end-effector probe read through g: R² 0.68), 1 brought them together (0.027,
R² 0.99) at a per-pixel error of 0.019, and 10 did about as well (0.021, R² 0.99) but
reconstructed worse (0.029) from less spread points. The pixel baselines (random, CCA, linear
kernel CCA) see the same normalised pixels; ``factory.image_config`` fills their sizes in.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import torch

from common.embedding.data import ProxyData
from common.embedding.embedding import FitResult, MappedEmbedding
from common.embedding.maps import (
    ConvMap,
    EnsembleMap,
    FeatureMap,
    KernelMap,
    conv_forward,
    init_conv,
    init_mlp,
)
from common.embedding.normalize import Normalizer
from common.embedding.pairing import Pairing, mean_step_offset, paired_states
from common.embedding.training import (
    AdamSchedule,
    EpochLog,
    mean_sq_dist,
    mlp_train_forward,
    train_adam,
)

PIXEL_SCALE = 127.5
"""Pixels z = (x − 127.5) / 127.5: 0–255 onto [−1, 1]."""
IMAGE_METHODS = ("ifs", "random", "cca", "kcca-linear", "none")
"""The built-in methods that fit on frames (registered methods get the frames as they are)."""
DEFAULT_PCA_DIM = 128
"""Principal components per robot that CCA on pixels works in (`CCAConfig.pca_dim`)."""
KERNEL_SIZE = 5



@dataclass(frozen=True)
class ImageIFSConfig:
    """Hyper-parameters of the learned feature space on frames.

    filters: channels of the first conv layers (the authors': 16 per layer).
    points: K, the channels of the last conv layer, each giving one feature point (x, y):
        2K features (the authors': 16, so 32 features).
    layers: conv layers of 5×5 filters, 'same' padding, no pooling (the authors': 3).
    stride: stride of the first conv layer (the authors': 1; 2 makes a step about 7 times
        faster at 64×64 and puts the spatial softmax on a half-resolution map).
    decoder_hidden: hidden ReLU layer sizes of each robot's decoder from the 2K points to its
        frame (empty: a linear decoder). The decoder's output bias starts at the mean frame of
        its robot.
    epochs, batch_size, lr: the Adam schedule (an epoch is one pass over the pairs).
    w_ae_S, w_ae_T, w_sim: weights of the two per-pixel reconstruction errors and of the
        squared distance between paired feature points (see the module's docstring).
    """

    filters: int = 16
    points: int = 16
    layers: int = 3
    stride: int = 2
    decoder_hidden: tuple[int, ...] = ()
    epochs: int = 30
    batch_size: int = 64
    lr: float = 1e-3
    w_ae_S: float = 1.0
    w_ae_T: float = 1.0
    w_sim: float = 1.0

    def __post_init__(self) -> None:
        if self.filters < 1 or self.points < 1 or self.layers < 1 or self.stride < 1:
            raise ValueError(f"need filters, points, layers and stride >= 1: {self}")

    @property
    def feature_dim(self) -> int:
        return 2 * self.points


def pixel_normalizer(dim: int) -> Normalizer:
    """The constant scaling of 0–255 pixels to [−1, 1], for frames of `dim` = H·W·3 entries."""
    return Normalizer(np.full(dim, PIXEL_SCALE), np.full(dim, PIXEL_SCALE))


def check_frames(data: ProxyData, image: tuple[int, int]) -> None:
    """Both robots' trajectories must be flattened frames of the configured size."""
    height, width = image
    dim = height * width * 3
    if height < 1 or width < 1:
        raise ValueError(f"image size must be positive, got {image}")
    if data.source_dim != dim or data.target_dim != dim:
        raise ValueError(f"image {height}×{width} needs {dim} entries per state (H·W·3), got "
                         f"{data.source_dim} (source) and {data.target_dim} (target)")


def compact(fit: FitResult, image: tuple[int, int]) -> FitResult:
    """`fit` with linear-kernel maps stored as linear maps (a [D, k] matrix, not the [n, D]
    pixel subsample) and the frame size in the embedding's info (``info.image_height``,
    ``info.image_width`` in its meta)."""
    def small(m: FeatureMap) -> FeatureMap:
        if isinstance(m, EnsembleMap):
            return EnsembleMap(tuple(small(x) for x in m.members))
        return m.linear_equivalent() if isinstance(m, KernelMap) and m.spec.kind == "linear" else m
    emb = fit.embedding
    info = {**emb.info, "image_height": image[0], "image_width": image[1]}
    emb = dataclasses.replace(emb, map_S=small(emb.map_S), map_T=small(emb.map_T), info=info)
    return dataclasses.replace(fit, embedding=emb)


@dataclass
class _Nets:
    """Trainable tensors: the shared conv net and the two decoders (weights, biases)."""

    conv: tuple[list[torch.Tensor], ...]
    dec_S: tuple[list[torch.Tensor], list[torch.Tensor]]
    dec_T: tuple[list[torch.Tensor], list[torch.Tensor]]

    def parameters(self) -> list[torch.Tensor]:
        return [t for part in (self.conv, self.dec_S, self.dec_T) for ts in part for t in ts]


def _init_nets(dim: int, cfg: ImageIFSConfig, mean_S: torch.Tensor, mean_T: torch.Tensor,
               gen: torch.Generator) -> _Nets:
    channels = [3, *[cfg.filters] * (cfg.layers - 1), cfg.points]
    conv = init_conv(channels, KERNEL_SIZE, gen)

    def dec(mean: torch.Tensor) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        W, b = init_mlp([cfg.feature_dim, *cfg.decoder_hidden, dim], gen)
        with torch.no_grad():  # Adam moves a bias ~lr per step: start it at the mean frame
            b[-1].copy_(mean)
        return W, b
    return _Nets(conv, dec(mean_S), dec(mean_T))


def _loss_fn(nets: _Nets, image: tuple[int, int], stride: int):
    dim = image[0] * image[1] * 3

    def terms(xs: torch.Tensor, xt: torch.Tensor) -> dict[str, torch.Tensor]:
        points = conv_forward(*nets.conv, torch.cat([xs, xt]), *image, stride)  # one pass
        fs, ft = points[:len(xs)], points[len(xs):]
        return {"ae_S": mean_sq_dist(mlp_train_forward(*nets.dec_S, fs), xs) / dim,
                "ae_T": mean_sq_dist(mlp_train_forward(*nets.dec_T, ft), xt) / dim,
                "sim": mean_sq_dist(fs, ft)}
    return terms


def fit_image_ifs(data: ProxyData, pairing: Pairing, cfg: ImageIFSConfig, seed: int,
                  norms: tuple[Normalizer, Normalizer], image: tuple[int, int]) -> FitResult:
    """Train the shared conv net f = g and the two decoders on the paired frames of
    `pairing`, from initial weights drawn with `seed`."""
    check_frames(data, image)
    gen = torch.Generator().manual_seed(seed)
    xs, xt = paired_states(data, pairing)
    zs = torch.as_tensor(norms[0](xs), dtype=torch.float32)
    zt = torch.as_tensor(norms[1](xt), dtype=torch.float32)
    nets = _init_nets(zs.shape[1], cfg, zs.mean(0), zt.mean(0), gen)
    weights = {"ae_S": cfg.w_ae_S, "ae_T": cfg.w_ae_T, "sim": cfg.w_sim}
    schedule = AdamSchedule(cfg.epochs, cfg.batch_size, cfg.lr)
    logs: list[EpochLog] = train_adam(nets.parameters(), _loss_fn(nets, image, cfg.stride),
                                      weights, (zs, zt), schedule, gen)
    f = ConvMap.from_tensors(*nets.conv, *image, cfg.stride)
    emb = MappedEmbedding("ifs", norms[0], f, norms[1], f, {"pairing_version": pairing.version})
    info = {"final_loss": logs[-1].loss if logs else float("nan"),
            "mean_step_offset": mean_step_offset(pairing), "epochs_run": len(logs)}
    return FitResult(emb, pairing, tuple(logs), info)
