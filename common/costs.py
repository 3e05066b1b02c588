"""Costs with their second-order expansion around a recorded trajectory.

Every cost maps a :class:`~common.trajectory.Trajectory` to a :class:`CostExpansion`: the value
``l`` and the derivatives ``l_x, l_u, l_xx, l_uu, l_ux`` at each of the ``T`` steps, evaluated at
the trajectory's own states and actions. The trajectory optimiser turns these into quadratic
models and averages them over samples.

Most task costs are GPS's l1+l2 penalty on a *residual* ``d(x)`` (a state error, a point's offset
from a target, or any differentiable function of the state)::

    l = w_t * (½·l2·Σ wp·d² + l1·√(α + Σ wp·d²))

expanded with Gauss–Newton: the residual's Jacobian ``J`` gives ``l_x = Jᵀ ∂l/∂d`` and
``l_xx = Jᵀ (∂²l/∂d²) J``, dropping the residual's own curvature. ``w_t`` is a time ramp.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from common.trajectory import Trajectory

if TYPE_CHECKING:  # torch loads when a TorchResidual is first evaluated, not with the costs
    import torch

RAMPS = ("constant", "linear", "quadratic", "final_only")


@dataclass(frozen=True)
class CostExpansion:
    """Per-step cost and derivatives: l [T], lx [T,dX], lu [T,dU], lxx [T,dX,dX],
    luu [T,dU,dU], lux [T,dU,dX]."""

    l: np.ndarray
    lx: np.ndarray
    lu: np.ndarray
    lxx: np.ndarray
    luu: np.ndarray
    lux: np.ndarray

    @staticmethod
    def zeros(T: int, dX: int, dU: int) -> CostExpansion:
        """An all-zero expansion of the given sizes."""
        return CostExpansion(
            np.zeros(T), np.zeros((T, dX)), np.zeros((T, dU)),
            np.zeros((T, dX, dX)), np.zeros((T, dU, dU)), np.zeros((T, dU, dX)),
        )

    def __add__(self, other: CostExpansion) -> CostExpansion:
        return CostExpansion(*(a + b for a, b in zip(self._parts(), other._parts(), strict=True)))

    def scaled(self, w: float) -> CostExpansion:
        """This expansion multiplied by ``w``."""
        return CostExpansion(*(w * a for a in self._parts()))

    def _parts(self) -> tuple[np.ndarray, ...]:
        return (self.l, self.lx, self.lu, self.lxx, self.luu, self.lux)

    @property
    def total(self) -> float:
        """Sum of the per-step cost over the episode."""
        return float(self.l.sum())


class Cost(Protocol):
    """Anything that expands around a trajectory."""

    def expand(self, traj: Trajectory) -> CostExpansion:
        """Value and derivatives at each step of ``traj``."""
        ...


def ramp_weights(ramp: str, T: int, final_weight: float = 1.0) -> np.ndarray:
    """Per-step weight multipliers ``[T]`` (GPS's ramp options); the last step gets
    ``final_weight`` times its ramp value."""
    t = np.arange(1, T + 1, dtype=float) / T
    if ramp == "constant":
        w = np.ones(T)
    elif ramp == "linear":
        w = t
    elif ramp == "quadratic":
        w = t**2
    elif ramp == "final_only":
        w = np.zeros(T)
        w[-1] = 1.0
    else:
        raise ValueError(f"unknown ramp {ramp!r}; choose one of {RAMPS}")
    w[-1] *= final_weight
    return w


# ---------------------------------------------------------------------------------------------
# Residuals: d(x) [T, n] and its Jacobian J [T, n, dX].


class Residual(Protocol):
    """A vector function of the state, evaluated along a trajectory with its Jacobian."""

    def __call__(self, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        """Residual ``[T, n]`` and Jacobian ``[T, n, dX]``."""
        ...


@dataclass(frozen=True)
class StateResidual:
    """``x[indices] − target``; ``target`` is ``[n]`` or per step ``[T, n]``."""

    indices: tuple[int, ...]
    target: np.ndarray

    def __call__(self, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        idx = list(self.indices)
        d = traj.X[:, idx] - self.target
        J = np.zeros((traj.T, len(idx), traj.dX))
        J[:, np.arange(len(idx)), idx] = 1.0
        return d, J


@dataclass(frozen=True)
class PointResidual:
    """Offset of a named point from a fixed ``target`` [3], from another named point, or (both
    given) from the other point plus ``target``: ``p − q − target`` keeps the segment ``q → p``
    equal to the vector ``target``, in direction and length."""

    point: str
    target: np.ndarray | None = None
    other: str | None = None
    axes: tuple[int, ...] = (0, 1, 2)

    def __post_init__(self) -> None:
        if self.target is None and self.other is None:
            raise ValueError("give target=, other= or both")

    def __call__(self, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        p, J = traj.point(self.point)
        if self.other is not None:
            q, Jq = traj.point(self.other)
            p, J = p - q, J - Jq
        if self.target is not None:
            p = p - self.target
        ax = list(self.axes)
        return p[:, ax], J[:, ax]


@dataclass(frozen=True)
class JacobianResidual:
    """``fn(x_t[index]) − target_t`` for a function of (part of) the state that returns its own
    Jacobian: ``fn`` maps ``[B, n_in]`` to values ``[B, n]`` and Jacobians ``[B, n, n_in]``
    (a learned feature map's exact derivatives). ``index`` (a slice or index list of x, default
    all of it) picks its input."""

    fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    target: np.ndarray
    index: slice | Sequence[int] | None = None

    def __call__(self, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        cols = _columns(traj, self.index)
        y, J_sub = self.fn(traj.X[:, cols])
        return _scattered(traj, cols, y - self.target, J_sub)


@dataclass(frozen=True)
class TorchResidual:
    """``fn(x_t[index]) − target_t`` for a differentiable torch function of (part of) the state.

    ``fn`` maps a batch ``[B, n_in]`` to ``[B, n]``; ``index`` (a slice or index list of x,
    default all of it) picks its input. The Jacobian comes from forward-mode autograd, one
    tangent per input entry, batched over steps, so its cost grows with ``n_in`` (small: an
    agent state), not with ``n`` (a feature space). Functions that know their own Jacobian
    are faster as a :class:`JacobianResidual`.
    """

    fn: Callable[[torch.Tensor], torch.Tensor]
    target: np.ndarray
    index: slice | Sequence[int] | None = None

    def __call__(self, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
        import torch

        x = torch.as_tensor(traj.X, dtype=torch.float64)
        cols = _columns(traj, self.index)
        y, J_sub = batched_jacobian(self.fn, x[:, cols])
        return _scattered(traj, cols, y - self.target, J_sub)


def _columns(traj: Trajectory, index: slice | Sequence[int] | None) -> np.ndarray:
    """The state columns ``index`` picks (all of them for ``None``)."""
    return np.arange(traj.dX)[slice(None) if index is None else index]


def _scattered(traj: Trajectory, cols: np.ndarray, d: np.ndarray, J_sub: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
    """The residual ``d`` with its Jacobian over the picked columns widened to the full state."""
    J = np.zeros((traj.T, d.shape[1], traj.dX))
    J[:, :, cols] = J_sub
    return d, J


def batched_jacobian(fn: Callable[[torch.Tensor], torch.Tensor], x: torch.Tensor
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``fn(x)`` ``[B, n]`` and its per-row Jacobians ``[B, n, d]`` for a row-wise ``fn`` of
    ``x`` ``[B, d]``: ``d`` forward-mode passes (one per input entry), vectorised by vmap."""
    import torch

    B, d = x.shape
    basis = torch.eye(d, dtype=x.dtype)[:, None, :].expand(d, B, d)

    def tangent(v: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.func.jvp(fn, (x,), (v,))

    ys, jvps = torch.func.vmap(tangent)(basis)
    return ys[0].detach().numpy(), jvps.permute(1, 2, 0).detach().numpy()


# ---------------------------------------------------------------------------------------------
# Costs.


@dataclass(frozen=True)
class L1L2Cost:
    """GPS's l1+l2 penalty on a residual, Gauss–Newton expanded, with a time ramp.

    Attributes:
        residual: what is penalised.
        wp: per-component weights ``[n]`` (or a scalar).
        l1, l2, alpha: the penalty's shape (``l1=0`` gives a plain quadratic).
        ramp: one of ``RAMPS``; final_weight multiplies the last step.
    """

    residual: Residual
    wp: np.ndarray | float = 1.0
    l1: float = 0.0
    l2: float = 1.0
    alpha: float = 1e-5
    ramp: str = "constant"
    final_weight: float = 1.0

    def expand(self, traj: Trajectory) -> CostExpansion:
        d, J = self.residual(traj)
        wt = ramp_weights(self.ramp, traj.T, self.final_weight)
        wp = np.broadcast_to(np.asarray(self.wp, dtype=float), d.shape[1:])
        l, ld, diag, rank1, wd = _l1l2(d, wp, self.l1, self.l2, self.alpha)
        out = CostExpansion.zeros(traj.T, traj.dX, traj.dU)
        lx = np.einsum("tnx,tn->tx", J, ld)
        # Jᵀ ldd J with ldd = diag(diag_t) − rank1_t·wd wdᵀ: O(T n d²), no [T, n, n] array.
        Jt = np.swapaxes(J, 1, 2)
        lxx = Jt @ (diag[:, :, None] * J)
        if self.l1:
            Jwd = np.einsum("tnx,tn->tx", J, wd)
            lxx -= rank1[:, None, None] * (Jwd[:, :, None] * Jwd[:, None, :])
        return CostExpansion(wt * l, wt[:, None] * lx, out.lu,
                             wt[:, None, None] * lxx, out.luu, out.lux)


def _l1l2(
    d: np.ndarray, wp: np.ndarray, l1: float, l2: float, alpha: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Value [T] and gradient [T,n] of the l1+l2 penalty in the residual, and its Hessian
    ``diag(diag_t) − rank1_t·wd_t wd_tᵀ`` as ``diag`` [T,n], ``rank1`` [T] and ``wd`` [T,n]."""
    wd = wp * d
    sq = np.sum(wd * d, axis=1)
    root = np.sqrt(alpha + sq)
    l = 0.5 * l2 * sq + l1 * root
    ld = l2 * wd + l1 * wd / root[:, None]
    diag = (l2 + l1 / root)[:, None] * wp
    return l, ld, diag, l1 / root**3, wd


@dataclass(frozen=True)
class ActionCost:
    """``½ Σ wu·u²`` at every step (torque penalty)."""

    wu: np.ndarray | float = 1e-3

    def expand(self, traj: Trajectory) -> CostExpansion:
        wu = np.broadcast_to(np.asarray(self.wu, dtype=float), (traj.dU,))
        out = CostExpansion.zeros(traj.T, traj.dX, traj.dU)
        luu = np.broadcast_to(np.diag(wu), (traj.T, traj.dU, traj.dU)).copy()
        return CostExpansion(0.5 * np.sum(wu * traj.U**2, axis=1), out.lx, wu * traj.U,
                             out.lxx, luu, out.lux)


@dataclass(frozen=True)
class SumCost:
    """A weighted sum of costs."""

    costs: Sequence[Cost]
    weights: Sequence[float] = field(default=())

    def expand(self, traj: Trajectory) -> CostExpansion:
        weights = self.weights or [1.0] * len(self.costs)
        if len(weights) != len(self.costs):
            raise ValueError("one weight per cost")
        total = CostExpansion.zeros(traj.T, traj.dX, traj.dU)
        for w, c in zip(weights, self.costs, strict=True):
            total = total + c.expand(traj).scaled(w)
        return total
