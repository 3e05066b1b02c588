"""The transfer cost's expansion (value, gradient, Gauss–Newton Hessian) against finite
differences, and the source feature targets."""

import dataclasses

import numpy as np
import pytest
import torch

from common.costs import JacobianResidual, TorchResidual
from common.embedding import (
    EmbeddingConfig,
    TrajKey,
    condition_feature_targets,
    fit_embedding,
    mean_source_features,
    transfer_cost,
)
from common.embedding.ifs import IFSConfig
from common.embedding.registry import METHODS
from common.trajectory import Trajectory

from .synthetic import D_T, two_view_data

SMALL = EmbeddingConfig(ifs=IFSConfig(hidden=(16, 16), feature_dim=4, decoder_hidden=(16,),
                                      epochs=3, batch_size=64))
DX, SLICE = D_T + 3, slice(1, 1 + D_T)   # the agent state sits inside a larger iLQG state


@pytest.fixture(scope="module")
def setup():
    data = two_view_data(conditions=(0, 1), samples=1, T=30)[0]
    rng = np.random.default_rng(0)
    x = rng.normal(size=(6, DX)) * 0.5
    x[:, SLICE] = next(iter(data.target.values()))[:6]
    return data, x


def _traj(x):
    """A trajectory record of the states x (no points, zero actions)."""
    T = len(x)
    return Trajectory(x, np.zeros((T, 1)), np.zeros((T, 0, 3)), np.zeros((T, 0, 3, x.shape[1])),
                      (), condition=0, seed=0)


def cost(emb, x, fbar, w):
    with torch.no_grad():
        r = emb.g(x[:, SLICE]) - fbar
    return 0.5 * w * (r * r).sum(-1)


def fd_jacobian(emb, x, eps=1e-6):
    cols = []
    for i in range(DX):
        dx = np.zeros(DX)
        dx[i] = eps
        cols.append((emb.g((x + dx)[:, SLICE]) - emb.g((x - dx)[:, SLICE])) / (2 * eps))
    return np.stack(cols, axis=-1)   # [T, k, dX]


@pytest.mark.parametrize("method", ["ifs", "kcca-rbf", "cca", "direct"])
def test_gradient_and_gauss_newton_match_finite_differences(setup, method):
    data, x = setup
    emb = fit_embedding(method, data, config=SMALL, seed=1)
    fbar = np.random.default_rng(1).normal(size=(len(x), emb.feature_dim))
    terms = transfer_cost(emb, fbar, SLICE, 2.5).expand(_traj(x))
    np.testing.assert_allclose(terms.l, cost(emb, x, fbar, 2.5), rtol=1e-12)
    eps = 1e-6
    grad = np.stack([(cost(emb, x + eps * e, fbar, 2.5) - cost(emb, x - eps * e, fbar, 2.5))
                     / (2 * eps) for e in np.eye(DX)], axis=-1)
    np.testing.assert_allclose(terms.lx, grad, rtol=1e-5, atol=1e-7)
    J = fd_jacobian(emb, x)
    np.testing.assert_allclose(terms.lxx, 2.5 * np.einsum("tkx,tky->txy", J, J),
                               rtol=1e-5, atol=1e-7)
    assert np.all(terms.lx[:, 0] == 0) and np.all(terms.lxx[:, -1] == 0)


def test_gauss_newton_is_the_hessian_for_a_linear_embedding(setup):
    data, x = setup
    emb = fit_embedding("cca", data, seed=0)
    fbar = np.zeros((len(x), emb.feature_dim))
    idx = np.arange(1, 1 + D_T)   # an index array works as well as a slice
    terms = transfer_cost(emb, fbar, idx).expand(_traj(x))
    eps = 1e-4
    hess = np.stack([np.stack([
        (cost(emb, x + eps * (ei + ej), fbar, 1) - cost(emb, x + eps * (ei - ej), fbar, 1)
         - cost(emb, x - eps * (ei - ej), fbar, 1) + cost(emb, x - eps * (ei + ej), fbar, 1))
        / (4 * eps ** 2) for ej in np.eye(DX)], -1) for ei in np.eye(DX)], -1)
    np.testing.assert_allclose(terms.lxx, hess, rtol=1e-5, atol=1e-6)


def test_no_transfer_gives_zero_terms(setup):
    data, x = setup
    emb = fit_embedding("none", data)
    terms = transfer_cost(emb, np.zeros((len(x), 0)), SLICE).expand(_traj(x))
    assert not terms.l.any() and not terms.lx.any() and not terms.lxx.any()
    assert terms.lxx.shape == (len(x), DX, DX)


def test_source_feature_targets_are_the_per_step_mean(setup):
    data, _ = setup
    emb = fit_embedding("random", data, seed=0)
    trajs = {TrajKey("button", 2, s): np.full((5, 6), float(s)) for s in range(3)}
    trajs[TrajKey("button", 3, 0)] = np.full((5, 6), 100.0)
    fbar = condition_feature_targets(emb, trajs, "button", 2)
    np.testing.assert_allclose(fbar, emb.f(np.full((5, 6), 1.0)), atol=1e-12)  # f is linear
    assert fbar.shape == (5, emb.feature_dim)
    with pytest.raises(ValueError):
        mean_source_features(emb, [np.zeros((5, 6)), np.zeros((4, 6))])


@pytest.mark.parametrize("method", [m for m in METHODS if m != "none"] + ["ifs-ensemble"])
def test_exact_jacobians_equal_autograd(setup, method):
    """Every built-in map's own Jacobian (the transfer cost's fast path) equals forward-mode
    autograd's through the same torch forward."""
    data, x = setup
    members = 2 if method.endswith("-ensemble") else 1
    config = dataclasses.replace(SMALL, members=members)
    emb = fit_embedding(method.removesuffix("-ensemble"), data, config=config, seed=3)
    fbar = np.random.default_rng(2).normal(size=(len(x), emb.feature_dim))
    fast = JacobianResidual(emb.g_jacobian, fbar, SLICE)(_traj(x))
    slow = TorchResidual(emb.g_torch, fbar, SLICE)(_traj(x))
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    assert isinstance(transfer_cost(emb, fbar, SLICE).residual, JacobianResidual)
