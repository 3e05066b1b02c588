"""What the target needs from an embedding to follow the source (paper §4, DESIGN §3.3).

The target's per-step feature goal f̄_t is the mean of f over the source's test-task trajectories
of one condition; its transfer cost l_t = ½ α ‖g(x_t) − f̄_t‖² is a cost of the full state
whose expansion (the Jacobian J_t of g, Gauss–Newton: l_x = α Jᵀ(g − f̄), l_xx = α JᵀJ) is
:class:`common.costs.JacobianResidual`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from common.costs import (
    JacobianResidual,
    L1L2Cost,
    StateResidual,
    TorchResidual,
    batched_jacobian,
)
from common.embedding.data import TrajKey
from common.embedding.embedding import Embedding

StateIndex = slice | Sequence[int] | np.ndarray


def mean_source_features(emb: Embedding, trajectories: Sequence[np.ndarray]) -> np.ndarray:
    """f̄ [T, k]: mean over trajectories (each [T, d_S], equal T) of f at each time step."""
    lengths = {len(t) for t in trajectories}
    if len(lengths) != 1:
        raise ValueError(f"need trajectories of one length, got lengths {sorted(lengths)}")
    return np.mean([emb.f(t) for t in trajectories], axis=0)


def condition_feature_targets(emb: Embedding, trajectories: Mapping[TrajKey, np.ndarray],
                              task: str, condition: int) -> np.ndarray:
    """f̄ [T, k] over the source trajectories of one task and condition."""
    chosen = [v for k, v in trajectories.items() if k.task == task and k.condition == condition]
    if not chosen:
        raise ValueError(f"no source trajectories of task {task!r}, condition {condition}")
    return mean_source_features(emb, chosen)


def transfer_cost(emb: Embedding, fbar: np.ndarray, state_index: StateIndex,
                  weight: float = 1.0) -> L1L2Cost:
    """The transfer cost l_t = ½ weight ‖g(x_t[state_index]) − f̄_t‖² as a cost of the full
    iLQG state, Gauss–Newton expanded: with the embedding's own exact Jacobians
    (``g_jacobian``, :class:`common.costs.JacobianResidual`) where it has them, else by
    batched autograd (:class:`common.costs.TorchResidual`).

    `state_index` picks the agent state s_r (g's input) out of the full state; the other
    entries of l_x and l_xx are zero.
    """
    index = state_index if isinstance(state_index, slice) else list(state_index)
    fbar = np.asarray(fbar, dtype=np.float64)
    if hasattr(emb, "g_jacobian"):  # exact numpy Jacobians (every built-in method)
        return L1L2Cost(JacobianResidual(emb.g_jacobian, fbar, index), wp=weight)
    return L1L2Cost(TorchResidual(emb.g_torch, fbar, index), wp=weight)


def feature_cost(fbar: np.ndarray, feature_index: slice, weight: float = 1.0) -> L1L2Cost:
    """The transfer cost l_t = ½ weight ‖x_t[feature_index] − f̄_t‖² when the features are part
    of the iLQG state (the image experiment: g of each step's frame, appended to the robot's
    state): exactly quadratic, its expansion exact."""
    indices = tuple(range(feature_index.start, feature_index.stop))
    return L1L2Cost(StateResidual(indices, np.asarray(fbar, dtype=np.float64)), wp=weight)


def g_and_jacobian(emb: Embedding, s_T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """g of target states ``[B, d_T]`` and its Jacobians ``[B, k, d_T]``: the embedding's own
    ``g_jacobian`` where it has one, else forward-mode autograd of ``g_torch``."""
    if hasattr(emb, "g_jacobian"):
        return emb.g_jacobian(s_T)
    import torch

    return batched_jacobian(emb.g_torch, torch.as_tensor(s_T, dtype=torch.float64))


def decode_states(emb: Embedding, fbar: np.ndarray, start: np.ndarray, scale: np.ndarray,
                  iterations: int = 20, damping: float = 1e-2) -> np.ndarray:
    """The target agent states ``[T, d_T]`` whose features follow f̄ ``[T, k]``: g read
    backwards by Levenberg–Marquardt, step by step along the demonstration, each step from the
    last one's state (the first from ``start`` ``[d_T]``, the target's initial agent state), so
    the states make a path rather than jump between states of like features. Each move is
    damped by ``damping`` in units of ``scale`` ``[d_T]`` (the states' spread): where g is flat
    or not injective, the states stay where they were. Works for every method with a
    differentiable g, so every transfer gets the same informed start
    (``common.trajopt.algorithm.tracking_policy``)."""
    fbar = np.asarray(fbar, dtype=np.float64)
    damp = damping * np.diag(1.0 / np.asarray(scale, dtype=np.float64) ** 2)
    s = np.asarray(start, dtype=np.float64)[None]
    out = np.empty((len(fbar), s.shape[1]))
    for t, goal in enumerate(fbar):
        for _ in range(iterations):
            y, J = g_and_jacobian(emb, s)
            s = s - np.linalg.solve(J[0].T @ J[0] + damp, J[0].T @ (y[0] - goal))[None]
        out[t] = s[0]
    return out
