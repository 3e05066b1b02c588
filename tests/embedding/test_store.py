"""Every method's f and g survive a run folder's embedding.npz bit for bit (an ensemble too),
and a file that is not one is refused with a clear error."""

from dataclasses import replace

import numpy as np
import pytest

from common.embedding import METHODS, fit_embedding
from common.embedding.store import FILE_FORMAT, load_embedding, save_embedding

from .synthetic import stack, two_view_data
from .test_methods import SMALL


@pytest.fixture(scope="module")
def data():
    return two_view_data(conditions=(0, 1), samples=1, T=30)[0]


def _same(a, b, data):
    xs, xt = stack(data.source), stack(data.target)
    np.testing.assert_array_equal(a.f(xs), b.f(xs))
    np.testing.assert_array_equal(a.g(xt), b.g(xt))
    assert a.meta == b.meta and a.method == b.method


@pytest.mark.parametrize("method", METHODS)
def test_every_method_comes_back_from_its_file(data, method, tmp_path):
    emb = fit_embedding(method, data, config=SMALL, seed=3)
    _same(load_embedding(save_embedding(emb, tmp_path / "embedding.npz")), emb, data)


def test_an_ensemble_comes_back_from_its_file(data, tmp_path):
    ens = fit_embedding("ifs", data, config=replace(SMALL, members=3), seed=4)
    back = load_embedding(save_embedding(ens, tmp_path / "embedding.npz"))
    assert back.meta["S.members"] == 3
    _same(back, ens, data)


def _names(path):
    with np.load(path, allow_pickle=False) as f:
        return list(f.files)


def _rewrite(path, drop=(), **extra):
    with np.load(path, allow_pickle=False) as f:
        arrays = {k: f[k] for k in f.files if k not in drop}
    np.savez(path, **{**arrays, **extra})


@pytest.mark.parametrize("damage, says", [
    (lambda p: p.write_bytes(b"not an npz at all"), "not an embedding file"),
    (lambda p: p.write_bytes(p.read_bytes()[:200]), "not an embedding file"),
    (lambda p: _rewrite(p, drop=("__meta__",)), "not an embedding file"),
    (lambda p: _rewrite(p, __format__=np.array(FILE_FORMAT + 1)), "format"),
    (lambda p: _rewrite(p, drop=[k for k in _names(p) if k.startswith("map_T.")]),
     "lack the parts ['map_T']"),
    (lambda p: np.savez(p, **{"map_S.W0": np.zeros(3), "__meta__": np.array("{}"),
                              "__format__": np.array(FILE_FORMAT)}), "lack the parts"),
])
def test_a_file_that_is_not_an_embedding_is_refused(data, tmp_path, damage, says):
    path = save_embedding(fit_embedding("ifs", data, config=SMALL, seed=3),
                          tmp_path / "embedding.npz")
    damage(path)
    with pytest.raises(ValueError) as err:
        load_embedding(path)
    assert says in str(err.value)
