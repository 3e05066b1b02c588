"""Feature maps from a normalised state to features, as plain arrays with a torch forward.

Every embedding method ends up as one of these on each side (after the `Normalizer`): a linear
projection (random, CCA, UMA, identity, none), an MLP (the paper's f and g, direct mapping), a
kernel expansion over a training subsample (kernel CCA), or an ensemble of several fits of one
method. Weights are float64 numpy arrays; the
forward casts them to the input tensor's dtype, so float64 inputs give float64 Jacobians.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch

from common.costs import batched_jacobian
from common.embedding.kernels import KernelSpec, kernel

Meta = dict[str, str | int | float]


def _t(a: np.ndarray, like: torch.Tensor) -> torch.Tensor:
    return torch.as_tensor(a, dtype=like.dtype, device=like.device)


def mlp_forward(weights: Sequence[torch.Tensor], biases: Sequence[torch.Tensor],
                x: torch.Tensor) -> torch.Tensor:
    """x @ W0 + b0 -> ReLU -> ... -> last layer linear. Shared by training and inference."""
    h = x
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        h = h @ w + b
        if i < len(weights) - 1:
            h = torch.relu(h)
    return h


def init_mlp(sizes: Sequence[int], generator: torch.Generator
             ) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Uniform(±1/√fan_in) weights and biases (PyTorch's Linear default), float32, trainable."""
    weights, biases = [], []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
        bound = 1.0 / np.sqrt(fan_in)
        w = (torch.rand(fan_in, fan_out, generator=generator) * 2 - 1) * bound
        b = (torch.rand(fan_out, generator=generator) * 2 - 1) * bound
        weights.append(w.requires_grad_())
        biases.append(b.requires_grad_())
    return weights, biases


@dataclass(frozen=True, eq=False)
class LinearMap:
    """y = x W + b, W [d, k]."""

    W: np.ndarray
    b: np.ndarray
    kind = "linear"

    @staticmethod
    def identity(dim: int) -> LinearMap:
        return LinearMap(np.eye(dim), np.zeros(dim))

    @property
    def out_dim(self) -> int:
        return int(self.W.shape[1])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x @ _t(self.W, x) + _t(self.b, x)

    def jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Features ``[B, k]`` of ``x [B, d]`` and their Jacobians ``[B, k, d]``."""
        return x @ self.W + self.b, np.broadcast_to(self.W.T, (len(x), *self.W.T.shape))

    def to_params(self) -> dict[str, np.ndarray]:
        return {"W": self.W, "b": self.b}

    def meta(self) -> Meta:
        return {}


@dataclass(frozen=True, eq=False)
class MLPMap:
    """ReLU MLP with a linear last layer; weights[i] is [in, out]."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    kind = "mlp"

    @staticmethod
    def from_tensors(weights: Sequence[torch.Tensor], biases: Sequence[torch.Tensor]) -> MLPMap:
        as_np = lambda ts: tuple(t.detach().double().numpy().copy() for t in ts)  # noqa: E731
        return MLPMap(as_np(weights), as_np(biases))

    @property
    def out_dim(self) -> int:
        return int(self.weights[-1].shape[1])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return mlp_forward([_t(w, x) for w in self.weights], [_t(b, x) for b in self.biases], x)

    def jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Features ``[B, k]`` of ``x [B, d]`` and their exact Jacobians ``[B, k, d]``: the
        layers' transposed weights chained through the ReLUs' 0/1 slopes (0 at 0, as in
        torch), from the input side, so each product is ``[B, width, d]``."""
        h, J = x, None
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            pre = h @ w + b
            J = np.broadcast_to(w.T, (len(x), *w.T.shape)) if J is None else w.T @ J
            if i < last:
                on = pre > 0
                h = np.where(on, pre, 0.0)
                J = J * on[:, :, None]
            else:
                h = pre
        return h, J

    def to_params(self) -> dict[str, np.ndarray]:
        out = {f"W{i}": w for i, w in enumerate(self.weights)}
        out.update({f"b{i}": b for i, b in enumerate(self.biases)})
        return out

    def meta(self) -> Meta:
        return {"layers": len(self.weights)}


@dataclass(frozen=True, eq=False)
class KernelMap:
    """y = k̃(x, basis) coef, with k̃ the kernel centred as on the training subsample.

    k̃(x, ·) = k(x, ·) − col_mean − mean_j k(x, basis_j) + all_mean, the out-of-sample form of
    the double-centred training kernel.
    """

    basis: np.ndarray
    coef: np.ndarray
    col_mean: np.ndarray
    all_mean: float
    spec: KernelSpec
    kind = "kernel"

    @property
    def out_dim(self) -> int:
        return int(self.coef.shape[1])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        k = kernel(self.spec, x, _t(self.basis, x))
        k = k - _t(self.col_mean, x) - k.mean(-1, keepdim=True) + self.all_mean
        return k @ _t(self.coef, x)

    def jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Features and Jacobians as the other maps give them, by forward-mode autograd."""
        return batched_jacobian(self.forward, torch.as_tensor(x, dtype=torch.float64))

    def to_params(self) -> dict[str, np.ndarray]:
        return {"basis": self.basis, "coef": self.coef, "col_mean": self.col_mean,
                "all_mean": np.asarray([self.all_mean])}

    def meta(self) -> Meta:
        return {"kernel": self.spec.kind, "gamma": self.spec.gamma, "coef0": self.spec.coef0}


@dataclass(frozen=True, eq=False)
class EnsembleMap:
    """K maps as one: their features side by side, divided by √K, so that ½‖g − f‖² in this
    space is the mean of the members' ½‖g_k − f_k‖² (and K = 1 is the member itself)."""

    members: tuple[LinearMap | MLPMap | KernelMap, ...]
    kind = "ensemble"

    def __post_init__(self) -> None:
        if not self.members:
            raise ValueError("an ensemble needs at least one member")

    @property
    def out_dim(self) -> int:
        return sum(m.out_dim for m in self.members)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        scale = float(np.sqrt(len(self.members)))
        return torch.cat([m.forward(x) for m in self.members], dim=-1) / scale

    def jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The members' features and Jacobians side by side, divided by √K."""
        parts = [m.jacobian(x) for m in self.members]
        scale = float(np.sqrt(len(self.members)))
        return (np.concatenate([y for y, _ in parts], axis=-1) / scale,
                np.concatenate([J for _, J in parts], axis=1) / scale)

    def to_params(self) -> dict[str, np.ndarray]:
        return {f"m{i}.{name}": a for i, m in enumerate(self.members)
                for name, a in m.to_params().items()}

    def meta(self) -> Meta:
        out: Meta = {"members": len(self.members)}
        for i, m in enumerate(self.members):
            out[f"m{i}.kind"] = m.kind
            out.update({f"m{i}.{k}": v for k, v in m.meta().items()})
        return out


FeatureMap = LinearMap | MLPMap | KernelMap | EnsembleMap


def _member(i: int, mapping: dict) -> dict:
    prefix = f"m{i}."
    return {k[len(prefix):]: v for k, v in mapping.items() if k.startswith(prefix)}


def map_from_params(kind: str, params: dict[str, np.ndarray], meta: Meta) -> FeatureMap:
    """Rebuild a feature map from `to_params()` arrays and its `meta()`."""
    if kind == "ensemble":
        n = int(meta["members"])
        if not 1 <= n <= 64:
            raise ValueError(f"an ensemble of {n} members")
        members = [map_from_params(str(meta[f"m{i}.kind"]), _member(i, params), _member(i, meta))
                   for i in range(n)]
        if any(isinstance(m, EnsembleMap) for m in members):
            raise ValueError("an ensemble's members cannot be ensembles")
        return EnsembleMap(tuple(members))
    p = {k: np.array(v, dtype=np.float64) for k, v in params.items()}  # owned, writable
    if kind == "linear":
        return LinearMap(p["W"], p["b"])
    if kind == "mlp":
        n = int(meta["layers"])
        return MLPMap(tuple(p[f"W{i}"] for i in range(n)), tuple(p[f"b{i}"] for i in range(n)))
    if kind == "kernel":
        spec = KernelSpec(str(meta["kernel"]), float(meta["gamma"]), float(meta["coef0"]))
        return KernelMap(p["basis"], p["coef"], p["col_mean"], float(p["all_mean"][0]), spec)
    raise ValueError(f"unknown feature map kind {kind!r}")
