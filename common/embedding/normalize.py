"""Per-dimension state normalisation, fitted on the proxy data and stored with the model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from common.embedding.registry import check_velocity_weight

DEFAULT_STD_FLOOR = 1e-3


@dataclass(frozen=True, eq=False)
class Normalizer:
    """z = (x − mean) / std per dimension; `std` is floored so constant dimensions stay finite."""

    mean: np.ndarray
    std: np.ndarray

    @staticmethod
    def fit(states: np.ndarray, std_floor: float = DEFAULT_STD_FLOOR,
            velocity_weight: float = 1.0) -> Normalizer:
        """Fit on agent states [N, d]; `std_floor` is absolute, in the state's own units.

        `velocity_weight` W (0 < W ≤ 1) divides the std of the second half of the dimensions
        (every agent state is positions first, velocities second, in equal halves) by W, so
        that after normalisation the velocities vary W times as much as the positions:
        W times as loud in a network's first layer, weighing W² in a reconstruction loss.
        W = 1 is the plain per-dimension normalisation.
        """
        check_velocity_weight(velocity_weight)
        x = np.asarray(states, dtype=np.float64)
        if velocity_weight != 1.0 and x.shape[-1] % 2:
            raise ValueError(f"an agent state has positions and velocities in equal halves; "
                             f"got {x.shape[-1]} dimensions")
        std = np.maximum(x.std(axis=0), std_floor)
        std[x.shape[-1] // 2:] /= velocity_weight
        return Normalizer(x.mean(axis=0), std)

    @property
    def dim(self) -> int:
        return int(self.mean.shape[0])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return (np.asarray(x, dtype=np.float64) - self.mean) / self.std

    def torch(self, x: torch.Tensor) -> torch.Tensor:
        """The same map on a tensor [..., d], differentiable, in the tensor's dtype."""
        mean = torch.as_tensor(self.mean, dtype=x.dtype, device=x.device)
        std = torch.as_tensor(self.std, dtype=x.dtype, device=x.device)
        return (x - mean) / std

    def to_params(self) -> dict[str, np.ndarray]:
        return {"mean": self.mean.copy(), "std": self.std.copy()}

    @staticmethod
    def from_params(params: dict[str, np.ndarray]) -> Normalizer:
        as_f64 = lambda a: np.array(a, dtype=np.float64)  # noqa: E731
        return Normalizer(as_f64(params["mean"]), as_f64(params["std"]))

    @staticmethod
    def identity(dim: int) -> Normalizer:
        return Normalizer(np.zeros(dim), np.ones(dim))
