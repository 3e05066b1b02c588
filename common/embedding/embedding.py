"""The interface every embedding method implements, and the one class that implements it.

Usage, on the target's side of a transfer::

    emb = embedding_from_params(params, meta)      # weights as received over the wire
    fbar = mean_source_features(emb, source_trajs)  # [T, k], from the source's test task
    cost = ½‖emb.g_torch(x_t) − fbar_t‖²            # differentiated by autograd in iLQG

f and g take raw agent states (normalisation is inside), so Jacobians are with respect to the
state the optimiser uses. `method == "none"` has feature_dim 0: its transfer cost is zero.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
import torch

from common.embedding.maps import FeatureMap, Meta, map_from_params
from common.embedding.normalize import Normalizer
from common.embedding.pairing import Pairing
from common.embedding.training import EpochLog

Params = dict[str, dict[str, np.ndarray]]


@runtime_checkable
class Embedding(Protocol):
    """f: source agent state -> features; g: target agent state -> features."""

    method: str

    @property
    def feature_dim(self) -> int: ...

    @property
    def meta(self) -> Meta: ...

    def f(self, s_S: np.ndarray) -> np.ndarray: ...

    def g(self, s_T: np.ndarray) -> np.ndarray: ...

    def f_torch(self, x: torch.Tensor) -> torch.Tensor: ...

    def g_torch(self, x: torch.Tensor) -> torch.Tensor: ...

    def to_params(self) -> Params: ...


def _numpy_apply(fn: Callable[[torch.Tensor], torch.Tensor], x: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return fn(torch.from_numpy(np.array(x, dtype=np.float64))).numpy()


def _prefixed(prefix: str, meta: Meta) -> Meta:
    return {f"{prefix}.{k}": v for k, v in meta.items()}


def _unprefixed(prefix: str, meta: Meta) -> Meta:
    n = len(prefix) + 1
    return {k[n:]: v for k, v in meta.items() if k.startswith(prefix + ".")}


@dataclass(frozen=True, eq=False)
class MappedEmbedding:
    """Normalise each side, then apply its feature map.

    `info` is extra plain metadata; `pairing_version` names the pairing the weights were
    trained on (−1 for methods that use none: random, uma, none).
    """

    method: str
    norm_S: Normalizer
    map_S: FeatureMap
    norm_T: Normalizer
    map_T: FeatureMap
    info: Meta = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.map_S.out_dim != self.map_T.out_dim:
            raise ValueError(f"f and g disagree on feature size: "
                             f"{self.map_S.out_dim} vs {self.map_T.out_dim}")

    @property
    def feature_dim(self) -> int:
        return self.map_S.out_dim

    @property
    def source_dim(self) -> int:
        return self.norm_S.dim

    @property
    def target_dim(self) -> int:
        return self.norm_T.dim

    def f_torch(self, x: torch.Tensor) -> torch.Tensor:
        """f on a tensor [..., d_S] -> [..., k], differentiable."""
        return self.map_S.forward(self.norm_S.torch(x))

    def g_torch(self, x: torch.Tensor) -> torch.Tensor:
        """g on a tensor [..., d_T] -> [..., k], differentiable."""
        return self.map_T.forward(self.norm_T.torch(x))

    def g_jacobian(self, s_T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g of target states ``[B, d_T]`` and its Jacobians ``[B, k, d_T]`` with respect to
        the raw state, in float64 numpy (the transfer cost's expansion; no autograd)."""
        x = np.asarray(s_T, dtype=np.float64)
        y, J = self.map_T.jacobian(self.norm_T(x))
        return y, J / self.norm_T.std

    def f(self, s_S: np.ndarray) -> np.ndarray:
        return _numpy_apply(self.f_torch, s_S)

    def g(self, s_T: np.ndarray) -> np.ndarray:
        return _numpy_apply(self.g_torch, s_T)

    @property
    def meta(self) -> Meta:
        """Plain scalars describing the model: enough, with `to_params`, to rebuild it."""
        out: Meta = {"method": self.method, "feature_dim": self.feature_dim,
                     "source_dim": self.source_dim, "target_dim": self.target_dim,
                     "map_S": self.map_S.kind, "map_T": self.map_T.kind}
        out.update(_prefixed("S", self.map_S.meta()))
        out.update(_prefixed("T", self.map_T.meta()))
        out.update(_prefixed("info", self.info))
        return out

    def to_params(self) -> Params:
        """All weights as float arrays, grouped per part; no pickling needed to send them."""
        return {"norm_S": self.norm_S.to_params(), "map_S": self.map_S.to_params(),
                "norm_T": self.norm_T.to_params(), "map_T": self.map_T.to_params()}

    @staticmethod
    def from_params(params: Params, meta: Meta) -> MappedEmbedding:
        return MappedEmbedding(
            method=str(meta["method"]),
            norm_S=Normalizer.from_params(params["norm_S"]),
            map_S=map_from_params(str(meta["map_S"]), params["map_S"], _unprefixed("S", meta)),
            norm_T=Normalizer.from_params(params["norm_T"]),
            map_T=map_from_params(str(meta["map_T"]), params["map_T"], _unprefixed("T", meta)),
            info=_unprefixed("info", meta),
        )


def embedding_from_params(params: Params, meta: Meta) -> Embedding:
    """Rebuild any method's embedding from `to_params()` and `meta`."""
    return MappedEmbedding.from_params(params, meta)


@dataclass(frozen=True, eq=False)
class FitResult:
    """What fitting returns: the embedding, the pairing it was trained on (the last one, for
    EM), per-epoch logs (empty for closed-form methods) and method-specific numbers."""

    embedding: MappedEmbedding
    pairing: Pairing
    logs: tuple[EpochLog, ...] = ()
    info: dict[str, object] = field(default_factory=dict)
