"""An ensemble of K fits: its transfer cost is the mean of the members', member k is the fit
with seed + 1000·k, K = 1 is the plain fit, and it survives plain arrays and the wire."""

from dataclasses import replace

import numpy as np
import pytest

from common.embedding import embedding_from_params, fit_embedding, fit_embedding_logged
from common.embedding.factory import MEMBER_SEED_STRIDE
from common.embedding.maps import EnsembleMap

from .synthetic import stack, two_view_data
from .test_methods import SMALL

K = 3


@pytest.fixture(scope="module")
def data():
    return two_view_data(conditions=(0, 1), samples=1, T=30)[0]


@pytest.fixture(scope="module")
def members(data):
    return [fit_embedding("ifs", data, config=SMALL, seed=4 + MEMBER_SEED_STRIDE * k)
            for k in range(K)]


@pytest.fixture(scope="module")
def ens(data):
    return fit_embedding("ifs", data, config=replace(SMALL, members=K), seed=4)


def test_the_ensemble_cost_is_the_mean_of_the_members(data, members, ens):
    xs, xt = stack(data.source)[:20], stack(data.target)[20:40]   # unpaired on purpose
    cost = lambda e: 0.5 * ((e.g(xt) - e.f(xs)) ** 2).sum(-1)  # noqa: E731
    assert ens.feature_dim == K * members[0].feature_dim
    mean = np.mean([cost(m) for m in members], axis=0)
    np.testing.assert_allclose(cost(ens), mean, rtol=1e-10)
    assert not np.allclose(cost(members[0]), cost(members[1]))   # the seeds differ


def test_one_member_is_the_plain_fit(data):
    one = fit_embedding_logged("ifs", data, config=replace(SMALL, members=1), seed=4)
    plain = fit_embedding_logged("ifs", data, config=SMALL, seed=4)
    assert one.embedding.meta == plain.embedding.meta
    assert one.embedding.map_S.kind == "mlp"
    xs = stack(data.source)
    np.testing.assert_array_equal(one.embedding.f(xs), plain.embedding.f(xs))


def test_none_stays_featureless(data):
    emb = fit_embedding("none", data, config=replace(SMALL, members=K))
    assert emb.feature_dim == 0


@pytest.mark.parametrize("method", ["cca", "direct", "kcca-rbf"])
def test_other_methods_ensemble_too(data, method):
    emb = fit_embedding(method, data, config=replace(SMALL, members=2), seed=1)
    single = fit_embedding(method, data, config=SMALL, seed=1)
    assert isinstance(emb.map_S, EnsembleMap) and emb.feature_dim == 2 * single.feature_dim
    xs = stack(data.source)[:5]
    np.testing.assert_allclose(emb.f(xs)[:, :single.feature_dim], single.f(xs) / np.sqrt(2))


def test_round_trip_through_plain_arrays(data, ens):
    params, meta = ens.to_params(), ens.meta
    assert meta["S.members"] == K and meta["S.m2.kind"] == "mlp"
    back = embedding_from_params({k: {n: a.copy() for n, a in p.items()}
                                  for k, p in params.items()}, dict(meta))
    xs, xt = stack(data.source), stack(data.target)
    np.testing.assert_array_equal(back.f(xs), ens.f(xs))
    np.testing.assert_array_equal(back.g(xt), ens.g(xt))
    assert back.meta == meta


@pytest.mark.parametrize("change", [{"S.members": 0}, {"S.members": 4}, {"T.m1.kind": "nope"},
                                    {"S.m0.kind": "ensemble"}])
def test_a_malformed_ensemble_is_refused(ens, change):
    meta = {**ens.meta, **change}
    with pytest.raises((ValueError, KeyError)):
        embedding_from_params(ens.to_params(), meta)


def test_members_below_one_are_refused(data):
    with pytest.raises(ValueError, match="members"):
        fit_embedding("ifs", data, config=replace(SMALL, members=0))
