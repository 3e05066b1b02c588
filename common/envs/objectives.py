"""Task costs and success tests, built from the terms in :mod:`common.envs.tasks` with the
cost classes of :mod:`common.costs` (nothing here re-implements a penalty).

Every term is GPS's l1+l2 penalty (``l1 = 1``, ``l2 = 10``, ``α = 1e-5``) times its weight, at
every step of its window; the cost adds ``½·w_u·‖u‖²`` (``w_u = ACTION_WEIGHT`` by default).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from common.costs import (
    ActionCost,
    Cost,
    CostExpansion,
    L1L2Cost,
    PointResidual,
    StateResidual,
    SumCost,
)
from common.envs.tasks import JointSuccess, JointTerm, OffsetTerm, PointSuccess, Term
from common.trajectory import Trajectory

L1, L2, ALPHA = 1.0, 10.0, 1e-5
ACTION_WEIGHT = 1e-2


def window_weights(window: tuple[float, float], T: int) -> np.ndarray:
    """``[T]`` mask, 1 at the steps ``t`` with ``start ≤ t/T < end``."""
    frac = np.arange(T) / T
    return ((frac >= window[0]) & (frac < window[1])).astype(float)


@dataclass(frozen=True)
class WindowedCost:
    """``inner`` switched on only during ``window`` (fractions of the episode): a via point."""

    inner: Cost
    window: tuple[float, float]

    def expand(self, traj: Trajectory) -> CostExpansion:
        e = self.inner.expand(traj)
        w = window_weights(self.window, traj.T)
        return CostExpansion(w * e.l, w[:, None] * e.lx, w[:, None] * e.lu,
                             w[:, None, None] * e.lxx, w[:, None, None] * e.luu,
                             w[:, None, None] * e.lux)


def term_residual(term: Term, markers: Mapping[str, np.ndarray],
                  joint_index: Mapping[str, int]) -> StateResidual | PointResidual:
    """The residual one term penalises."""
    if isinstance(term, JointTerm):
        return StateResidual((joint_index[term.joint],), np.array([term.goal]))
    if isinstance(term, OffsetTerm):
        segment = markers[term.marker] - markers[term.marker_base]
        return PointResidual(term.point, target=segment, other=term.base)
    if term.moving:
        return PointResidual(term.point, other=term.marker)
    return PointResidual(term.point, target=markers[term.marker])


def term_cost(term: Term, markers: Mapping[str, np.ndarray],
              joint_index: Mapping[str, int]) -> Cost:
    """One term as an (unweighted) l1+l2 cost."""
    cost = L1L2Cost(term_residual(term, markers, joint_index), l1=L1, l2=L2, alpha=ALPHA,
                    final_weight=term.final)
    return cost if term.window == (0.0, 1.0) else WindowedCost(cost, term.window)


def build_cost(terms: tuple[Term, ...], markers: Mapping[str, np.ndarray],
               joint_index: Mapping[str, int], action_weight: float = ACTION_WEIGHT) -> Cost:
    """The weighted sum of ``terms`` plus the action penalty."""
    costs = [term_cost(t, markers, joint_index) for t in terms]
    weights = [t.weight for t in terms]
    if action_weight > 0:
        costs.append(ActionCost(action_weight))
        weights.append(1.0)
    return SumCost(tuple(costs), tuple(weights))


def succeeded(test: PointSuccess | JointSuccess, traj: Trajectory,
              markers: Mapping[str, np.ndarray], joint_index: Mapping[str, int]) -> bool:
    """Whether the episode's last state passes ``test``."""
    if isinstance(test, JointSuccess):
        return bool(abs(traj.X[-1, joint_index[test.joint]] - test.goal) < test.tol)
    p = traj.point(test.point)[0][-1]
    return bool(np.linalg.norm(p - markers[test.marker]) < test.tol)
