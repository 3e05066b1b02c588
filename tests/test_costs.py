"""The cost expansions against finite differences."""

import numpy as np
import pytest
import torch

from common.costs import (
    ActionCost,
    L1L2Cost,
    PointResidual,
    StateResidual,
    SumCost,
    TorchResidual,
    ramp_weights,
)
from common.trajectory import Trajectory

T, dX, dU = 4, 3, 2


def _points(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two nonlinear 'sites' of the state, with exact Jacobians."""
    x0, x1, x2 = X[:, 0], X[:, 1], X[:, 2]
    p = np.stack([np.sin(x0), np.cos(x1), x0 * x2], axis=1)
    q = np.stack([x1, x2**2, np.zeros_like(x0)], axis=1)
    Jp = np.zeros((len(X), 3, dX))
    Jp[:, 0, 0] = np.cos(x0)
    Jp[:, 1, 1] = -np.sin(x1)
    Jp[:, 2, 0], Jp[:, 2, 2] = x2, x0
    Jq = np.zeros((len(X), 3, dX))
    Jq[:, 0, 1] = 1.0
    Jq[:, 1, 2] = 2 * x2
    return np.stack([p, q], axis=1), np.stack([Jp, Jq], axis=1)


def _traj(X: np.ndarray, U: np.ndarray) -> Trajectory:
    pts, jac = _points(X)
    return Trajectory(X, U, pts, jac, ("ee", "obj"), condition=0, seed=0)


def _fd_grad(cost, X, U, eps=1e-6):
    gx, gu = np.zeros_like(X), np.zeros_like(U)
    for arr, g in ((X, gx), (U, gu)):
        for idx in np.ndindex(arr.shape):
            a = arr.copy()
            a[idx] += eps
            hi = cost.expand(_traj(*((a, U) if arr is X else (X, a)))).l[idx[0]]
            a[idx] -= 2 * eps
            lo = cost.expand(_traj(*((a, U) if arr is X else (X, a)))).l[idx[0]]
            g[idx] = (hi - lo) / (2 * eps)
    return gx, gu


COSTS = {
    "state_l2": L1L2Cost(StateResidual((0, 2), np.array([0.3, -0.2])), wp=np.array([2.0, 0.5])),
    "state_l1l2_ramp": L1L2Cost(StateResidual((1,), np.array([0.1])), l1=1.0, l2=0.5,
                                alpha=1e-2, ramp="quadratic", final_weight=3.0),
    "point_target": L1L2Cost(PointResidual("ee", target=np.array([0.2, 0.1, 0.0])), l1=0.7),
    "point_point": L1L2Cost(PointResidual("ee", other="obj", axes=(0, 1)), ramp="linear"),
    "point_offset": L1L2Cost(PointResidual("ee", other="obj", target=np.array([0.1, 0.0, 0.2]))),
    "torch": L1L2Cost(TorchResidual(lambda x: torch.tanh(x[:, :2] * x[:, 2:3]),
                                    np.array([0.1, -0.1])), l1=0.3),
    "action": ActionCost(np.array([0.1, 0.4])),
}


@pytest.mark.parametrize("name", sorted(COSTS))
def test_gradient_matches_finite_differences(name):
    rng = np.random.default_rng(0)
    X, U = rng.normal(size=(T, dX)), rng.normal(size=(T, dU))
    cost = COSTS[name]
    exp = cost.expand(_traj(X, U))
    gx, gu = _fd_grad(cost, X, U)
    np.testing.assert_allclose(exp.lx, gx, atol=1e-6, rtol=1e-5)
    np.testing.assert_allclose(exp.lu, gu, atol=1e-6, rtol=1e-5)


@pytest.mark.parametrize("name", ["state_l2", "state_l1l2_ramp", "action"])
def test_hessian_exact_for_linear_residuals(name):
    """Gauss–Newton is exact when the residual is linear in x: compare with FD of lx."""
    rng = np.random.default_rng(1)
    X, U = rng.normal(size=(T, dX)), rng.normal(size=(T, dU))
    cost, eps = COSTS[name], 1e-6
    exp = cost.expand(_traj(X, U))
    for i in range(dX):
        a, b = X.copy(), X.copy()
        a[:, i] += eps
        b[:, i] -= eps
        col = (cost.expand(_traj(a, U)).lx - cost.expand(_traj(b, U)).lx) / (2 * eps)
        np.testing.assert_allclose(exp.lxx[:, :, i], col, atol=1e-5)
    for i in range(dU):
        a, b = U.copy(), U.copy()
        a[:, i] += eps
        b[:, i] -= eps
        col = (cost.expand(_traj(X, a)).lu - cost.expand(_traj(X, b)).lu) / (2 * eps)
        np.testing.assert_allclose(exp.luu[:, :, i], col, atol=1e-5)


def test_gauss_newton_hessian_is_psd():
    rng = np.random.default_rng(2)
    exp = COSTS["point_target"].expand(_traj(rng.normal(size=(T, dX)), rng.normal(size=(T, dU))))
    assert np.all(np.linalg.eigvalsh(exp.lxx) > -1e-9)


def test_sum_and_ramps():
    rng = np.random.default_rng(3)
    tr = _traj(rng.normal(size=(T, dX)), rng.normal(size=(T, dU)))
    a, b = COSTS["state_l2"], COSTS["action"]
    s = SumCost([a, b], [2.0, 0.5]).expand(tr)
    np.testing.assert_allclose(s.l, 2 * a.expand(tr).l + 0.5 * b.expand(tr).l)
    np.testing.assert_allclose(ramp_weights("final_only", 4, 5.0), [0, 0, 0, 5.0])
    np.testing.assert_allclose(ramp_weights("linear", 4), [0.25, 0.5, 0.75, 1.0])
    with pytest.raises(ValueError, match="unknown ramp"):
        ramp_weights("cubic", 4)


def test_point_residual_needs_a_target_or_another_point():
    with pytest.raises(ValueError, match="target=, other= or both"):
        PointResidual("ee")
