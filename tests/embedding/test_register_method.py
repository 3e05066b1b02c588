"""A registered embedding method: fitted through the one entry point, refused when its name is
bad or taken, and its embedding travels as plain arrays like the built-in ones."""

from __future__ import annotations

import numpy as np
import pytest

from common.embedding import (
    METHODS,
    FitResult,
    MappedEmbedding,
    embedding_from_params,
    fit_embedding,
    fit_embedding_em,
    method_names,
    register_method,
    registry,
    time_pairing,
)
from common.embedding.maps import LinearMap
from common.run.experiment import METHOD_CHOICES, RunConfig

from .synthetic import D_S, two_view_data


def _first_two(dim: int) -> LinearMap:
    return LinearMap(np.eye(dim)[:, :2], np.zeros(2))


def _first_dims(data, pairing, config, seed, norms) -> FitResult:
    """f and g: the first two normalised state dimensions of each side."""
    emb = MappedEmbedding("first-dims", norms[0], _first_two(norms[0].dim), norms[1],
                          _first_two(norms[1].dim), {"pairing_version": pairing.version})
    return FitResult(emb, pairing, (), {})


@pytest.fixture(scope="module")
def data():
    return two_view_data(conditions=(0, 1), samples=1, T=30)[0]


@pytest.fixture
def registered():
    register_method("first-dims", _first_dims)
    yield "first-dims"
    registry.REGISTERED.pop("first-dims")


def test_a_registered_method_fits_runs_and_travels(registered, data):
    assert registered in method_names() and registered not in METHODS
    assert registered in METHOD_CHOICES and RunConfig(method=registered).method == registered
    emb = fit_embedding(registered, data, seed=0)
    again = embedding_from_params(emb.to_params(), emb.meta)
    x = np.random.default_rng(0).normal(size=(4, D_S))
    assert np.array_equal(emb.f(x), again.f(x)) and emb.f(x).shape == (4, 2)
    fit = fit_embedding_em(registered, data, time_pairing(data), rounds=1, min_gain=0.0)
    assert fit.embedding.method == registered          # DTW's EM takes it as it is


def test_bad_or_taken_method_names_are_refused(registered):
    with pytest.raises(ValueError, match="registered already"):
        register_method("cca", _first_dims)
    with pytest.raises(ValueError, match="registered already"):
        register_method(registered, _first_dims)
    with pytest.raises(ValueError, match="registered already"):
        register_method("shaped", _first_dims)
    with pytest.raises(ValueError, match="letters, digits"):
        register_method("my method", _first_dims)
    with pytest.raises(ValueError, match="unknown method 'nope'"):
        RunConfig(method="nope")


def _kept_dims(data, pairing, config, seed, norms) -> FitResult:
    """f and g: the first ``config.cca.feature_dim`` (default 2) normalised dimensions."""
    k = config.cca.feature_dim or 2
    maps = [LinearMap(np.eye(n.dim)[:, :k], np.zeros(k)) for n in norms]
    emb = MappedEmbedding("kept-dims", norms[0], maps[0], norms[1], maps[1],
                          {"pairing_version": pairing.version})
    return FitResult(emb, pairing, (), {})


def test_a_method_registered_reading_cca_dim_gets_it_and_others_do_not(registered, data):
    from common.embedding import canonical_method_names
    from common.evaluation.execute import config_record
    from common.run.pipeline import learn_embedding

    register_method("kept-dims", _kept_dims, reads_cca_dim=True)
    try:
        assert "kept-dims" in canonical_method_names()
        assert registered not in canonical_method_names()
        three = RunConfig(method="kept-dims", proxies=("reach",), cca_dim=3)
        assert three.canonical_directions == 3
        assert learn_embedding(three, data).embedding.feature_dim == 3
        assert config_record(three)["cca_dim"] == 3
        other = RunConfig(method=registered, cca_dim=3)
        assert other.canonical_directions is None and config_record(other)["cca_dim"] is None
    finally:
        registry.REGISTERED.pop("kept-dims")
    assert "kept-dims" not in canonical_method_names()
