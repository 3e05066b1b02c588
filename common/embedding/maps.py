"""Feature maps from a normalised state to features, as plain arrays with a torch forward.

Every embedding method ends up as one of these on each side (after the `Normalizer`): a linear
projection (random, CCA, UMA, identity, none), an MLP (the paper's f and g, direct mapping), a
kernel expansion over a training subsample (kernel CCA), a convolutional net ending in a
spatial softmax (the paper's f = g on camera frames, §5.4), or an ensemble of several fits of
one method. Weights are float64 numpy arrays; the
forward casts them to the input tensor's dtype, so float64 inputs give float64 Jacobians (the
conv map computes a float64 input in float32, for speed, and returns float64).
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

    def linear_equivalent(self) -> LinearMap:
        """The same map as ``x W + b`` (a linear kernel only): [d, k] weights instead of the
        [n, d] basis, far smaller where d is large (pixels)."""
        if self.spec.kind != "linear":
            raise ValueError(f"only a linear kernel's map is linear, not a {self.spec.kind!r} one")
        ones = self.coef.sum(0)
        W = self.basis.T @ self.coef - np.outer(self.basis.mean(0), ones)
        return LinearMap(W, self.all_mean * ones - self.col_mean @ self.coef)


def spatial_softmax(h: torch.Tensor) -> torch.Tensor:
    """Feature points of maps ``h [N, K, H, W]``: each channel's softmax over its positions, and
    the expected (x, y) under it, x the column and y the row coordinate of the cells' centres
    in image units, in (−0.5, 0.5) (−0.5: the left / top edge). Returns ``[N, 2K]`` as
    (x_0, y_0, x_1, y_1, ...)."""
    n, k, rows, cols = h.shape
    p = torch.softmax(h.reshape(n, k, rows * cols), dim=-1).reshape(n, k, rows, cols)
    xs = (torch.arange(cols, dtype=h.dtype, device=h.device) + 0.5) / cols - 0.5
    ys = (torch.arange(rows, dtype=h.dtype, device=h.device) + 0.5) / rows - 0.5
    ex = (p.sum(2) * xs).sum(-1)
    ey = (p.sum(3) * ys).sum(-1)
    return torch.stack([ex, ey], dim=-1).reshape(n, 2 * k)


def conv_forward(weights: Sequence[torch.Tensor], biases: Sequence[torch.Tensor],
                 gains: Sequence[torch.Tensor], shifts: Sequence[torch.Tensor],
                 x: torch.Tensor, height: int, width: int, stride: int) -> torch.Tensor:
    """Normalised frames ``x [..., height·width·3]`` (row-major H, W, C) → feature points
    ``[..., 2K]``: 'same'-padded convolutions (the first with `stride`), each but the last
    followed by a layer norm over (C, H, W) with per-channel gain and shift, and a ReLU; then
    :func:`spatial_softmax`. Shared by training and inference."""
    lead = x.shape[:-1]
    h = x.reshape(-1, height, width, 3).permute(0, 3, 1, 2)
    last = len(weights) - 1
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        h = torch.nn.functional.conv2d(h, w, b, stride=stride if i == 0 else 1,
                                       padding=w.shape[-1] // 2)
        if i < last:
            h = torch.relu(torch.nn.functional.group_norm(h, 1, gains[i], shifts[i]))
    return spatial_softmax(h).reshape(*lead, -1)


def init_conv(channels: Sequence[int], kernel_size: int, generator: torch.Generator
              ) -> tuple[list[torch.Tensor], ...]:
    """Weights ``[out, in, k, k]`` and biases Uniform(±1/√fan_in) (PyTorch's Conv2d default),
    layer-norm gains 1 and shifts 0 for every layer but the last; float32, trainable."""
    weights, biases = [], []
    for c_in, c_out in zip(channels[:-1], channels[1:], strict=True):
        bound = 1.0 / np.sqrt(c_in * kernel_size * kernel_size)
        shape = (c_out, c_in, kernel_size, kernel_size)
        weights.append(((torch.rand(shape, generator=generator) * 2 - 1) * bound).requires_grad_())
        biases.append(((torch.rand(c_out, generator=generator) * 2 - 1) * bound).requires_grad_())
    gains = [torch.ones(c).requires_grad_() for c in channels[1:-1]]
    shifts = [torch.zeros(c).requires_grad_() for c in channels[1:-1]]
    return weights, biases, gains, shifts


@dataclass(frozen=True, eq=False)
class ConvMap:
    """Camera frame → feature points (:func:`conv_forward`): the input is a normalised frame
    flattened row-major as ``[..., height·width·3]``, the output the expected (x, y) image
    coordinates of each last-layer channel, 2K features in (−0.5, 0.5). weights[i] is
    ``[out, in, k, k]``; gains and shifts are the layer norms' (one fewer than the layers)."""

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    gains: tuple[np.ndarray, ...]
    shifts: tuple[np.ndarray, ...]
    height: int
    width: int
    stride: int = 1
    kind = "conv"

    def __post_init__(self) -> None:
        n = len(self.weights)
        if n < 1 or len(self.biases) != n or len(self.gains) != n - 1 or len(self.shifts) != n - 1:
            raise ValueError(f"a conv map of {n} layers needs {n} biases and {n - 1} gains and "
                             f"shifts, got {len(self.biases)}, {len(self.gains)}, "
                             f"{len(self.shifts)}")
        if self.weights[0].shape[1] != 3 or self.height < 1 or self.width < 1 or self.stride < 1:
            raise ValueError(f"need RGB input, a positive image size and stride: "
                             f"{self.weights[0].shape}, {self.height}×{self.width}, "
                             f"stride {self.stride}")

    @staticmethod
    def from_tensors(weights: Sequence[torch.Tensor], biases: Sequence[torch.Tensor],
                     gains: Sequence[torch.Tensor], shifts: Sequence[torch.Tensor],
                     height: int, width: int, stride: int) -> ConvMap:
        as_np = lambda ts: tuple(t.detach().double().numpy().copy() for t in ts)  # noqa: E731
        return ConvMap(as_np(weights), as_np(biases), as_np(gains), as_np(shifts), height, width,
                       stride)

    @property
    def in_dim(self) -> int:
        return self.height * self.width * 3

    @property
    def out_dim(self) -> int:
        return 2 * int(self.weights[-1].shape[0])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Feature points of frames ``x [..., H·W·3]`` in x's dtype, computed in float32 for a
        float64 x: CPU convolutions in float64 are about 14 times slower (10 against 0.7 ms a
        64 px frame), and float32 rounding of points in (−0.5, 0.5) is ~1e-7 (differentiable
        through the casts)."""
        z = x.to(torch.float32) if x.dtype == torch.float64 else x
        cast = lambda arrays: [_t(a, z) for a in arrays]  # noqa: E731
        return conv_forward(cast(self.weights), cast(self.biases), cast(self.gains),
                            cast(self.shifts), z, self.height, self.width, self.stride).to(x.dtype)

    def jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Features ``[B, 2K]`` and Jacobians ``[B, 2K, H·W·3]`` by reverse-mode autograd, one
        frame at a time (2K backward passes each; the image transfer cost is quadratic in the
        feature points themselves and does not need them)."""
        xt = torch.as_tensor(x, dtype=torch.float64)
        ys, Js = [], []
        for row in xt:
            ys.append(self.forward(row).detach().numpy())
            Js.append(torch.autograd.functional.jacobian(self.forward, row).numpy())
        return np.stack(ys), np.stack(Js)

    def to_params(self) -> dict[str, np.ndarray]:
        out = {f"W{i}": w for i, w in enumerate(self.weights)}
        out.update({f"b{i}": b for i, b in enumerate(self.biases)})
        out.update({f"gain{i}": g for i, g in enumerate(self.gains)})
        out.update({f"shift{i}": s for i, s in enumerate(self.shifts)})
        return out

    def meta(self) -> Meta:
        return {"layers": len(self.weights), "height": self.height, "width": self.width,
                "stride": self.stride}


@dataclass(frozen=True, eq=False)
class EnsembleMap:
    """K maps as one: their features side by side, divided by √K, so that ½‖g − f‖² in this
    space is the mean of the members' ½‖g_k − f_k‖² (and K = 1 is the member itself)."""

    members: tuple[LinearMap | MLPMap | KernelMap | ConvMap, ...]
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


FeatureMap = LinearMap | MLPMap | KernelMap | ConvMap | EnsembleMap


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
    if kind == "conv":
        n = int(meta["layers"])
        if not 1 <= n <= 16:
            raise ValueError(f"a conv map of {n} layers")
        pick = lambda name, m: tuple(p[f"{name}{i}"] for i in range(m))  # noqa: E731
        return ConvMap(pick("W", n), pick("b", n), pick("gain", n - 1), pick("shift", n - 1),
                       int(meta["height"]), int(meta["width"]), int(meta["stride"]))
    raise ValueError(f"unknown feature map kind {kind!r}")
