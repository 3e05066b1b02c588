"""Learned embeddings in the run's cache: a second fit of the same data and settings is loaded,
equal to the first; other data or settings fit again; a broken entry is fitted again and
replaced."""

import numpy as np
import pytest

from common.embedding import FitResult
from common.run.embedding_cache import FOLDER, cached_fit
from common.run.experiment import RunConfig
from common.run.pipeline import learn_embedding
from tests.embedding.synthetic import two_view_data

CFG = dict(embedding_epochs=3)


@pytest.fixture(scope="module")
def data():
    return two_view_data(conditions=(0, 1), samples=1, T=30)[0]


def _same(a: FitResult, b: FitResult) -> None:
    pa, pb = a.embedding.to_params(), b.embedding.to_params()
    assert pa.keys() == pb.keys()
    for part in pa:
        for name in pa[part]:
            np.testing.assert_array_equal(pa[part][name], pb[part][name])
    assert a.embedding.meta == b.embedding.meta
    assert a.pairing.version == b.pairing.version
    assert a.pairing.pairs.keys() == b.pairing.pairs.keys()
    for k in a.pairing.pairs:
        np.testing.assert_array_equal(a.pairing.pairs[k], b.pairing.pairs[k])
    assert a.logs == b.logs and a.info == b.info


def test_a_second_fit_is_loaded_and_equal(tmp_path, data):
    cfg = RunConfig(cache=tmp_path, proxies=("reach",), **CFG)
    said = []
    first = learn_embedding(cfg, data, said.append)
    second = learn_embedding(cfg, data, said.append)
    assert "loaded from the cache" not in said[0] and "loaded from the cache" in said[1]
    _same(first, second)
    assert len(list((tmp_path / FOLDER).glob("*.npz"))) == 1


def test_other_settings_or_data_fit_again(tmp_path, data):
    learn_embedding(RunConfig(cache=tmp_path, proxies=("reach",), **CFG), data)
    said = []
    learn_embedding(RunConfig(cache=tmp_path, proxies=("reach",), seed=1, **CFG), data,
                    said.append)
    other = two_view_data(conditions=(0, 1), samples=1, T=31)[0]
    learn_embedding(RunConfig(cache=tmp_path, proxies=("reach",), **CFG), other, said.append)
    learn_embedding(RunConfig(cache=tmp_path, proxies=("reach",), embedding_epochs=4), data,
                    said.append)
    assert not any("loaded" in s for s in said)
    assert len(list((tmp_path / FOLDER).glob("*.npz"))) == 4


@pytest.mark.parametrize("damage", ["npz", "json"])
def test_a_broken_entry_is_fitted_again_and_replaced(tmp_path, data, damage, caplog):
    calls = []

    def fit() -> FitResult:
        calls.append(1)
        return learn_embedding(RunConfig(cache=tmp_path / "inner", proxies=("reach",), **CFG),
                               data)

    parts = {"what": "a test fit"}
    good, loaded = cached_fit(tmp_path, parts, (), fit)
    assert not loaded
    (entry,) = (tmp_path / FOLDER).glob(f"*.{damage}")
    entry.write_bytes(b"garbage")
    again, loaded = cached_fit(tmp_path, parts, (), fit)
    assert not loaded and len(calls) == 2 and "unreadable" in caplog.text
    _same(good, again)
    third, loaded = cached_fit(tmp_path, parts, (), fit)
    assert loaded and len(calls) == 2
    _same(good, third)
