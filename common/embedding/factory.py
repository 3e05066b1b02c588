"""One entry point that fits any method on proxy data: `fit_embedding(method, data, ...)`; the
methods' names and the registry that adds one (`register_method`: docs/extending.md) are
:mod:`common.embedding.registry`'s."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

from common.embedding.baselines import (
    DirectConfig,
    RandomConfig,
    fit_direct,
    fit_none,
    fit_random,
)
from common.embedding.cca import CCAConfig, fit_cca
from common.embedding.data import ProxyData
from common.embedding.embedding import Embedding, FitResult, MappedEmbedding
from common.embedding.ifs import IFSConfig, fit_ifs
from common.embedding.images import (
    DEFAULT_PCA_DIM,
    IMAGE_METHODS,
    ImageIFSConfig,
    check_frames,
    compact,
    fit_image_ifs,
    pixel_normalizer,
)
from common.embedding.kcca import KCCAConfig, fit_kcca
from common.embedding.maps import EnsembleMap
from common.embedding.normalize import DEFAULT_STD_FLOOR, Normalizer
from common.embedding.pairing import Pairing, dtw_repair, same_pairs, time_pairing
from common.embedding.registry import (
    METHODS,
    REGISTERED,
    method_names,
)
from common.embedding.uma import UMAConfig, fit_uma

MEMBER_SEED_STRIDE = 1000
"""Member k of an ensemble is fitted with seed ``seed + MEMBER_SEED_STRIDE · k``."""


@dataclass(frozen=True)
class EmbeddingConfig:
    """Settings of every method; `fit_embedding` reads the part for the method it fits.

    std_floor: floor of the per-dimension std of the state normalisation (state units).
    velocity_weight: scale of the velocity half of each agent state after the normalisation,
        relative to the positions' (1: every dimension at unit variance; ``Normalizer.fit``).
    members: how many fits of the method, with different seeds, make the embedding; more than
        one gives an ensemble whose transfer cost is the mean of the members' (EnsembleMap).
    image: (height, width) when each robot's "state" is a camera frame (the image variant,
        paper §5.4, :mod:`common.embedding.images`): every state is a uint8 RGB frame
        [height, width, 3] flattened row-major to height·width·3 floats in 0–255, both robots'
        of this size. Both sides are then normalised by the constant pixel scaling to [−1, 1]
        (not `Normalizer.fit`: std_floor and velocity_weight are unused); `ifs` fits one conv
        net f = g with feature points (`image_ifs`); `random`, `cca` and `kcca-linear` work on
        the normalised pixels with, where their configs leave it None, as many features as
        the points (2·image_ifs.points) and CCA on 128 principal components per robot; `none`
        as ever; the other built-in methods refuse. None (the default): agent states.
    image_ifs: the image variant's settings of `ifs` (used only with `image`).
    """

    std_floor: float = DEFAULT_STD_FLOOR
    velocity_weight: float = 1.0
    members: int = 1
    image: tuple[int, int] | None = None
    ifs: IFSConfig = field(default_factory=IFSConfig)
    cca: CCAConfig = field(default_factory=CCAConfig)
    kcca: KCCAConfig = field(default_factory=KCCAConfig)
    uma: UMAConfig = field(default_factory=UMAConfig)
    direct: DirectConfig = field(default_factory=DirectConfig)
    random: RandomConfig = field(default_factory=RandomConfig)
    image_ifs: ImageIFSConfig = field(default_factory=ImageIFSConfig)


def image_config(cfg: EmbeddingConfig, method: str) -> EmbeddingConfig:
    """`cfg` (an EmbeddingConfig with `image` set) with the pixel baselines' unset sizes filled
    in: 2K features (as many as the feature points), and CCA on DEFAULT_PCA_DIM principal
    components per robot. Raises ValueError for a built-in method that does not fit on
    frames."""
    if method in METHODS and method not in IMAGE_METHODS:
        raise ValueError(f"method {method!r} does not fit on images; choose one of "
                         f"{IMAGE_METHODS}")
    k = cfg.image_ifs.feature_dim

    def fill(sub, **values):
        return replace(sub, **{name: value for name, value in values.items()
                                if getattr(sub, name) is None})
    return replace(cfg, random=fill(cfg.random, feature_dim=k),
                   cca=fill(cfg.cca, feature_dim=k, pca_dim=DEFAULT_PCA_DIM),
                   kcca=fill(cfg.kcca, feature_dim=k))


Norms = tuple[Normalizer, Normalizer]
Fit = Callable[["ProxyData", "Pairing", "EmbeddingConfig", int, Norms], FitResult]
"""How a method fits: (proxy data, pairing, settings, seed, the two sides' normalisers) → fit.
The normalisers are fitted already (on all proxy states of each robot); a fit maps the
normalised states, and its `MappedEmbedding` holds them."""


def fit_embedding_logged(method: str, data: ProxyData, pairing: Pairing | None = None,
                         config: EmbeddingConfig | None = None, seed: int = 0) -> FitResult:
    """Fit `method` (one of METHODS) and return the embedding with its logs and final pairing.

    `pairing` defaults to the time pairing over all proxy tasks. Normalisation is fitted on all
    proxy states of each robot, paired or not (with `config.image`: the fixed pixel scaling).
    """
    cfg = config or EmbeddingConfig()
    if cfg.members < 1:
        raise ValueError(f"members must be >= 1, got {cfg.members}")
    pairing = pairing if pairing is not None else time_pairing(data)
    if cfg.image is not None:
        check_frames(data, cfg.image)
        cfg = image_config(cfg, method)
        norms = (pixel_normalizer(data.source_dim), pixel_normalizer(data.target_dim))
    else:
        norms = (Normalizer.fit(data.source_states(), cfg.std_floor, cfg.velocity_weight),
                 Normalizer.fit(data.target_states(), cfg.std_floor, cfg.velocity_weight))
    if cfg.members == 1 or method == "none":
        fit = _fit_one(method, data, pairing, cfg, seed, norms)
    else:
        fit = ensemble([_fit_one(method, data, pairing, cfg, seed + MEMBER_SEED_STRIDE * k, norms)
                        for k in range(cfg.members)])
    return fit if cfg.image is None else compact(fit, cfg.image)


def fit_embedding_em(method: str, data: ProxyData, pairing: Pairing | None = None,
                     config: EmbeddingConfig | None = None, seed: int = 0, rounds: int = 3,
                     band: int | None = None, min_gain: float = 0.0) -> FitResult:
    """Fit `method` on `pairing`, then alternate DTW re-pairing and refitting (paper §3.2.2),
    the same EM for every method.

    Each round re-pairs every trajectory pair by DTW in the whole embedding's feature space (an
    ensemble's members side by side; `band`, `min_gain` as :func:`dtw_repair`'s) and fits the
    method from scratch on the new pairs with the same seed, so the same initial weights: the
    embedding handed on has trained on its final pairs exactly as long as a fit on the time
    pairs. The rounds end after `rounds` or at a re-pairing that changes no pair.
    """
    fit = fit_embedding_logged(method, data, pairing, config, seed)
    for _ in range(rounds):
        repaired = dtw_repair(data, fit.pairing, fit.embedding.f, fit.embedding.g, band, min_gain)
        if same_pairs(repaired, fit.pairing):
            break  # refitting on the same pairs would give the same fit
        fit = fit_embedding_logged(method, data, repaired, config, seed)
    return fit


def ensemble(fits: list[FitResult]) -> FitResult:
    """One embedding from several fits of one method on the same data (their normalisers are
    the same): features side by side / √K. The pairing and logs are the first member's."""
    first = fits[0].embedding
    maps_S = EnsembleMap(tuple(fit.embedding.map_S for fit in fits))
    maps_T = EnsembleMap(tuple(fit.embedding.map_T for fit in fits))
    emb = MappedEmbedding(first.method, first.norm_S, maps_S, first.norm_T, maps_T, first.info)
    return FitResult(emb, fits[0].pairing, fits[0].logs,
                     {**fits[0].info, "members": len(fits)})


def _kcca(kind: str) -> Fit:
    def fit(data: ProxyData, pairing: Pairing, cfg: EmbeddingConfig, seed: int,
            norms: Norms) -> FitResult:
        return fit_kcca(kind, data, pairing, cfg.kcca, seed, norms)
    return fit


_BUILT_IN: dict[str, Fit] = {
    "ifs": lambda data, pairing, cfg, seed, norms: fit_ifs(data, pairing, cfg.ifs, seed, norms),
    "random": lambda data, pairing, cfg, seed, norms: fit_random(data, pairing, cfg.random, seed,
                                                                  norms),
    "cca": lambda data, pairing, cfg, _seed, norms: fit_cca(data, pairing, cfg.cca, norms),
    **{f"kcca-{kind}": _kcca(kind) for kind in ("linear", "quad", "rbf")},
    "uma": lambda data, pairing, cfg, seed, norms: fit_uma(data, pairing, cfg.uma, seed, norms),
    "direct": lambda data, pairing, cfg, seed, norms: fit_direct(data, pairing, cfg.direct, seed,
                                                                  norms),
    "none": lambda data, pairing, _cfg, _seed, norms: fit_none(data, pairing, norms),
}
assert tuple(_BUILT_IN) == METHODS


def _fit_one(method: str, data: ProxyData, pairing: Pairing, cfg: EmbeddingConfig, seed: int,
             norms: Norms) -> FitResult:
    if cfg.image is not None and method == "ifs":
        return fit_image_ifs(data, pairing, cfg.image_ifs, seed, norms, cfg.image)
    fit = _BUILT_IN.get(method) or REGISTERED.get(method)
    if fit is None:
        raise ValueError(f"unknown embedding method {method!r}; choose one of {method_names()}")
    return fit(data, pairing, cfg, seed, norms)


def fit_embedding(method: str, data: ProxyData, pairing: Pairing | None = None,
                  config: EmbeddingConfig | None = None, seed: int = 0) -> Embedding:
    """Fit `method` on the proxy data and return just its embedding."""
    return fit_embedding_logged(method, data, pairing, config, seed).embedding
