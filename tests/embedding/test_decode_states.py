"""g read backwards (``decode_states``): the target states whose features follow f̄, the start
of the decoded initial policy."""

from __future__ import annotations

import numpy as np
import torch

from common.embedding import MappedEmbedding, Normalizer, decode_states
from common.embedding.maps import LinearMap, MLPMap

D = 4


def _embedding(map_T, rng) -> MappedEmbedding:
    norm = Normalizer(rng.standard_normal(D), rng.uniform(0.5, 2.0, D))
    return MappedEmbedding("test", norm, map_T, norm, map_T)


def _path(rng, T: int = 30) -> np.ndarray:
    """A smooth target state path [T, D]."""
    t = np.linspace(0, 1, T)[:, None]
    return np.sin(2 * t * rng.uniform(0.5, 1.5, D)) + rng.standard_normal(D) * 0.1


def test_an_invertible_linear_g_gives_the_states_back():
    rng = np.random.default_rng(0)
    W = rng.standard_normal((D, D)) + 3 * np.eye(D)
    emb = _embedding(LinearMap(W, rng.standard_normal(D)), rng)
    S = _path(rng)
    got = decode_states(emb, emb.g(S), S[0] + 0.5, emb.norm_T.std)
    np.testing.assert_allclose(got, S, atol=1e-8)


def test_an_mlp_g_is_followed_along_the_path():
    rng = np.random.default_rng(1)
    sizes = (D, 16, 16, 8)
    weights = tuple(rng.standard_normal((a, b)) / np.sqrt(a)
                    for a, b in zip(sizes, sizes[1:], strict=False))
    biases = tuple(0.1 * rng.standard_normal(b) for b in sizes[1:])
    emb = _embedding(MLPMap(weights, biases), rng)
    S = _path(rng)
    fbar = emb.g(S)
    got = decode_states(emb, fbar, S[0], emb.norm_T.std)
    spread = np.linalg.norm(fbar - fbar.mean(0), axis=1).mean()
    assert np.linalg.norm(emb.g(got) - fbar, axis=1).max() < 0.02 * spread
    assert np.abs(got - S).max() < 0.1   # the path itself, not states of like features


def test_what_g_does_not_see_stays_at_the_start():
    rng = np.random.default_rng(2)
    emb = _embedding(LinearMap(np.eye(D)[:, :2], np.zeros(2)), rng)   # g sees dims 0 and 1
    S = _path(rng)
    start = rng.standard_normal(D)
    got = decode_states(emb, emb.g(S), start, emb.norm_T.std)
    np.testing.assert_allclose(got[:, :2], S[:, :2], atol=1e-8)
    np.testing.assert_allclose(got[:, 2:], np.broadcast_to(start[2:], (len(S), 2)))


class _TorchOnly:
    """An embedding (a plugin's, say) with g in torch and no Jacobian of its own."""

    def __init__(self, emb: MappedEmbedding) -> None:
        self.g_torch = emb.g_torch


def test_a_g_without_its_own_jacobian_is_read_backwards_by_autograd():
    rng = np.random.default_rng(3)
    W = rng.standard_normal((D, 6))
    emb = _embedding(LinearMap(W, np.zeros(6)), rng)
    S = _path(rng)
    fbar = emb.g(S)
    exact = decode_states(emb, fbar, S[0], emb.norm_T.std, iterations=5)
    by_autograd = decode_states(_TorchOnly(emb), fbar, S[0], emb.norm_T.std, iterations=5)
    np.testing.assert_allclose(by_autograd, exact, atol=1e-10)
    assert torch.is_tensor(emb.g_torch(torch.zeros(1, D, dtype=torch.float64)))
